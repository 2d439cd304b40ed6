"""Pictures of the evolution: the robot at several alphas side by side (HERD Fig. 1).

Rendering is offscreen through MuJoCo; on machines without a GPU set
``MUJOCO_GL=egl`` (Mesa's llvmpipe) — the ``herd`` command does this for you.
"""
from __future__ import annotations

import os

import numpy as np

from herd_robosuite.models.space import load_space

DEFAULT_ALPHAS = (0.0, 0.25, 0.5, 0.75, 1.0)


def _hand_camera(env, model, data, distance: float = 0.6):
    """A free camera close on the hand: aimed at its grip site, from the front and a little above."""
    import mujoco

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    gripper = env.robots[0].gripper["right"]
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, gripper.important_sites["grip_site"])
    camera.lookat[:] = data.site_xpos[site]
    camera.distance, camera.azimuth, camera.elevation = distance, 160.0, -20.0
    return camera


def _render_alphas(target, alpha_vectors, groups, width, height, camera, env_name):
    """One frame per alpha; ``camera`` None: a close-up of the hand (:func:`_hand_camera`)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    from herd_robosuite.evolution.manager import make_env, set_alpha

    env = make_env(env_name, target, alpha_vectors[0])
    model, data = env.sim.model._model, env.sim.data._data
    frames = []
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        option = mujoco.MjvOption()
        option.geomgroup[:] = [1 if g in groups else 0 for g in range(len(option.geomgroup))]
        for a in alpha_vectors:
            set_alpha(env, a)
            env.reset()
            mujoco.mj_forward(model, data)
            view = _hand_camera(env, model, data) if camera is None else camera
            renderer.update_scene(data, camera=view, scene_option=option)
            frames.append(renderer.render())
    env.close()
    return frames


def _save_strip(frames, titles, suptitle, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(frames), figsize=(2.4 * len(frames), 2.8))
    for ax, frame, title in zip(np.atleast_1d(axes), frames, titles):
        ax.imshow(frame)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def render_strip(target: str, out: str, alphas=DEFAULT_ALPHAS, width: int = 360, height: int = 400,
                 camera: str = "frontview", env_name: str = "Lift") -> str:
    """Render the evolving robot of ``target`` at each alpha (all parameters equal) into one PNG (HERD Fig. 1)."""
    dim = load_space(target).dim
    frames = _render_alphas(target, [np.full(dim, a) for a in alphas], groups=(1,), width=width, height=height,
                            camera=camera, env_name=env_name)
    return _save_strip(frames, [f"α = {a:g}" for a in alphas], f"Adroit hand → {target}", out)


def render_confinement(target: str, out: str, progress=(0.02, 0.05, 0.1, 0.2), width: int = 360, height: int = 400,
                       camera: str = "frontview", env_name: str = "Lift") -> str:
    """The virtual confinement box (red) growing with ``elbow_joint_range``, the rest of alpha at 0 (HERD Fig. 2)."""
    space = load_space(target)
    alphas = [space.alpha_of({"elbow_joint_range": p}) for p in progress]
    frames = _render_alphas(target, alphas, groups=(1, 2), width=width, height=height, camera=camera, env_name=env_name)
    return _save_strip(frames, [f"elbow_joint_range = {p:g}" for p in progress],
                       f"virtual confinement of the {target} end effector", out)


def render_visited(target: str, alphas, titles, out: str, suptitle: str, width: int = 320, height: int = 320) -> str:
    """The robots an evolution visited (any alpha vectors), close up on the hand, side by side."""
    frames = _render_alphas(target, [np.asarray(a, dtype=float) for a in alphas], groups=(1,), width=width,
                            height=height, camera=None, env_name="Lift")
    return _save_strip(frames, list(titles), suptitle, out)

"""Pictures of the evolution: the robot at several alphas side by side (HERD Fig. 1).

Two views. ``view="hand"`` (the default) is a close-up of the hand, the part that
evolves: HERD Fig. 1 is such a close-up, and from across the room the hand is a
few pixels of a robot that does not change. ``view="robot"`` is the whole robot
through a named robosuite camera (``frontview``), for where the hand sits in the scene.

Rendering is offscreen through MuJoCo; on machines without a GPU set
``MUJOCO_GL=egl`` (Mesa's llvmpipe) — the ``herd`` command does this for you.
"""
from __future__ import annotations

import os

import numpy as np

from herd_robosuite.models.space import load_space

DEFAULT_ALPHAS = (0.0, 0.25, 0.5, 0.75, 1.0)
VIEWS = ("hand", "robot")

# The hand view, relative to the palm: (azimuth off the line across the palm, towards
# the palm's side; elevation, negative looks down) per framing.
# - "hand", the close-up. Looking along the line across the palm the fingers hide one
#   another (robosuite's frontview does that: at alpha = 0 it sees the index finger's
#   edge); looking straight at the palm the two Rethink fingers of alpha = 1 hide each
#   other, since they close along the palm's normal. 45 degrees off, on the little
#   finger's side, shows the four Adroit fingers side by side with the thumb apart, both
#   Rethink fingers and all three Jaco fingers; from 25 degrees above, since the fingers
#   point down, their length and the palm show.
# - "confinement": 135 degrees off, the thumb's side, which for these arms is in front
#   of the robot: the arm then stands behind the box and the hand instead of between
#   them and the camera.
HAND_VIEWS = {"hand": (45.0, -25.0), "confinement": (135.0, -20.0)}
# Share of the frame's tighter side left around what the camera is fitted to.
FIT_MARGIN = 1.2


def _check_view(view: str) -> None:
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; expected one of {VIEWS}")


def _body_subtree(model, root: int) -> np.ndarray:
    """Mask over bodies: ``root`` and every body below it."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for b in range(root + 1, model.nbody):  # MuJoCo orders bodies parents first
        inside[b] = inside[model.body_parentid[b]]
    return inside


def _geom_corners(model, data, geoms) -> np.ndarray:
    """World corners of the bounding boxes of ``geoms`` (8 per geom)."""
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    corners = []
    for g in geoms:
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        corners.append(data.geom_xpos[g] + (centre + signs * half) @ data.geom_xmat[g].reshape(3, 3).T)
    return np.concatenate(corners) if corners else np.zeros((0, 3))


def _shown_points(env, model, data, groups, framing: str) -> np.ndarray:
    """The points the hand view must frame in the current state.

    ``framing="hand"``: the visible geoms of the palm and everything below it,
    i.e. palm and fingers at alpha = 0, the gripper at alpha = 1; not the forearm
    above the palm, whose 0.43 m at alpha = 0 would shrink the fingers to a corner.
    ``framing="confinement"``: the whole hand from its mount on the arm (the
    confinement box is centred on that mount) and the confinement box.
    A geom faded out by alpha (transparent) is not shown, so it is not framed either.
    """
    import mujoco

    gripper = env.robots[0].gripper["right"]
    root_name = gripper.naming_prefix + "palm" if framing == "hand" else gripper.root_body
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_name)
    inside = _body_subtree(model, root)
    geoms = [g for g in range(model.ngeom) if inside[model.geom_bodyid[g]] and model.geom_group[g] in groups
             and model.geom_rgba[g, 3] > 0.05]
    if framing == "confinement":
        prefix = env.robots[0].robot_model.naming_prefix
        geoms.append(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, prefix + "confinement_box"))
    return _geom_corners(model, data, geoms)


def _palm_azimuth(env, model, data, off_across: float) -> float:
    """Azimuth (degrees) of the hand view: ``off_across`` off the line across the palm, on its palm side.

    The palm's x axis runs across the palm (little finger to index and thumb) and its
    -y axis out of the palm (the grip site sits there); both are read from the palm's
    pose, so the camera turns with the hand.
    """
    import mujoco

    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, env.robots[0].gripper["right"].naming_prefix + "palm")
    rotation = data.xmat[palm].reshape(3, 3)
    across, out_of_palm = rotation[:2, 0], -rotation[:2, 1]
    phi = np.degrees(np.arctan2(across[1], across[0]))
    # The camera sits at lookat - distance * forward: turning forward towards the
    # palm's back puts the camera in front of the palm.
    side = np.sign(-across[1] * out_of_palm[0] + across[0] * out_of_palm[1]) or 1.0
    return float(phi - side * off_across)


def _camera_axes(azimuth: float, elevation: float):
    """Forward and up unit vectors of a MuJoCo free camera (as ``mjv_updateCamera`` builds them)."""
    a, e = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    up = np.array([-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)])
    return forward, up, np.cross(forward, up)


def _fit_distance(points, lookat, azimuth, elevation, fovy, aspect) -> float:
    """The least camera distance at which every point is inside the frame, times ``FIT_MARGIN``."""
    forward, up, right = _camera_axes(azimuth, elevation)
    rel = points - lookat
    tan_y = np.tan(np.radians(fovy) / 2)
    tan_x = tan_y * aspect
    # A point at depth distance + forward.rel must satisfy |up.rel| <= depth tan_y (and likewise across).
    need = np.maximum(np.abs(rel @ up) * FIT_MARGIN / tan_y, np.abs(rel @ right) * FIT_MARGIN / tan_x) - rel @ forward
    return float(need.max())


def _hand_cameras(env, model, data, alpha_vectors, groups, width, height, framing="hand"):
    """One free camera per alpha, placed from the palm and the hand, with one framing for the strip.

    Each frame's azimuth comes from its palm's pose (:func:`_palm_azimuth`, with
    ``HAND_VIEWS[framing]``). The look-at point is the centre of what all the frames
    show together (:func:`_shown_points`) and the distance the least that fits every
    frame's content (:func:`_fit_distance`), so that the frames share one scale and
    one place: a gripper smaller than the hand looks smaller, and the confinement box
    is seen growing rather than each box filling its frame. The arm's start pose puts
    the palm at the same place at every alpha, so a shared look-at loses nothing.
    """
    import mujoco

    from herd_robosuite.evolution.manager import set_alpha

    off_across, elevation = HAND_VIEWS[framing]
    states = []
    for a in alpha_vectors:
        set_alpha(env, a)
        env.reset()
        mujoco.mj_forward(model, data)
        states.append((_palm_azimuth(env, model, data, off_across), _shown_points(env, model, data, groups, framing)))
    everything = np.concatenate([points for _, points in states])
    lookat = (everything.min(axis=0) + everything.max(axis=0)) / 2
    fovy = float(model.vis.global_.fovy)
    distance = max(_fit_distance(points, lookat, azimuth, elevation, fovy, width / height)
                   for azimuth, points in states)
    cameras = []
    for azimuth, _ in states:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = lookat
        camera.distance, camera.azimuth, camera.elevation = distance, azimuth, elevation
        cameras.append(camera)
    return cameras


def _render_alphas(target, alpha_vectors, groups, width, height, camera="frontview", env_name="Lift", view="hand",
                   framing="hand"):
    """One frame per alpha: ``view="hand"`` through :func:`_hand_cameras` (``framing`` says what
    it frames; ``camera`` is not used), ``view="robot"`` through the named robosuite ``camera``."""
    _check_view(view)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    from herd_robosuite.evolution.manager import make_env, set_alpha

    env = make_env(env_name, target, alpha_vectors[0])
    model, data = env.sim.model._model, env.sim.data._data
    cameras = (_hand_cameras(env, model, data, alpha_vectors, groups, width, height, framing) if view == "hand"
               else [camera] * len(alpha_vectors))
    frames = []
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        option = mujoco.MjvOption()
        option.geomgroup[:] = [1 if g in groups else 0 for g in range(len(option.geomgroup))]
        for a, cam in zip(alpha_vectors, cameras):
            set_alpha(env, a)
            env.reset()
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam, scene_option=option)
            frames.append(renderer.render())
    env.close()
    return frames


def _save_strip(frames, titles, suptitle, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    height, width = frames[0].shape[:2]
    fig, axes = plt.subplots(1, len(frames), figsize=(2.4 * len(frames), 2.4 * height / width + 0.4))
    for ax, frame, title in zip(np.atleast_1d(axes), frames, titles):
        ax.imshow(frame)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=max(120, round(width / 2.4)))  # about a screen pixel per rendered pixel
    plt.close(fig)
    return out


def render_strip(target: str, out: str, alphas=DEFAULT_ALPHAS, width: int = 360, height: int = 400,
                 camera: str = "frontview", env_name: str = "Lift", view: str = "hand") -> str:
    """Render the evolving robot of ``target`` at each alpha (all parameters equal) into one PNG (HERD Fig. 1).

    ``view="hand"``: close up on the palm and fingers; ``view="robot"``: the whole
    robot through robosuite's ``camera``.
    """
    dim = load_space(target).dim
    frames = _render_alphas(target, [np.full(dim, a) for a in alphas], groups=(1,), width=width, height=height,
                            camera=camera, env_name=env_name, view=view)
    return _save_strip(frames, [f"α = {a:g}" for a in alphas], f"Adroit hand → {target}", out)


def render_confinement(target: str, out: str, progress=(0.02, 0.05, 0.1, 0.2), width: int = 360, height: int = 400,
                       camera: str = "frontview", env_name: str = "Lift", view: str = "hand") -> str:
    """The virtual confinement box (red) growing with ``elbow_joint_range``, the rest of alpha at 0 (HERD Fig. 2).

    The hand view here is wider than the strip's: the box is centred on the hand's
    mount, the arm's flange 0.43 m above the palm (most of Adroit's forearm between
    them is not drawn), and grows to 0.6 m across at the default progress. So the
    camera is fitted to the whole hand from its mount down and to the largest box,
    one framing for every frame so that the box is seen growing, and it looks from in
    front of the robot (``HAND_VIEWS["confinement"]``) so that the arm is behind the
    box and the hand. That shows what the box holds (the arm's end, and with it the
    hand) and how much room each step gives; in the robot view the smallest boxes and
    the hand are a few pixels.
    """
    space = load_space(target)
    alphas = [space.alpha_of({"elbow_joint_range": p}) for p in progress]
    frames = _render_alphas(target, alphas, groups=(1, 2), width=width, height=height, camera=camera,
                            env_name=env_name, view=view, framing="confinement")
    return _save_strip(frames, [f"elbow_joint_range = {p:g}" for p in progress],
                       f"virtual confinement of the {target} end effector", out)


def render_visited(target: str, alphas, titles, out: str, suptitle: str, width: int = 320, height: int = 320,
                   view: str = "hand") -> str:
    """The robots an evolution visited (any alpha vectors), close up on the hand by default, side by side."""
    frames = _render_alphas(target, [np.asarray(a, dtype=float) for a in alphas], groups=(1,), width=width,
                            height=height, env_name="Lift", view=view)
    return _save_strip(frames, list(titles), suptitle, out)

"""``herd bench tasks``: the figures of the DexYCB task (issue 3).

- **IK** on the shipped synthetic demonstrations, where the true hand is known:
  mean keypoint error against the true keypoints (mm), mean hand-object
  penetration volume per frame (cm³), median solver seconds per frame — read
  from the retargeted state trajectories that ``scripts/make_synthetic_demos.py``
  wrote with ``herd_robosuite.demos.retarget`` (``--rerun-ik`` re-solves them here).
- **Solvability**: :func:`replay_demo` replays the retargeted states open loop as
  the hand's servo targets on the α = 0 robot (flexion pushed further as the demo's
  hand closes, so the fingers press); a scene counts when the episode succeeds by
  ``HerdDexYCB``'s criterion. The demonstrations are recorded from a simulated grasp
  (``herd_robosuite.demos.dexycb.synthetic``), so their goal is reachable by physics. The
  issue also accepts a scripted grasp: ``herd_robosuite.demos.scripted_grasp`` plays that
  grasp's own servo targets from each scene's first state (key ``scripted_grasp``),
  and ``replay_success_scenes`` counts the scenes where either succeeds
  (``replay_success_by`` says which).
- **Step throughput**: ``env.step`` per second of ``HerdDexYCB`` over stock
  ``Lift`` with the same robot and controller, same process, random actions.
"""
from __future__ import annotations

import numpy as np

REPLAY_SQUEEZE = 0.3  # rad of extra flexion on the finger servos when the demo's hand is fully closed (scaled by closure)
# Joints that flex towards positive angles: the fingers' proximal, middle and distal, the thumb's two.
REPLAY_FLEXION = tuple(f"{f}J{j}" for f in ("FF", "MF", "RF", "LF") for j in (2, 1, 0)) + ("THJ3", "THJ1")


def replay_demo(env, squeeze: float = REPLAY_SQUEEZE, perturb=None) -> dict:
    """Replay ``env``'s demonstration as servo targets from its first state; returns the episode's outcome.

    Demo frames are taken at the control rate (frame = round(step · fps / control_freq)),
    the last one is held to the horizon. The demo's states are where the hand's joints
    *were*; servo targets there would exert no force on the object, so the finger and
    thumb flexion targets are pushed up to ``squeeze`` rad further, in proportion to how
    far the demo's hand has closed by then (mean flexion, 0 at the first frame, 1 at its
    largest), so the fingers press on the object as the demo's did.
    """
    from herd_robosuite.demos.handscene import QPOS_NAMES

    states = env.states
    flex = np.isin(QPOS_NAMES, REPLAY_FLEXION)
    closure = states.hand_qpos[:, flex].mean(1) - states.hand_qpos[0, flex].mean()
    closure = np.clip(closure / max(float(closure.max()), 1e-9), 0.0, 1.0)
    env.reset_to_state(0)
    lift = 0.0
    for k in range(env.horizon):
        t = min(int(round(k * states.fps / env.control_freq)), states.num_frames - 1)
        target = states.hand_qpos[t].copy()
        target[flex] += squeeze * closure[t]
        action = env.hand_action(target)
        env.step(action if perturb is None else np.clip(perturb(action, k), -1.0, 1.0))
        lift = max(lift, float(env.sim.data.body_xpos[env.object_body_id][2] - env.object_start_pos[2]))
    return {"success": env.episode_success, "success_steps": env.success_steps, "max_lift_m": round(lift, 4)}


def on_each_scene(run, scenes=None, target: str = "sawyer") -> dict:
    """``run(env)`` on each embedded scene's ``HerdDexYCB`` with the α = 0 robot of ``target``, by scene name."""
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.tasks.scenes import scene_names

    out = {}
    for name in scenes or scene_names():
        env = make_env("HerdDexYCB", target, 0.0, scene=name)
        out[name] = run(env)
        env.close()
    return out


def replay_all(scenes=None, target: str = "sawyer") -> dict:
    """:func:`replay_demo` on each embedded scene with the α = 0 robot of ``target``."""
    return on_each_scene(replay_demo, scenes, target)


def ik_figures(rerun: bool = False) -> dict:
    """Keypoint error vs the true hand, penetration and solver time of the shipped retargeted demos."""
    from herd_robosuite.tasks.scenes import list_scenes

    err, pen, secs, per_scene = [], [], [], {}
    for scene in list_scenes():
        truth = scene.load_states("true")
        if rerun:
            from herd_robosuite.demos.retarget import ROBOT_MOUNT_QUAT, RetargetConfig, load_object_mesh, retarget_sequence

            seq = scene.load_sequence()
            config = RetargetConfig(mount_quat_wxyz=ROBOT_MOUNT_QUAT)  # as scripts/make_synthetic_demos.py
            traj = retarget_sequence(seq, load_object_mesh(seq.mesh_path)[0], config, progress=False)
        else:
            traj = scene.load_states()
        e = np.linalg.norm(traj.keypoints - truth.keypoints, axis=2).mean(1)
        err.append(e)
        pen.append(traj.extras["penetration_m3"])
        secs.append(traj.extras["seconds"])
        per_scene[scene.name] = round(1000 * float(e.mean()), 3)
    return {
        "ik_keypoint_err_mm": round(1000 * float(np.concatenate(err).mean()), 3),
        "ik_penetration_cm3": round(1e6 * float(np.concatenate(pen).mean()), 5),
        "ik_s_per_frame": round(float(np.median(np.concatenate(secs))), 4),
        "ik_keypoint_err_mm_per_scene": per_scene,
    }


def step_ratios(steps: int = 300, chunks: int = 6) -> dict:
    """Steps/s of HerdDexYCB over Lift, same robot and controller, interleaved (``herd_robosuite.bench.throughput``)."""
    import robosuite

    from herd_robosuite.evolution.manager import controller_config, make_env
    from herd_robosuite.bench.throughput import step_ratio

    pairs = {
        "herd_sawyer_alpha0": (lambda: make_env("HerdDexYCB", "sawyer", 0.0), lambda: make_env("Lift", "sawyer", 0.0)),
        "stock_sawyer": tuple(
            (lambda n=n: robosuite.make(n, robots="Sawyer", controller_configs=controller_config("sawyer"),
                                        has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False))
            for n in ("HerdDexYCB", "Lift")),
    }
    out = {}
    for key, (make_task, make_lift) in pairs.items():
        task, lift = make_task(), make_lift()
        rates = step_ratio(task, lift, steps=steps, chunks=chunks)
        out[key] = {"task_steps_per_s": round(rates["steps_per_s"], 1),
                    "lift_steps_per_s": round(rates["baseline_steps_per_s"], 1), "ratio": round(rates["ratio"], 3)}
        task.close()
        lift.close()
    return out


def run(quick: bool = False, rerun_ik: bool = False) -> dict:
    from herd_robosuite.tasks.scenes import scene_names

    from herd_robosuite.demos.scripted_grasp import scripted_grasp

    result = ik_figures(rerun=rerun_ik)
    replay = replay_all()
    scripted = on_each_scene(scripted_grasp)
    by = {n: [k for k, r in (("replay", replay[n]), ("scripted_grasp", scripted[n])) if r["success"]] for n in replay}
    ratios = step_ratios(steps=100 if quick else 600, chunks=4 if quick else 10)
    result.update(
        replay_success_scenes=int(sum(bool(v) for v in by.values())),
        replay_success_by=by,
        scenes=len(scene_names()),
        step_ratio=ratios["herd_sawyer_alpha0"]["ratio"],
        step_ratio_stock_sawyer=ratios["stock_sawyer"]["ratio"],
        replay=replay,
        scripted_grasp=scripted,
        step_rates=ratios,
        targets={"ik_keypoint_err_mm": "<= 5", "ik_penetration_cm3": "<= 1", "ik_s_per_frame": "<= 0.5",
                 "replay_success_scenes": ">= 4 of 5", "step_ratio": ">= 0.8"},
    )
    return result

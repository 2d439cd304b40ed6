"""The palm-down top grasp of the α = 0 hand, simulated: how the synthetic demonstrations are made.

The grasp (found by physics sweeps in ``HerdDexYCB``, 2026-12-13): the elbow
hinge ``ARRx = -0.75`` and the wrist extension ``WRJ0 = -0.79`` turn the hand
from fingers-down to palm-down, fingers pointing horizontally to -y of the table
frame. The object stands under the palm with its near (-y) face at the finger
knuckles; the hand descends until the palm is just above the object's top, the
four fingers curl down over the -y face and the thumb, swung under the palm,
presses on the +y face (``CLOSED``: targets past contact, so the servos
squeeze); the elbow slide ``ARTz`` then lifts the hand. With the fingers
pointing down instead, the curling fingers push the object away (the thumb
cannot reach its far side), and the thumb-finger pinch opens ~5.4 cm only.

:func:`grasp_plan` gives the servo targets of the whole episode from the hand's
start state; :func:`run_plan` plays servo targets open loop through
``env.step`` (optionally recording the hand joints and the object pose after
every step). ``herd_robosuite.demos.dexycb.synthetic`` records this grasp as the
demonstration; :func:`scripted_grasp` replays the plan's servo targets (not the
demonstration's states) from a scene's first demonstration state, the
"scripted grasp" alternative of ``herd bench tasks``.
"""
from __future__ import annotations

import numpy as np

from herd_robosuite.demos.handscene import QPOS_NAMES

_INDEX = {n: i for i, n in enumerate(QPOS_NAMES)}
# Elbow hinge and wrist extension of the palm-down hand (rad; the rest of the elbow is placement).
PALM_DOWN = {"ARRx": -0.75, "WRJ0": -0.79}
# Closed posture (rad), servo targets past contact: the fingers curl over the object's near face
# (proximal flexion; middle and distal are coupled by Adroit's tendons), the thumb, not opposed
# (THJ4 = 0), flexes under the palm onto the far face.
CLOSED = {**{f"{f}J{j}": v for f in ("FF", "MF", "RF", "LF") for j, v in ((2, 1.5), (1, 1.0), (0, 0.6))},
          "THJ4": 0.0, "THJ3": 1.3, "THJ2": 0.0, "THJ1": 0.3, "THJ0": -0.5}
DESCENT = 0.04  # m the hand descends (ARTz) from its start to the grasp
LIFT = 0.12  # m the hand rises (ARTz) with the object
# Control steps (20 Hz) of each phase: wait, descend, close (targets ramp over the first 3/4), lift, hold.
PHASES = {"settle": 5, "descend": 20, "close": 20, "lift": 30, "hold": 10}
HEIGHT = _INDEX["ARTz"]  # the elbow slide that moves the hand vertically (+ is down)


def open_hand(elbow) -> np.ndarray:
    """Hand qpos [30]: elbow slides ``elbow`` [3] (ARTx, ARTy, ARTz), palm down, fingers open."""
    q = np.zeros(len(QPOS_NAMES))
    q[:3] = elbow
    for name, value in PALM_DOWN.items():
        q[_INDEX[name]] = value
    return q


def closed_hand(open_q) -> np.ndarray:
    q = np.array(open_q, dtype=float)
    for name, value in CLOSED.items():
        q[_INDEX[name]] = value
    return q


def _ramp(a, b, n, over=None):
    over = n if over is None else over
    s = np.minimum(np.arange(1, n + 1) / over, 1.0)[:, None]
    return a + s * (b - a)


# The elbow slides' moves (ARTx, ARTy, ARTz; m) of the palm-down grasp: down to the object, then up.
TOP_APPROACH = (0.0, 0.0, DESCENT)
TOP_LIFT = (0.0, 0.0, -LIFT)
SLIDES = slice(0, 3)  # ARTx, ARTy, ARTz in QPOS_NAMES


def grasp_plan(start_qpos, phases=PHASES, approach=TOP_APPROACH, lift=TOP_LIFT) -> np.ndarray:
    """Servo targets [steps, 30] of the grasp from the hand's start state (open, ``approach`` short of the object).

    ``approach`` and ``lift`` are moves of the elbow slides (ARTx, ARTy, ARTz; m): the
    palm-down grasp descends along ARTz and rises back along it; a hand turned
    otherwise on its mount (``herd_robosuite.demos.dexycb.synthetic``'s side approach) moves
    along whichever slides point at the object and up.
    """
    start = np.asarray(start_qpos, dtype=float)
    grasp = start.copy()
    grasp[SLIDES] += np.asarray(approach, dtype=float)
    closed = closed_hand(grasp)
    up = closed.copy()
    up[SLIDES] += np.asarray(lift, dtype=float)
    return np.concatenate([
        np.tile(start, (phases["settle"], 1)),
        _ramp(start, grasp, phases["descend"]),
        _ramp(grasp, closed, phases["close"], over=max(1, (3 * phases["close"]) // 4)),
        _ramp(closed, up, phases["lift"]),
        np.tile(up, (phases["hold"], 1)),
    ])


def run_plan(env, plan, steps=None, record=False) -> dict:
    """Play servo targets ``plan`` [n, 30] open loop in ``env`` from its current state (the last one held).

    Runs ``steps`` control steps (default ``len(plan)``). Returns success by the env's criterion, steps
    at the goal and the object's largest lift (m); with ``record``, also ``hand_qpos`` [steps + 1, 30] and
    the object's world ``object_pos`` [steps + 1, 3] and ``object_quat_wxyz`` [steps + 1, 4], the state
    before the first step and after each.
    """
    env._require_hand("run_plan")
    d = env.sim.data._data
    hand, obj = [d.qpos[env._hand_qpos].copy()], [d.qpos[env._object_qpos].copy()]
    z0, lift = obj[0][2], 0.0
    for k in range(len(plan) if steps is None else int(steps)):
        env.step(env.hand_action(plan[min(k, len(plan) - 1)]))
        lift = max(lift, float(d.qpos[env._object_qpos][2] - z0))
        if record:
            hand.append(d.qpos[env._hand_qpos].copy())
            obj.append(d.qpos[env._object_qpos].copy())
    out = {"success": bool(env.episode_success), "success_steps": int(env.success_steps), "max_lift_m": round(lift, 4)}
    if record:
        obj = np.array(obj)
        out.update(hand_qpos=np.array(hand), object_pos=obj[:, :3], object_quat_wxyz=obj[:, 3:])
    return out


def scripted_grasp(env, steps=None) -> dict:
    """The grasp's servo targets, open loop, from the scene's first demonstration state, for the horizon."""
    env.reset_to_state(0)
    plan = grasp_plan(env.demo_state(0).hand_qpos)
    return run_plan(env, plan, steps=env.horizon if steps is None else steps)


def gripper_pick(task, descend: float = 0.1, open_steps: int = 10, close_steps: int = 10, carry_steps: int = 80) -> dict:
    """The gripper's grasp, scripted: from the first demonstration state, descend, close, carry to the goal.

    ``task`` is a learning environment of the α = 1 robot or of a stock robot
    (``HandTaskFactory(...)()``: the arm's delta pose controller first in the action,
    the grip command last). The arm's site is servoed straight down by ``descend``
    (m) with the grip open, then held while the grip closes, then moved by the
    object's offset to the goal and held there. What the α = 1 start allows with
    no learning at all: the jaws start across the object, above it.
    Returns the episode's success and the object's distance (m) and turn (degrees) from the goal.
    """
    env = task.env  # HerdDexYCB (the stock adapter keeps it as env too)
    task.reset_to_state(env.demo_state(0))
    data = env.sim.data._data
    site = env.sim.model._model.site(env.robots[0].part_controllers["right"].ref_name).id
    scale = env.robots[0].part_controllers["right"].output_max[:3]  # metres per unit of delta action
    start, object_start = data.site_xpos[site].copy(), data.qpos[env._object_qpos][:3].copy()
    below = start - np.array([0.0, 0.0, descend])
    info = {}
    for target, grip, steps in ((below, -1.0, open_steps), (below, 1.0, close_steps),
                                (below + env.goal_pos - object_start, 1.0, carry_steps)):
        for _ in range(steps):
            action = np.zeros(task.action_space.shape)
            action[:3] = np.clip((target - data.site_xpos[site]) / scale, -1.0, 1.0)
            action[-1] = grip
            _, _, terminated, truncated, info = task.step(action)
            if terminated or truncated:
                break
    from herd_robosuite.tasks.dexycb_env import quat_angle

    pose = data.qpos[env._object_qpos]
    distance = float(np.linalg.norm(pose[:3] - env.goal_pos))
    angle = float(np.rad2deg(quat_angle(pose[3:], env.goal_quat)))
    return {"success": bool(info.get("success", False)), "goal_distance_m": round(distance, 4),
            "goal_angle_deg": round(angle, 1)}

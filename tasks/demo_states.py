"""Demonstration states on any robot: the palm where the hand had it, turned toward the gripper's grasp.

A demonstration state (``DemoState``) is written for the α = 0 robot: the six
elbow joints and the Adroit hand's 24 joints relative to the forearm mount,
which sits at the α = 0 robot's home mount pose. What the state *means* is the
pose of the palm and the fingers' joints. On the robot at another α:

1. the state's 30 joints are clipped into α's joint ranges (a finger keeps its
   demonstration value wherever α's range allows it; a joint that α has
   narrowed or frozen stops at its limit);
2. the palm's pose is the α = 0 palm's, computed with the α = 0 hand's own
   kinematics from the unclipped joints, then moved by the fraction mean(α) of
   the **grasp correspondence** (below);
3. the arm's joints (inverse kinematics from the robot's start pose) put the
   arm's end effector where the palm's pose, the clipped joints and α's forearm
   require: the arm takes up whatever the elbow, the wrist and the shorter
   forearm no longer can;
4. the confinement is then anchored at that end-effector pose (the robot's reset does it).

**The grasp correspondence** (:func:`grasp_correspondence`). The gripper's fingers
grow out of the hand's thumb and fingers, so with the palm alone held, the gripper
would point where the hand's fingers point, its jaws across the palm. A hand that
wraps an object from above (the palm down, fingers curled over its near face, the
thumb under the palm on its far face) would leave the gripper pointing sideways
with its jaws one above the other, which can grasp nothing that stands on a table
(``benchmarks/bench_start_geometry.py`` measured it: jaws 2.4 degrees from vertical
against a box 9.3 cm tall along them). The correspondence is the rigid motion, in
the palm's frame, that puts the gripper's grasp frame (its jaw axis and approach)
onto the hand's grasp axes (:data:`HAND_GRASP_AXES`: squeezing along the fingers'
direction, approaching out of the palm) over the object at the first frame, as high
above it as the hand's tips are. A robot at α takes the fraction mean(α) of it (the
rotation's angle and the translation scaled), so α = 0 is exactly the demonstration
and α = 1 starts above the object with its jaws across it.

**Frames where the hand holds the object.** The correspondence is made at every
frame, from that frame's palm, tips and object. How far the hand has closed in on
the object (:func:`closing_in`: 0 at the first frame, 1 from the frame the object
leaves its place) lowers the gripper from its clear start to as deep between its
jaws as the object goes (:func:`gripper_throat`), and on a held frame
``HerdDexYCB.reset_to_state`` closes the jaws until they touch it. So the α = 1
gripper holds the object where the hand holds it, at the lift and at the goal, and
a reverse curriculum along the demonstration starts it from held states. Between
the hand and the gripper a frame closing in blends two grips, whose fingers and
growing jaws can overlap the object by centimetres; ``HerdDexYCB.reset_to_state``
backs such a palm straight off the object, as little as takes it out.

At α = 0 steps 1 and 2 change nothing and step 3 returns the arm's start pose;
on a stock robot (robosuite's ``Sawyer`` + ``RethinkGripper``, ``Jaco`` +
``JacoThreeFingerGripper``) the palm is where the α = 1 robot's palm is
relative to the end effector and the whole correspondence applies, so a stock
arm starts exactly where the α = 1 robot does.
"""
from __future__ import annotations

import functools

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.handscene import QPOS_NAMES, pose_matrix
from herd_robosuite.models.grippers import hand_xml_file
from herd_robosuite.models.morph import CONTYPE_OFF, sync_specs
from herd_robosuite.models.robots import solve_arm_qpos
from herd_robosuite.models.space import load_space

MOUNT, PALM = "mount", "palm"  # the hand's root body (on the arm's end effector) and its palm body
FINGERS = ("th", "ff", "mf", "rf", "lf")
KNUCKLE_BODY = {"th": "thbase", "ff": "ffknuckle", "mf": "mfknuckle", "rf": "rfknuckle", "lf": "lfknuckle"}


@functools.lru_cache(maxsize=None)
def hand_alone(target: str, end: int) -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray]:
    """The hand of ``target`` at α = ``end`` (0 or 1) compiled on its own, with the qpos addresses of ``QPOS_NAMES``."""
    model = mujoco.MjModel.from_xml_path(hand_xml_file(target, np.full(load_space(target).dim, float(end))))
    adr = np.array([model.joint(name).qposadr[0] for name in QPOS_NAMES])
    return model, mujoco.MjData(model), adr


def relative_pose(model, data, qpos_adr, hand_qpos, frame_body: int, body: int) -> np.ndarray:
    """Pose (4x4) of ``body`` in ``frame_body``'s frame with the hand joints at ``hand_qpos`` (kinematics only).

    ``data`` is scratch: only its ``qpos`` entries at ``qpos_adr`` and its kinematics are written.
    """
    data.qpos[qpos_adr] = hand_qpos
    mujoco.mj_kinematics(model, data)
    frame = pose_matrix(data.xpos[frame_body], data.xquat[frame_body])
    return np.linalg.inv(frame) @ pose_matrix(data.xpos[body], data.xquat[body])


def palm_in_mount(target: str, hand_qpos, end: int = 0) -> np.ndarray:
    """Pose of the palm in the mount's frame on the α = ``end`` hand with its 30 joints at ``hand_qpos``."""
    model, data, adr = hand_alone(target, end)
    return relative_pose(model, data, adr, hand_qpos, model.body(MOUNT).id, model.body(PALM).id)


@functools.lru_cache(maxsize=None)
def _forearm_axis(target: str) -> tuple:
    palm = palm_in_mount(target, np.zeros(len(QPOS_NAMES)), end=0)[:3, 3]
    return tuple(palm / np.linalg.norm(palm))


def forearm_axis(target: str) -> np.ndarray:
    """Unit vector, mount frame, from the forearm mount to the palm of the α = 0 hand at zero joints."""
    return np.array(_forearm_axis(target))


def kept_fingers(target: str) -> list[str]:
    """The thumb first, then the fingers ``target``'s space keeps at alpha = 1 (its ``shape`` without ``vanish``)."""
    shapes = [p.spec for p in load_space(target).parameters if p.kind == "shape"]
    return ["th"] + [s["finger"] for s in shapes if not s.get("vanish", False) and s["finger"] != "th"]


def _in_palm(model, data, points) -> np.ndarray:
    """World points of ``data``'s kinematics in its palm's frame."""
    palm = model.body(PALM).id
    R, p = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    return (np.asarray(points) - p) @ R


def tips_in_palm(target: str, end: int, hand_qpos) -> np.ndarray:
    """The tips (5 x 3, thumb first, MANO order) of ``target``'s α = ``end`` hand at ``hand_qpos``, palm frame."""
    model, data, adr = hand_alone(target, end)
    data.qpos[adr] = hand_qpos
    mujoco.mj_kinematics(model, data)
    return _in_palm(model, data, [data.site_xpos[model.site(f"S_{f}tip").id] for f in FINGERS])


def gripper_grasp_frame(target: str) -> np.ndarray:
    """The α = 1 gripper's grasp frame (4x4) in its palm's frame, its joints at zero.

    Origin: halfway between the thumb's tip and the mean of the other kept fingers' tips;
    y, the jaw axis, from the thumb's tip to that mean; z, the approach, from the
    knuckles' mean to the origin, made normal to y.
    """
    fingers = kept_fingers(target)
    tips = tips_in_palm(target, 1, np.zeros(len(QPOS_NAMES)))[[FINGERS.index(f) for f in fingers]]
    model, data, _ = hand_alone(target, 1)  # its kinematics are those of the tips just computed
    knuckles = _in_palm(model, data, [data.xpos[model.body(KNUCKLE_BODY[f]).id] for f in fingers]).mean(axis=0)
    others = tips[1:].mean(axis=0)
    origin = (tips[0] + others) / 2
    jaw = (others - tips[0]) / np.linalg.norm(others - tips[0])
    approach = origin - knuckles
    approach -= (approach @ jaw) * jaw
    approach /= np.linalg.norm(approach)
    frame = np.eye(4)
    frame[:3, :3] = np.column_stack([np.cross(jaw, approach), jaw, approach])
    frame[:3, 3] = origin
    return frame


def gripper_reach(target: str) -> float:
    """How far the α = 1 gripper's collision geoms reach past its grasp frame's origin along the approach (m)."""
    model, data, adr = hand_alone(target, 1)
    data.qpos[adr] = 0.0
    mujoco.mj_kinematics(model, data)
    frame = gripper_grasp_frame(target)
    palm = model.body(PALM).id
    R_palm, p_palm = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    approach, origin = R_palm @ frame[:3, 2], p_palm + R_palm @ frame[:3, 3]
    geoms = np.flatnonzero((model.geom_contype != 0) | (model.geom_conaffinity != 0))
    return max(box_reach(model, g, data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g] - origin, approach)
               for g in geoms)


@functools.lru_cache(maxsize=None)
def _open_gripper_boxes(target: str) -> tuple[np.ndarray, np.ndarray]:
    """Bounding boxes (low, high corners) of the open α = 1 gripper's colliding geoms in its grasp frame."""
    model, data, adr = hand_alone(target, 1)
    data.qpos[:] = model.qpos0
    data.qpos[adr] = 0.0
    for spec in sync_specs(load_space(target)).values():
        data.qpos[model.joint(spec["name"]).qposadr[0]] = spec["init"]  # open
    mujoco.mj_kinematics(model, data)
    frame = gripper_grasp_frame(target)
    R_palm, p_palm = data.xmat[model.body(PALM).id].reshape(3, 3), data.xpos[model.body(PALM).id]
    R, origin = R_palm @ frame[:3, :3], p_palm + R_palm @ frame[:3, 3]
    low, high = [], []
    for g in np.flatnonzero(((model.geom_contype | model.geom_conaffinity) & ~np.int32(CONTYPE_OFF)) != 0):
        R_geom = data.geom_xmat[g].reshape(3, 3)
        centre = R.T @ (data.geom_xpos[g] + R_geom @ model.geom_aabb[g, :3] - origin)
        half = np.abs(R.T @ R_geom) @ model.geom_aabb[g, 3:]
        low.append(centre - half)
        high.append(centre + half)
    return np.array(low), np.array(high)


def gripper_throat(target: str, footprint) -> float:
    """How deep an object can sit between the open α = 1 gripper's jaws, behind its grasp origin (m).

    ``footprint`` is the object's half-extents across (x) and along (y) the jaws, about
    the grasp frame's approach axis through the origin. The nearest colliding geom
    above that footprint, along the approach, is where it would meet the gripper
    (Sawyer: the fingers' cross bars; Jaco: the proximal links). Bounding boxes make
    it an underestimate, never an overlap; ``inf`` when nothing is above it.
    """
    low, high = _open_gripper_boxes(target)
    half = np.asarray(footprint, dtype=float)
    above = (np.all(low[:, :2] < half, axis=1) & np.all(high[:, :2] > -half, axis=1) & (high[:, 2] < 0.0))
    return float(-high[above, 2].max()) if above.any() else float("inf")


def box_reach(model, geom: int, rotation, position, direction) -> float:
    """How far geom ``geom``'s bounding box reaches along ``direction``, its frame at ``rotation``, ``position``."""
    centre = position + rotation @ model.geom_aabb[geom, :3]
    return float(centre @ direction + np.abs(rotation.T @ direction) @ model.geom_aabb[geom, 3:])


# An object this far (m) from where it lay at the first frame has been picked up: the hand holds it.
LIFTED = 0.01
# The human hand's grasp axes in its palm's frame: a hand that wraps an object squeezes it
# between the curled fingers and the thumb and heel of the palm, along the fingers'
# direction (y: the palm's z), and holds it in front of the palm (z, the approach: the palm's -y).
HAND_GRASP_AXES = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def grasp_correspondence(target: str, object_in_palm, standoff: float) -> np.ndarray:
    """Where the α = 1 palm goes, in the α = 0 palm's frame, to take the hand's grasp with the gripper.

    The gripper's grasp frame is put on :data:`HAND_GRASP_AXES`, its origin ``standoff``
    back along the approach from ``object_in_palm`` (the object's centre in the palm frame
    of the demonstration's first frame): above the object, jaws across it, open.
    """
    hand = np.eye(4)
    hand[:3, :3] = HAND_GRASP_AXES
    hand[:3, 3] = np.asarray(object_in_palm, dtype=float) - standoff * HAND_GRASP_AXES[:, 2]
    return hand @ np.linalg.inv(gripper_grasp_frame(target))


def closing_in(lowest_tip, object_top: float, lifted) -> np.ndarray:
    """How far the hand has closed in on the object at each frame: 0 at the first, 1 once it holds it.

    ``lowest_tip[t]`` is the hand's most advanced tip's height above the object's
    centre along the approach at frame t (:data:`HAND_GRASP_AXES`), ``object_top``
    the object's reach toward the hand, ``lifted[t]`` whether the object has left its
    first-frame place by then. Closing in starts where the tips pass the object's top
    (or where they are at the first frame, if lower) and is complete where they go
    deepest before the object leaves its place; from then on (the lift and the carry)
    the hand holds it (1). It never goes back (a running maximum). A hand that never
    lifts the object never closes in on it (all 0).
    """
    depth = np.asarray(lowest_tip, dtype=float)
    lifted = np.asarray(lifted, dtype=bool)
    closing = np.zeros(len(depth))
    if not lifted.any():  # the hand never picks the object up: it never holds it
        return closing
    held_from = int(np.argmax(lifted))
    start, deepest = min(float(object_top), float(depth[0])), float(depth[:held_from + 1].min())
    if start - deepest > 1e-6:
        closing = np.clip((start - depth) / (start - deepest), 0.0, 1.0)
    closing[held_from:] = 1.0
    return np.maximum.accumulate(closing)


def correspondence_at(full: np.ndarray, progress: float) -> np.ndarray:
    """The fraction ``progress`` in [0, 1] of the rigid motion ``full``: its rotation's angle and its translation scaled."""
    progress = float(np.clip(progress, 0.0, 1.0))
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(progress * Rotation.from_matrix(full[:3, :3]).as_rotvec()).as_matrix()
    out[:3, 3] = progress * full[:3, 3]
    return out


def clip_to_ranges(model, joint_ids, hand_qpos) -> np.ndarray:
    """``hand_qpos`` clipped into the ranges of its (limited) joints in ``model``."""
    lo, hi = model.jnt_range[joint_ids].T
    limited = model.jnt_limited[joint_ids].astype(bool)
    return np.where(limited, np.clip(hand_qpos, lo, hi), hand_qpos)


def arm_qpos_for_mount(stock_cls, seed, T_base_mount: np.ndarray) -> np.ndarray:
    """Arm joints that put the end effector at ``T_base_mount`` (robot base frame), by IK from ``seed``."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(T_base_mount[:3, :3]).reshape(9))
    return solve_arm_qpos(stock_cls, seed, T_base_mount[:3, 3], quat)

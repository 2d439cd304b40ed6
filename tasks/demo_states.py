"""Demonstration states on any robot: the palm where the hand had it, the fingers as far as the robot allows.

A demonstration state (``DemoState``) is written for the α = 0 robot: the six
elbow joints and the Adroit hand's 24 joints relative to the forearm mount,
which sits at the α = 0 robot's home mount pose. What the state *means* is the
pose of the palm and the fingers' joints. On the robot at another α:

1. the state's 30 joints are clipped into α's joint ranges (a finger keeps its
   demonstration value wherever α's range allows it; a joint that α has
   narrowed or frozen stops at its limit);
2. the palm's pose is the α = 0 palm's, computed with the α = 0 hand's own
   kinematics from the unclipped joints;
3. the arm's joints (inverse kinematics from the robot's start pose) put the
   arm's end effector where the palm's pose, the clipped joints and α's forearm
   require: the arm takes up whatever the elbow, the wrist and the shorter
   forearm no longer can;
4. the confinement is then anchored at that end-effector pose (the robot's reset does it).

At α = 0 step 1 changes nothing and step 3 returns the arm's start pose; on a
stock robot (robosuite's ``Sawyer`` + ``RethinkGripper``, ``Jaco`` +
``JacoThreeFingerGripper``) the palm is where the α = 1 robot's palm is
relative to the end effector, so a stock arm starts exactly where the α = 1
robot does.
"""
from __future__ import annotations

import functools

import mujoco
import numpy as np

from herd_robosuite.handscene import QPOS_NAMES, pose_matrix
from herd_robosuite.models.grippers import hand_xml_file
from herd_robosuite.models.robots import solve_arm_qpos
from herd_robosuite.models.space import load_space

MOUNT, PALM = "mount", "palm"  # the hand's root body (on the arm's end effector) and its palm body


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

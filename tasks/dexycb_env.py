"""``HerdDexYCB``: grasp the object of a DexYCB demonstration and bring it to where the human left it.

One robosuite ``ManipulationEnv``; the scene is an argument (``scene=`` an
embedded scene name or a DexYCB sequence folder, see ``herd_robosuite.tasks.scenes``).

**Placement.** A demonstration's states live in the table frame (table top
z = 0): the forearm mount (origin of the six elbow joints), the hand's joints
and the object's pose. Every herd robot starts its palm at the same pose in the
robot base frame (``PALM_HOME_POS/QUAT``, one home per arm), so its mount at elbow joints 0 has a
fixed pose ``T_world_mount``; the table frame is put at
``T_world_table = T_world_mount · T_table_mount⁻¹`` and the table top at that
height, centred under the table frame's origin. With the demonstration's elbow and hand joints the α = 0 robot's hand
is then exactly where the demonstration's hand is, relative to the object.
Stock robots (``Sawyer``, ``Jaco``, ``Panda``) get the same placement relative to
their own base (computed with the α = 0 hand's forearm); a stock ``Sawyer`` or
``Jaco`` also starts its arm where its target's alpha = 1 robot starts, a setting
of the task (robosuite's own start pose is 0.28 / 0.59 rad away from it). A demonstration whose
forearm mount is not held as the robots hold theirs (a side approach, or states retargeted
with ``--fit-mount``) would tilt that table: it is levelled instead, turned about the middle
of the forearm (mount to first palm), and the mount keeps the demonstration's orientation
relative to it, so the arm's start (``map_state``'s inverse kinematics) turns the hand as
the human did. A forearm more than ``FOREARM_HEADING_TILT`` from vertical also sets the
table's heading, so that the arm reaches along it from where the human stood; nearer
vertical, the heading is the one nearest the robots' mount. An orientation the arm cannot
reach is an error of that inverse kinematics.

**Task.** The object starts at the demonstration's first pose, the goal is its
last pose (a ghost copy: visual only, no collision). Per step the object is *at
the goal* when it is within ``goal_pos_tol`` (5 cm) of the goal position and its
rotation differs from the goal's by at most ``goal_angle_tol`` (30°). The
episode succeeds when that holds for at least ``success_steps`` (30) of the
episode's steps (horizon 200 at 20 Hz). Reward is sparse: ``reward_scale`` on
every step at the goal, else 0. ``info`` carries ``success`` (this step),
``success_steps`` (so far) and ``episode_success``.

**Observations** (modality "object", concatenated into ``object-state``; sizes
are the same for every robot and α; world frame, quaternions x, y, z, w as
robosuite's):

====================== ==== ==========================================================
``object_pos``          3   object body position
``object_quat``         4   object orientation
``object_linvel``       3   object linear velocity (of its body origin, world frame)
``object_angvel``       3   object angular velocity (world frame)
``goal_pos``            3   goal position
``goal_quat``           4   goal orientation
``object_to_goal_pos``  3   goal_pos - object_pos
``object_to_goal_angle`` 1  rotation angle between object and goal (rad)
``palm_pos``            3   hand's palm body (herd robots), the alpha = 1 palm (stock Sawyer/Jaco), else the grip site
``palm_quat``           4   its orientation
``object_to_palm_pos``  3   palm_pos - object_pos
====================== ==== ==========================================================

The hand's joint positions and velocities (elbow joints, Adroit joints and the
synchronised joints of the evolving gripper) are robosuite's
``robot0_gripper_qpos``/``robot0_gripper_qvel`` in ``robot0_proprio-state``.

**Demonstration states** (reverse curriculum): ``demo_state(t)`` is frame ``t``
of the scene's state trajectory in the world frame, ``reset_to_state(state)``
resets the episode with the object there and the robot mapped onto the state
(``map_state``, ``herd_robosuite.tasks.demo_states``): the palm where the
alpha = 0 hand has it, turned by the fraction mean(alpha) of the grasp
correspondence (at alpha = 1 the gripper above the object, its jaws across it),
the hand's joints clipped into the robot's ranges, the arm's joints (inverse
kinematics) taking up the rest, the confinement anchored there. It works on
herd robots at any alpha and on the stock ``Sawyer``/``Jaco``, which start
where their target's alpha = 1 robot starts. ``demo_action(t)`` is
the action whose hand servo targets are that frame's joints.
"""
from __future__ import annotations

import functools
from collections import OrderedDict
from dataclasses import dataclass

import mujoco
import numpy as np
from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BallObject, BoxObject, CylinderObject
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.observables import Observable, sensor

from herd_robosuite.demos.handscene import QPOS_NAMES, pose_matrix
from herd_robosuite.models.morph import actuated_syncs, sync_specs
from herd_robosuite.models.robots import arm_start_qpos, forearm_length, mount_home_pose
from herd_robosuite.models.space import load_space
from herd_robosuite.demos.state_trajectory import StateTrajectory
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.objects.ycb import EMBEDDED_YCB
from herd_robosuite.tasks.scenes import get_scene

DEFAULT_SCENE = "008_pudding_box_synthetic"
GOAL_POS_TOL = 0.05  # m
GOAL_ANGLE_TOL = np.deg2rad(30.0)  # rad
SUCCESS_STEPS = 30  # steps at the goal for an episode to succeed
LEVEL_TOL = 1e-9  # rad: a table frame tilted less than this is level (rounding) and kept as it is
# A demonstration's forearm this far from vertical says where the human stood: the table is turned so
# that the robot's arm reaches along it (nearer vertical, the table keeps the mount's nearest heading).
FOREARM_HEADING_TILT = np.deg2rad(30.0)
HAND_PREFIX = "gripper0_right_"  # robosuite's prefix of the (first) gripper's names
# Stock robots whose herd target's alpha = 1 robot they are: demonstration states map onto them.
STOCK_TARGETS = {"Sawyer": "sawyer", "Jaco": "jaco"}


def _quat_wxyz(R) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q


def tilt_of(T) -> float:
    """Angle (rad) between the z axis of the frame ``T`` (4x4, in the world) and the world's z."""
    return float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))


def level_about(T, pivot, yaw: float) -> np.ndarray:
    """``T`` turned about the world point ``pivot`` until it is level with heading ``yaw`` (rad about world z).

    The point of ``T``'s frame at ``pivot`` stays there.
    """
    R, p = T[:3, :3], T[:3, 3]
    c, s = np.cos(yaw), np.sin(yaw)
    level = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    turn = level @ R.T  # the world-frame rotation taking R to level
    pivot = np.asarray(pivot, dtype=float)
    out = np.eye(4)
    out[:3, :3] = level
    out[:3, 3] = turn @ (p - pivot) + pivot
    return out


def nearest_yaw(R) -> float:
    """The heading (rad about world z) of the level rotation nearest to ``R``: it maximises ``trace(Rz(yaw)ᵀ R)``."""
    return float(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1]))


def heading_of(direction) -> float:
    """Heading (rad about world z) of a vector's horizontal part."""
    return float(np.arctan2(direction[1], direction[0]))


def normalised_servo_targets(targets, lo, hi) -> np.ndarray:
    """Servo targets in the [-1, 1] of robosuite's action, by the servos' control ranges ``lo``..``hi``."""
    return np.clip(2.0 * (np.asarray(targets) - lo) / np.maximum(hi - lo, 1e-12) - 1.0, -1.0, 1.0)


def quat_angle(q1_wxyz, q2_wxyz) -> float:
    """Rotation angle (rad, in [0, π]) between two orientations."""
    d = abs(float(np.dot(q1_wxyz, q2_wxyz)) / (np.linalg.norm(q1_wxyz) * np.linalg.norm(q2_wxyz)))
    return 2.0 * float(np.arccos(min(1.0, d)))


def _subtree(model, body: int) -> set:
    """``body`` and every body below it."""
    out = {int(body)}
    for b in range(int(body) + 1, model.nbody):
        if int(model.body_parentid[b]) in out:
            out.add(b)
    return out


@dataclass(frozen=True)
class DemoState:
    """One state of a demonstration in the environment's world frame."""

    hand_qpos: np.ndarray  # [30] ``QPOS_NAMES`` order: ARTx..ARRz, WRJ1..THJ0
    object_pos: np.ndarray  # [3]
    object_quat_wxyz: np.ndarray  # [4]
    frame: int = -1  # demonstration frame it came from (-1: not from one)


class HerdDexYCB(ManipulationEnv):
    """Bring the demonstration's object to its final pose (see the module docstring).

    Args beyond robosuite's usual ones (``robots``, ``controller_configs``, ...,
    as in ``Lift``):
        scene: embedded scene name or DexYCB sequence folder.
        states: "retargeted" (default), "true" (synthetic scenes) or a ``StateTrajectory``.
        goal_pos_tol, goal_angle_tol: the per-step goal test (m, rad).
        success_steps: steps at the goal for the episode to succeed.
        accept_poor_fit: use states whose retargeting fit is poor
            (:meth:`~herd_robosuite.demos.state_trajectory.StateTrajectory.fit_quality`); refused by default.
    """

    def __init__(
        self,
        robots,
        scene=DEFAULT_SCENE,
        states="retargeted",
        goal_pos_tol=GOAL_POS_TOL,
        goal_angle_tol=GOAL_ANGLE_TOL,
        success_steps=SUCCESS_STEPS,
        accept_poor_fit=False,
        env_configuration="default",
        controller_configs=None,
        gripper_types="default",
        base_types="default",
        initialization_noise="default",
        table_full_size=(0.8, 0.8, 0.05),
        table_friction=(1.0, 5e-3, 1e-4),
        use_camera_obs=False,
        use_object_obs=True,
        reward_scale=1.0,
        reward_shaping=False,
        has_renderer=False,
        has_offscreen_renderer=False,
        render_camera="frontview",
        render_collision_mesh=False,
        render_visual_mesh=True,
        render_gpu_device_id=-1,
        control_freq=20,
        lite_physics=True,
        horizon=200,
        ignore_done=False,
        hard_reset=True,
        camera_names="agentview",
        camera_heights=256,
        camera_widths=256,
        camera_depths=False,
        camera_segmentations=None,
        renderer="mjviewer",
        renderer_config=None,
        seed=None,
    ):
        if reward_shaping:
            raise ValueError("HerdDexYCB has only the sparse reward (reward_shaping=False)")
        self.scene = get_scene(scene)
        if isinstance(states, StateTrajectory):
            self.states = states
        else:
            self.states = self.scene.load_states(states)
        quality = self.states.fit_quality()
        if quality is not None and quality["problems"] and not accept_poor_fit:
            raise ValueError(f"scene {self.scene.name}: the retargeted states are a poor fit "
                             f"({'; '.join(quality['problems'])}); retarget again, or pass accept_poor_fit=True")
        if self.states.frame != "table":
            raise ValueError(f"scene {self.scene.name}: states must be in the table frame, got frame {self.states.frame!r}")
        self.goal_pos_tol, self.goal_angle_tol = float(goal_pos_tol), float(goal_angle_tol)
        self.success_steps_required = int(success_steps)
        self.table_full_size = table_full_size
        self.table_friction = table_friction
        self.use_object_obs = use_object_obs
        self.reward_scale = reward_scale
        self.success_steps = 0
        super().__init__(
            robots=robots, env_configuration=env_configuration, controller_configs=controller_configs,
            base_types=base_types, gripper_types=gripper_types, initialization_noise=initialization_noise,
            use_camera_obs=use_camera_obs, has_renderer=has_renderer, has_offscreen_renderer=has_offscreen_renderer,
            render_camera=render_camera, render_collision_mesh=render_collision_mesh,
            render_visual_mesh=render_visual_mesh, render_gpu_device_id=render_gpu_device_id,
            control_freq=control_freq, lite_physics=lite_physics, horizon=horizon, ignore_done=ignore_done,
            hard_reset=hard_reset, camera_names=camera_names, camera_heights=camera_heights,
            camera_widths=camera_widths, camera_depths=camera_depths, camera_segmentations=camera_segmentations,
            renderer=renderer, renderer_config=renderer_config, seed=seed,
        )

    # ----------------------------------------------------------------- placement
    @property
    def is_herd_robot(self) -> bool:
        return hasattr(self.robots[0].robot_model, "target") and hasattr(self.robots[0].robot_model, "space")

    def _table_frame(self) -> np.ndarray:
        """``T_world_table`` for the robot as placed (module docstring)."""
        arm = self.robots[0].robot_model
        root = arm._elements["root_body"]
        base_pos = np.array([float(v) for v in root.get("pos", "0 0 0").split()])
        base_quat = np.array([float(v) for v in root.get("quat", "1 0 0 0").split()])
        target = getattr(arm, "target", "sawyer")
        mount_pos, mount_quat = mount_home_pose(type(arm), forearm_length(target, 0.0))
        self.base_to_world = pose_matrix(base_pos, base_quat)
        T_world_mount = self.base_to_world @ pose_matrix(mount_pos, mount_quat)
        mount_in_table = pose_matrix(self.states.mount_pos, self.states.mount_quat_wxyz)
        T = T_world_mount @ np.linalg.inv(mount_in_table)
        self.mount0_to_world = T_world_mount  # where the alpha = 0 robot's mount is: the demonstration's frame
        if tilt_of(T) > LEVEL_TOL:
            # The demonstration's forearm is not held as the robots hold theirs (a side approach, a
            # free-mount fit): level the table; the mount keeps the demonstration's orientation on it,
            # and the arm's start (``map_state``) turns the hand there.
            forearm = mount_in_table[:3, :3] @ demo_states.forearm_axis(target)  # mount -> palm, table frame
            if np.hypot(*forearm[:2]) > np.sin(FOREARM_HEADING_TILT):
                # The forearm comes from where the human stood: the arm stands there, reaching along it.
                reach = T_world_mount[:3, 3] - self.base_to_world[:3, 3]
                yaw = heading_of(reach) - heading_of(forearm)
            else:
                yaw = nearest_yaw(T[:3, :3])  # the mount as near the robots' orientation as a level table allows
            # Turn about the forearm's middle (mount to the first frame's palm): the α = 0 arm holds the
            # mount, the α = 1 arm the palm itself, and a horizontal forearm (0.4 m) keeps both in reach.
            palm0 = T @ mount_in_table @ demo_states.palm_in_mount(target, self.states.hand_qpos[0], end=0)
            T = level_about(T, (T_world_mount[:3, 3] + palm0[:3, 3]) / 2, yaw)
            self.mount0_to_world = T @ mount_in_table
        return T

    def _load_model(self):
        super()._load_model()
        robot = self.robots[0]
        xpos = robot.robot_model.base_xpos_offset["table"](self.table_full_size[0])
        robot.robot_model.set_base_xpos(xpos)
        self.target = getattr(robot.robot_model, "target", None) or STOCK_TARGETS.get(type(robot.robot_model).__name__)
        if self.target is not None and not self.is_herd_robot:
            # A task setting, not the robot's: the stock arm starts where its target's alpha = 1 robot starts.
            robot.init_qpos = arm_start_qpos(type(robot.robot_model), forearm_length(self.target, 1.0))
        self.table_to_world = self._table_frame()
        R, p = self.table_to_world[:3, :3], self.table_to_world[:3, 3]
        self.table_offset = p.copy()  # the table top centred under the table frame's origin (the AprilTag)
        arena = TableArena(table_full_size=self.table_full_size, table_friction=self.table_friction,
                           table_offset=self.table_offset)
        arena.set_origin([0, 0, 0])
        self.object = self.scene.make_object("object")
        self.goal = self._make_goal_marker()
        self.object_start_pos = self.states.object_pos[0] @ R.T + p
        self.object_start_quat = _quat_wxyz(R @ pose_matrix(np.zeros(3), self.states.object_quat_wxyz[0])[:3, :3])
        self.goal_pos = self.states.object_pos[-1] @ R.T + p
        self.goal_quat = _quat_wxyz(R @ pose_matrix(np.zeros(3), self.states.object_quat_wxyz[-1])[:3, :3])
        half = np.asarray(self.table_full_size[:2]) / 2
        if np.any(np.abs(self.object_start_pos[:2] - self.table_offset[:2]) > half):
            raise ValueError(f"scene {self.scene.name}: the object starts off the table at {self.object_start_pos.round(3)}")
        goal_body = self.goal.get_obj()
        goal_body.set("pos", " ".join(repr(float(v)) for v in self.goal_pos))
        goal_body.set("quat", " ".join(repr(float(v)) for v in self.goal_quat))
        self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[r.robot_model for r in self.robots],
                                      mujoco_objects=[self.object, self.goal])

    def _make_goal_marker(self):
        """A visual-only copy of an embedded primitive (or a 1 cm ball for a mesh object) at the goal."""
        spec = EMBEDDED_YCB.get(self.scene.ycb_class) if self.scene.embedded_object else None
        rgba = [0.2, 0.9, 0.2, 0.3]
        common = dict(name="goal", joints=None, obj_type="visual", rgba=rgba)
        if spec is None:
            return BallObject(size=[0.01], **common)
        if spec.shape == "box":
            return BoxObject(size=list(spec.half_extents), **common)
        return CylinderObject(size=[spec.size_m[0] / 2, spec.size_m[1] / 2], **common)

    # ----------------------------------------------------------------- references
    def _setup_references(self):
        super()._setup_references()
        model = self.sim.model._model
        self.object_body_id = self.sim.model.body_name2id(self.object.root_body)
        joint = model.joint(self.object.joints[0])
        self._object_qpos = slice(int(joint.qposadr[0]), int(joint.qposadr[0]) + 7)
        self._object_qvel = slice(int(joint.dofadr[0]), int(joint.dofadr[0]) + 6)
        robot = self.robots[0]
        self._eef_body_id = self.sim.model.body_name2id(robot.robot_model.eef_name["right"])
        if self.is_herd_robot:
            self.palm_body_id = self.sim.model.body_name2id(f"{HAND_PREFIX}palm")
            self._palm = ("body", self.palm_body_id)
            names = [f"{HAND_PREFIX}{n}" for n in QPOS_NAMES]
            self._hand_joints = np.array([model.joint(n).id for n in names])
            self._hand_qpos = np.array([model.joint(n).qposadr[0] for n in names])
            self._hand_qvel = np.array([model.joint(n).dofadr[0] for n in names])
            self._hand_actuators = np.array([model.actuator(f"{HAND_PREFIX}A_{n}").id for n in QPOS_NAMES])
            self._scratch = mujoco.MjData(model)  # kinematics of mapped states, apart from the simulation
            grip = {HAND_PREFIX + s["name"]: s["command_sign"] for s in actuated_syncs(load_space(self.target))}
        elif self.target is not None:
            # The alpha = 1 robot's palm, rigidly fixed to the end effector: where its observations are taken.
            hand1, _, _ = demo_states.hand_alone(self.target, 1)
            frozen = demo_states.clip_to_ranges(hand1, [hand1.joint(n).id for n in QPOS_NAMES], np.zeros(len(QPOS_NAMES)))
            self._palm = ("eef", self._eef_body_id, demo_states.palm_in_mount(self.target, frozen, end=1))
            # ... and its fingers start as the alpha = 1 robot's (Jaco: open, where robosuite's are half closed).
            gripper = robot.gripper["right"]
            space = load_space(self.target)
            start = {HAND_PREFIX + s["stock_joint"]: s["init"] for s in sync_specs(space).values()}
            self._stock_grip_qpos = np.array([model.joint(j).qposadr[0] for j in gripper.joints])
            self._stock_grip_start = np.array([start[j] for j in gripper.joints])
            grip = {HAND_PREFIX + s["stock_joint"]: s["command_sign"] for s in actuated_syncs(space)}
        else:
            site = self.robots[0].gripper["right"].important_sites["grip_site"]
            self._palm = ("site", self.sim.model.site_name2id(site))
            grip = {}
        # The grip's driven joints, the direction that closes each (+1 closes: ``command_sign`` is where
        # that command moves the joint) and the bodies each moves: reset_to_state closes them on a held object.
        self._grip_closing = [(model.joint(name).id, float(sign), _subtree(model, model.joint(name).bodyid[0]))
                              for name, sign in grip.items()]
        self._robot_bodies = _subtree(model, self._eef_body_id)  # the hand or gripper, on the end effector

    # ----------------------------------------------------------------- observations
    def _palm_pose(self):
        """The palm (herd robots), the alpha = 1 palm's pose on a stock target robot, or another robot's grip site."""
        kind, i = self._palm[:2]
        data = self.sim.data._data
        if kind == "body":
            return data.xpos[i], data.xquat[i]
        if kind == "eef":
            T = pose_matrix(data.xpos[i], data.xquat[i]) @ self._palm[2]
            return T[:3, 3], _quat_wxyz(T[:3, :3])
        return data.site_xpos[i], _quat_wxyz(data.site_xmat[i])

    def _setup_observables(self):
        observables = super()._setup_observables()
        if not self.use_object_obs:
            return observables
        data = self.sim.data._data

        def xyzw(q):
            return np.array([q[1], q[2], q[3], q[0]])

        @sensor(modality="object")
        def object_pos(obs_cache):
            return data.xpos[self.object_body_id].copy()

        @sensor(modality="object")
        def object_quat(obs_cache):
            return xyzw(data.xquat[self.object_body_id])

        @sensor(modality="object")
        def object_linvel(obs_cache):
            return data.qvel[self._object_qvel][:3].copy()

        @sensor(modality="object")
        def object_angvel(obs_cache):  # a free joint's angular velocity is in the body frame
            return data.xmat[self.object_body_id].reshape(3, 3) @ data.qvel[self._object_qvel][3:]

        @sensor(modality="object")
        def goal_pos(obs_cache):
            return self.goal_pos.copy()

        @sensor(modality="object")
        def goal_quat(obs_cache):
            return xyzw(self.goal_quat)

        @sensor(modality="object")
        def object_to_goal_pos(obs_cache):
            return self.goal_pos - data.xpos[self.object_body_id]

        @sensor(modality="object")
        def object_to_goal_angle(obs_cache):
            return np.array([quat_angle(data.xquat[self.object_body_id], self.goal_quat)])

        @sensor(modality="object")
        def palm_pos(obs_cache):
            return self._palm_pose()[0].copy()

        @sensor(modality="object")
        def palm_quat(obs_cache):
            return xyzw(self._palm_pose()[1])

        @sensor(modality="object")
        def object_to_palm_pos(obs_cache):
            return self._palm_pose()[0] - data.xpos[self.object_body_id]

        for s in (object_pos, object_quat, object_linvel, object_angvel, goal_pos, goal_quat, object_to_goal_pos,
                  object_to_goal_angle, palm_pos, palm_quat, object_to_palm_pos):
            observables[s.__name__] = Observable(name=s.__name__, sensor=s, sampling_rate=self.control_freq)
        return observables

    def _update_observables(self, force=False):
        """Sample observables only when asked (``_get_observations``), not after every substep.

        robosuite samples each observable at some substep within the control period, so a
        velocity could be up to a period old; here every observation is of the state
        ``step()`` returns in, computed once per step.
        """
        if force:
            super()._update_observables(force=True)

    def _get_observations(self, force_update=False):
        # After mj_step the body poses are those of the state before the last integration:
        # recompute them for the current qpos (kinematics only, ~tens of microseconds).
        mujoco.mj_kinematics(self.sim.model._model, self.sim.data._data)
        return super()._get_observations(force_update=True)

    # ----------------------------------------------------------------- episode
    def _reset_internal(self):
        super()._reset_internal()
        self.success_steps = 0
        qpos = self.sim.data._data.qpos
        qpos[self._object_qpos] = np.concatenate([self.object_start_pos, self.object_start_quat])
        self.sim.data._data.qvel[self._object_qvel] = 0.0
        if self.target is not None and not self.is_herd_robot:
            qpos[self._stock_grip_qpos] = self._stock_grip_start

    def object_at_goal(self) -> bool:
        """The per-step goal test: position within ``goal_pos_tol`` and angle within ``goal_angle_tol``."""
        qpos = self.sim.data._data.qpos[self._object_qpos]  # the current state (body poses lag a substep)
        pos, quat = qpos[:3], qpos[3:]
        return bool(np.linalg.norm(pos - self.goal_pos) <= self.goal_pos_tol
                    and quat_angle(quat, self.goal_quat) <= self.goal_angle_tol)

    def _check_success(self):
        return self.object_at_goal()

    @property
    def episode_success(self) -> bool:
        """At the goal for at least ``success_steps_required`` steps of this episode so far."""
        return self.success_steps >= self.success_steps_required

    def reward(self, action=None):
        at_goal = self.object_at_goal()
        return float(self.reward_scale if self.reward_scale is not None else 1.0) if at_goal else 0.0

    def _post_action(self, action):
        reward, done, info = super()._post_action(action)
        success = reward > 0.0 if self.reward_scale else self.object_at_goal()
        self.success_steps += int(success)
        info.update(success=bool(success), success_steps=self.success_steps, episode_success=self.episode_success)
        return reward, done, info

    # ----------------------------------------------------------------- demonstration states
    @property
    def num_demo_frames(self) -> int:
        return self.states.num_frames

    def demo_state(self, t: int) -> DemoState:
        """Frame ``t`` of the demonstration (negative counts from the end), in the world frame."""
        n = self.states.num_frames
        if not -n <= t < n:
            raise IndexError(f"demonstration frame {t} out of range for {n} frames")
        t = t % n
        R, p = self.table_to_world[:3, :3], self.table_to_world[:3, 3]
        quat = _quat_wxyz(R @ pose_matrix(np.zeros(3), self.states.object_quat_wxyz[t])[:3, :3])
        return DemoState(self.states.hand_qpos[t].copy(), self.states.object_pos[t] @ R.T + p, quat, t)

    def _require_hand(self, what: str):
        if not self.is_herd_robot:
            raise ValueError(f"{what} needs a herd robot (HerdSawyer/HerdJaco: the hand's joints); got {type(self.robots[0].robot_model).__name__}")

    def _require_target(self, what: str):
        if self.target is None:
            raise ValueError(f"{what} needs a herd robot or a stock robot of a herd target ({sorted(STOCK_TARGETS)}); "
                             f"got {type(self.robots[0].robot_model).__name__}")

    @functools.cached_property
    def _grasp_track(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Per demonstration frame: the grasp correspondence, and how far the hand has closed in on the object.

        At each frame the gripper's grasp frame takes the hand's grasp axes
        (``demo_states.HAND_GRASP_AXES``) over the object's centre. Before the hand
        closes in, it stands as high above the object as the hand's lowest tip is
        (never lower than the object's top), plus the gripper's own reach past its
        grasp origin: clear of the object, jaws across it, where closing after a
        descent grasps it. As the hand closes in (``demo_states.closing_in``), the
        gripper descends with it, until, from the frame the hand wraps the object on
        (the lift and the carry included), it holds the object as deep between its
        jaws as they take it (its grasp origin at the object's centre, or where the
        object's top meets ``demo_states.gripper_throat``), where :meth:`reset_to_state`
        closes its jaws on it.
        """
        reach = demo_states.gripper_reach(self.target)
        frames, lifted = [], []
        start = self.demo_state(0).object_pos
        for t in range(self.num_demo_frames):
            state = self.demo_state(t)
            lifted.append(np.linalg.norm(state.object_pos - start) > demo_states.LIFTED)
            hand = np.asarray(state.hand_qpos, dtype=float)
            palm = self.mount0_to_world @ demo_states.palm_in_mount(self.target, hand, end=0)
            approach = palm[:3, :3] @ demo_states.HAND_GRASP_AXES[:, 2]
            tips = demo_states.tips_in_palm(self.target, 0, hand) @ palm[:3, :3].T + palm[:3, 3]
            top = self.object_reach(-approach, state.object_quat_wxyz)  # the object's top, seen from the gripper
            lowest = float(np.min((state.object_pos - tips) @ approach))
            footprint = [max(self.object_reach(s * axis, state.object_quat_wxyz) for s in (1, -1))
                         for axis in (palm[:3, :3] @ demo_states.HAND_GRASP_AXES[:, i] for i in (0, 1))]
            held = max(top - demo_states.gripper_throat(self.target, footprint), 0.0)  # as deep as the jaws take it
            frames.append((np.linalg.solve(palm, np.append(state.object_pos, 1.0))[:3], lowest, top, held))
        closing = demo_states.closing_in([f[1] for f in frames], frames[0][2], lifted)
        correspondences = [
            demo_states.grasp_correspondence(self.target, object_in_palm, (1.0 - c) * (max(lowest, top) + reach) + c * held)
            for (object_in_palm, lowest, top, held), c in zip(frames, closing)]
        return correspondences, closing

    def grasp_correspondence_at(self, t: int) -> np.ndarray:
        """The α = 1 palm in the α = 0 palm's frame at demonstration frame ``t`` (:attr:`_grasp_track`)."""
        return self._grasp_track[0][t % self.num_demo_frames]

    def grasp_closing(self, t: int) -> float:
        """How far the hand has closed in on the object at frame ``t``: 0 at the first, 1 once it holds it."""
        return float(self._grasp_track[1][t % self.num_demo_frames])

    @property
    def grasp_correspondence(self) -> np.ndarray:
        """The grasp correspondence at the first frame, where episodes start: the gripper above the object, open."""
        return self.grasp_correspondence_at(0)

    def object_reach(self, direction, quat_wxyz=None) -> float:
        """How far the object's collision geoms reach from its origin along ``direction`` (world).

        With the object at orientation ``quat_wxyz`` (default: its start's).
        """
        model = self.sim.model._model
        quat = self.object_start_quat if quat_wxyz is None else quat_wxyz
        R_object = pose_matrix(np.zeros(3), quat)[:3, :3]
        reach = 0.0
        for g in np.flatnonzero(model.geom_bodyid == self.object_body_id):
            if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
                continue
            R = R_object @ pose_matrix(np.zeros(3), model.geom_quat[g])[:3, :3]
            reach = max(reach, demo_states.box_reach(model, g, R, R_object @ model.geom_pos[g], direction))
        return reach

    @property
    def grasp_progress(self) -> float:
        """How far the palm has turned from the hand's grip to the gripper's: the mean of alpha (1 on a stock robot)."""
        if not self.is_herd_robot:
            return 1.0
        alpha = getattr(self, "herd_alpha", None)  # set_alpha's; a robot built outside make_env has its build's
        return float(np.mean(self.robots[0].robot_model.alpha if alpha is None else alpha))

    def map_state(self, state: DemoState | int, backoff: float = 0.0) -> tuple[np.ndarray, np.ndarray | None]:
        """The arm's joints and the hand's 30 joints that put this robot in ``state`` (``tasks.demo_states``).

        The palm takes the pose the state gives the alpha = 0 hand, moved by the fraction
        :attr:`grasp_progress` of :attr:`grasp_correspondence`; the hand's joints are the
        state's clipped into this robot's ranges, and the arm (inverse kinematics from its
        start pose) takes up the rest. On a stock robot the hand joints are None and the
        palm is the alpha = 1 robot's. ``backoff`` (m) moves the palm that far straight
        away from the state's object.
        """
        self._require_target("map_state")
        if not isinstance(state, DemoState):
            state = self.demo_state(int(state))
        hand = np.asarray(state.hand_qpos, dtype=float)
        if hand.shape != (len(QPOS_NAMES),):
            raise ValueError(f"hand_qpos must have {len(QPOS_NAMES)} values ({QPOS_NAMES}), got shape {hand.shape}")
        frame = max(state.frame, 0)  # a state not from the demonstration is placed as its first frame is
        palm_to_world = (self.mount0_to_world @ demo_states.palm_in_mount(self.target, hand, end=0)
                         @ demo_states.correspondence_at(self.grasp_correspondence_at(frame), self.grasp_progress))
        if backoff:
            away = palm_to_world[:3, 3] - np.asarray(state.object_pos, dtype=float)
            palm_to_world[:3, 3] += backoff * away / np.linalg.norm(away)
        robot = self.robots[0]
        if self.is_herd_robot:
            model = self.sim.model._model
            joints = demo_states.clip_to_ranges(model, self._hand_joints, hand)
            palm_to_mount = demo_states.relative_pose(model, self._scratch, self._hand_qpos, joints,
                                                      self._eef_body_id, self.palm_body_id)
            stock_cls = robot.robot_model.stock
        else:
            joints, palm_to_mount, stock_cls = None, self._palm[2], type(robot.robot_model)
        mount_to_base = np.linalg.inv(self.base_to_world) @ palm_to_world @ np.linalg.inv(palm_to_mount)
        arm = demo_states.arm_qpos_for_mount(stock_cls, np.asarray(robot.init_qpos, dtype=float), mount_to_base)
        return arm, joints

    def reset_to_state(self, state: DemoState | int) -> OrderedDict:
        """Start an episode at ``state`` (or demonstration frame ``state``): palm and fingers where it has them, the object.

        The robot is put there by :meth:`map_state` (on any alpha, and on a stock robot of
        a herd target); the confinement is anchored at the arm's new end-effector pose.
        Velocities are zero and the hand's servo targets are its joints, so the hand holds
        the pose. On a frame where the hand holds the object (:meth:`grasp_closing` 1),
        the grip's joints close until they touch it. Returns the observations, as ``reset()``.
        """
        if not isinstance(state, DemoState):
            state = self.demo_state(int(state))
        arm, hand = self.map_state(state)
        self._reset_with_arm(arm)
        if hand is not None and state.frame > 0 and 0.0 < self.grasp_progress < 1.0 and self.grasp_closing(state.frame) > 0:
            # Judged on the reset's joints (the gripper's, the confinement's), not on where the last episode left them.
            backed_arm, hand = self._out_of_object(state, arm, hand)
            if backed_arm is not arm:
                self._reset_with_arm(backed_arm)
        model, data = self.sim.model._model, self.sim.data._data
        if hand is not None:
            data.qpos[self._hand_qpos] = hand
            data.qvel[self._hand_qvel] = 0.0
            lo, hi = model.actuator_ctrlrange[self._hand_actuators].T
            data.ctrl[self._hand_actuators] = np.clip(hand, lo, hi)
        data.qpos[self._object_qpos] = np.concatenate([state.object_pos, state.object_quat_wxyz])
        data.qvel[self._object_qvel] = 0.0
        if state.frame >= 0 and self.grasp_closing(state.frame) >= 1.0:
            self._close_grip_on_object()
        self.sim.forward()
        # The reset above updated the arm's controllers (Jacobian, mass matrix) before the hand and the
        # object were placed, with them where the last episode left them; their first step would use
        # those, so an episode would depend, in its last bits, on the one before it on the same env.
        for controller in self.robots[0].composite_controller.part_controllers.values():
            controller.update(force=True)
        return self._get_observations(force_update=True)

    def _reset_with_arm(self, arm: np.ndarray) -> None:
        """``reset()`` with the arm at ``arm``: the reset loads its controller there and anchors the confinement."""
        robot = self.robots[0]
        start = robot.init_qpos
        robot.init_qpos = arm
        try:
            self.reset()
        finally:
            robot.init_qpos = start

    def _penetration(self, state: DemoState, arm: np.ndarray, hand: np.ndarray) -> float:
        """How deep (m) the robot in this pose is in the state's object (kinematics and collision only)."""
        model, data = self.sim.model._model, self.sim.data._data
        data.qpos[self.robots[0]._ref_joint_pos_indexes] = arm
        data.qpos[self._hand_qpos] = hand
        data.qpos[self._object_qpos] = np.concatenate([state.object_pos, state.object_quat_wxyz])
        mujoco.mj_fwdPosition(model, data)
        return max([-c.dist for c in data.contact[:data.ncon] if self._touches_object(c, self._robot_bodies)],
                   default=0.0)

    def _out_of_object(self, state: DemoState, arm, hand, tolerance: float = 0.003, reach: float = 0.06,
                       halvings: int = 6):
        """The pose backed off the object, as little as takes it out (within ``tolerance``), at most ``reach``.

        Between the hand and the gripper a frame where the hand closes in on the object
        blends two grips: the palm has turned part of the way to the gripper's grasp, the
        fingers still curl as the hand's and the jaws have grown part of the way, and
        together they can start centimetres inside the object, which the first step
        would then throw. Backing the palm straight away from the object, by bisection,
        starts the robot on it instead; the hand's and the gripper's own frames
        (alpha 0 and 1) are never moved. A pose that needs no back-off is returned as the
        same arrays, which is how ``reset_to_state`` tells that it need not reset again.
        """
        if self._penetration(state, arm, hand) <= tolerance:
            return arm, hand
        near, far = 0.0, reach  # ``near`` is in the object; ``far`` is taken to be out of it
        best = self.map_state(state, backoff=far)
        for _ in range(halvings):
            middle = (near + far) / 2
            pose = self.map_state(state, backoff=middle)
            if self._penetration(state, *pose) <= tolerance:
                far, best = middle, pose
            else:
                near = middle
        return best

    def _close_grip_on_object(self, increments: int = 40) -> None:
        """Close each driven grip joint from where it is toward its closed limit, until it touches the object.

        The hand's demonstration holds the object with its fingers; a gripper mapped onto
        that frame must hold it with its jaws, whose joints the demonstration does not
        have. Each stops at its first contact with the object (within 1/``increments``
        of its travel), so the jaws start on the object's faces, neither open nor in it.
        """
        model, data = self.sim.model._model, self.sim.data._data
        for joint, sign, bodies in self._grip_closing:
            adr = model.jnt_qposadr[joint]
            start, closed = float(data.qpos[adr]), model.jnt_range[joint][1 if sign > 0 else 0]
            for value in np.linspace(start, closed, increments + 1)[1:]:
                data.qpos[adr] = value
                mujoco.mj_fwdPosition(model, data)
                if any(self._touches_object(data.contact[i], bodies) for i in range(data.ncon)):
                    break

    def _touches_object(self, contact, bodies: set) -> bool:
        """Whether ``contact`` is between the object and one of ``bodies``, touching or in it."""
        model = self.sim.model._model
        pair = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
        return contact.dist <= 0.0 and self.object_body_id in pair and bool(pair & bodies)

    def hand_action(self, hand_qpos) -> np.ndarray:
        """The full action (arm held, grip open) whose hand servo targets are ``hand_qpos`` [30]."""
        self._require_hand("hand_action")
        model = self.sim.model._model
        lo, hi = model.actuator_ctrlrange[self._hand_actuators].T
        action = np.zeros(self.action_dim)
        low, _ = self.action_spec
        gripper_dof = self.robots[0].gripper["right"].dof
        start = self.action_dim - gripper_dof
        action[start: start + len(QPOS_NAMES)] = normalised_servo_targets(hand_qpos, lo, hi)
        action[-1] = -1.0
        return action

    def demo_action(self, t: int) -> np.ndarray:
        """``hand_action`` of demonstration frame ``t``."""
        return self.hand_action(self.demo_state(t).hand_qpos)

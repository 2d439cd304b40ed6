"""The hand task's gymnasium environment: ``HerdDexYCB`` behind the adapter, resettable to demonstration frames.

:class:`HandTaskEnv`'s ``info["success"]`` is the *episode's* success (at the
goal for ``success_steps`` steps so far) — the flag the sampler reads from an
episode's last step — and it starts episodes at demonstration frames for the
reverse curriculum.

**Incremental servo targets** (the default on herd robots). The hand's 30
servos take, in robosuite's action, absolute targets in their control range.
For learning that is a poor parametrisation: a fresh policy's near-zero mean
sends every finger to mid-range and drops any object it starts holding, and
the retargeted demonstration states hold nothing on their own (the object
slips unless the fingers squeeze, which a state does not record). With
``servo_targets="incremental"`` the policy's hand action moves the targets:
``u <- clip(u + servo_rate * a, -1, 1)`` in normalised units, starting from the
targets the reset left (the hand's pose), so zero action holds the pose and
one consistent push squeezes. The targets are part of the state, so they are
appended to the observation (``hand_servo_targets``). The action layout is
unchanged: arm, then the hand's 30 servos, then the grip command.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces

from herd_robosuite.learning.gym_adapter import RobosuiteGymEnv
from herd_robosuite.learning.idle import IdleParts

SERVO_MODES = ("absolute", "incremental")
SERVO_RATE = 0.2  # normalised target change per unit of action and control step (a full sweep in 10 steps)
SERVO_TARGETS_KEY = "hand_servo_targets"
# The action's parts on herd robots (HerdDexYCB's hand_action order): the arm's
# controller, the six elbow joints, the two wrist joints, the 22 finger joints,
# the grip command of the synchronised fingers.
HAND_GROUPS = (("elbow", 6), ("wrist", 2), ("fingers", 22))
# robosuite's readings of the arm itself (robot prefix added), idle while the arm is confined.
ARM_OBSERVABLES = ("joint_pos", "joint_pos_cos", "joint_pos_sin", "joint_vel", "joint_acc", "eef_quat")


class HandTaskEnv(RobosuiteGymEnv):
    """``HerdDexYCB`` through the gymnasium adapter, resettable to demonstration frames.

    ``info["success"]`` is the episode's success so far; ``info["at_goal"]`` the
    per-step goal test.

    :param servo_targets: ``"absolute"`` (robosuite's action as it is) or
        ``"incremental"`` (herd robots only; see the module docstring).
    :param servo_rate: with incremental targets, the normalised target change per
        unit of action and step.
    :param end_on_success: end the episode (``terminated``) once it has succeeded;
        the rest of it could not change the outcome, and the sampler's steps go
        to episodes that still can.
    """

    def __init__(self, env, *, servo_targets: str = "absolute", servo_rate: float = SERVO_RATE,
                 end_on_success: bool = False, **kwargs):
        if servo_targets not in SERVO_MODES:
            raise ValueError(f"unknown servo_targets {servo_targets!r}; expected one of {SERVO_MODES}")
        if not (np.isfinite(servo_rate) and servo_rate > 0):
            raise ValueError(f"servo_rate must be a positive number, got {servo_rate}")
        super().__init__(env, **kwargs)
        self.servo_targets, self.servo_rate, self.end_on_success = servo_targets, float(servo_rate), end_on_success
        self._incremental = servo_targets == "incremental"
        if self._incremental:
            env._require_hand("incremental servo targets")
            groups = self.action_groups()
            self._hand = slice(groups[HAND_GROUPS[0][0]].start, groups[HAND_GROUPS[-1][0]].stop)
            self._targets = np.zeros(self._hand.stop - self._hand.start)
            size = self.observation_space.shape[0] + self._targets.size
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=self.obs_dtype)

    @property
    def observation_layout(self) -> list[tuple[str, int]]:
        layout = super().observation_layout
        return layout + [(SERVO_TARGETS_KEY, self._targets.size)] if self._incremental else layout

    def action_groups(self) -> dict[str, slice]:
        """Where the arm, elbow, wrist, finger and grip commands sit in the action (herd robots)."""
        self.env._require_hand("action_groups")
        start = self.env.action_dim - self.env.robots[0].gripper["right"].dof
        groups = {"arm": slice(0, start)}
        for name, size in HAND_GROUPS:
            groups[name] = slice(start, start + size)
            start += size
        groups["grip"] = slice(start, self.env.action_dim)
        return groups

    def set_alpha(self, alpha) -> None:
        """Move the herd robot to ``alpha`` in place (``evolution.set_alpha``); the next reset starts on it."""
        from herd_robosuite.evolution.manager import set_alpha

        if not self.env.is_herd_robot:
            raise ValueError(f"set_alpha needs a herd robot; this env's is {type(self.env.robots[0].robot_model).__name__}")
        alpha = np.asarray(alpha, dtype=float)
        if not np.array_equal(alpha, self.env.herd_alpha):
            set_alpha(self.env, alpha)

    def idle_parts(self, alpha=None) -> IdleParts:
        """What the robot at ``alpha`` (default: this env's) cannot move and never shows changing.

        On herd robots (:meth:`ParameterSpace.idle`): while the arm is confined, the arm's
        action (neutral 0: hold the pose) and, where the space says the weld holds the arm
        still (``arm_readings_idle_when_confined``), the arm's own readings (joint positions,
        velocities, accelerations, the end effector's orientation); while the
        synchronised joints are frozen, the grip command (neutral: ``neutral_grip``) and
        those joints' positions and velocities. Nothing on a stock robot.
        """
        if not self.env.is_herd_robot:
            return IdleParts()
        robot = self.env.robots[0]
        idle = robot.robot_model.space.idle(robot.robot_model.alpha if alpha is None else alpha)
        groups, slices = self.action_groups(), self.observable_slices()
        actions, observations = [], []
        prefix = robot.robot_model.naming_prefix
        if idle["arm"]:
            actions += [(i, 0.0) for i in range(groups["arm"].start, groups["arm"].stop)]
        if idle["arm"] and robot.robot_model.space.arm_readings_idle_when_confined:
            for name in ARM_OBSERVABLES:
                where = slices.get(prefix + name)
                observations += [] if where is None else list(range(where.start, where.stop))
        if idle["grip"]:
            gripper = robot.gripper["right"]
            actions += [(i, gripper.neutral_grip) for i in range(groups["grip"].start, groups["grip"].stop)]
            sync = robot.robot_model.space.sync_joints
            offsets = [k for k, joint in enumerate(gripper.joints) if joint[len(gripper.naming_prefix):] in sync]
            for name in ("gripper_qpos", "gripper_qvel"):
                observations += [slices[prefix + name].start + k for k in offsets]
        return IdleParts(tuple(actions), tuple(observations))

    def _observe(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([observation, self._targets]) if self._incremental else observation

    def _read_targets(self) -> None:
        """The servo targets the reset left, normalised to [-1, 1] by the control ranges."""
        if self._incremental:
            ctrl = self.env.sim.data._data.ctrl[self.env._hand_actuators]
            self._targets = self.env.hand_action(ctrl)[self._hand]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        observation, info = super().reset(seed=seed, options=options)
        self._read_targets()
        return self._observe(observation), {"success": False, "at_goal": info["success"]}

    def step(self, action):
        if self._incremental:
            action = np.array(action, dtype=np.float64).reshape(self.action_space.shape)
            self._targets = np.clip(self._targets + self.servo_rate * action[self._hand], -1.0, 1.0)
            action[self._hand] = self._targets
        observation, reward, terminated, truncated, info = super().step(action)
        info["at_goal"] = info["success"]
        info["success"] = bool(self.env.episode_success)
        if self.end_on_success and info["success"]:
            terminated, truncated = True, False
        return self._observe(observation), reward, terminated, truncated, info

    def reset_to_state(self, state):
        """Start the episode at demonstration frame ``state`` (an int, or a ``DemoState``)."""
        observation = self.env.reset_to_state(state)
        self._read_targets()
        return self._observe(self._flatten(observation)), {"success": False, "at_goal": bool(self.env.object_at_goal())}

    @property
    def num_demo_frames(self) -> int:
        return self.env.num_demo_frames

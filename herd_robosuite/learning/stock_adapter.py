"""A policy of the evolving robot on robosuite's stock robot, through the alpha = 1 robot's interface.

At alpha = 1 the evolving robot *is* the stock robot (``herd check``), but its
observation and action keep the layout every robot of the evolution shares:
the hand's 30 joints (frozen there), the incremental hand servo targets, and
one grip command that is an absolute target. :class:`StockRobotAdapter`
presents robosuite's stock ``Sawyer`` + ``RethinkGripper`` (``Jaco`` +
``JacoThreeFingerGripper``) in ``HerdDexYCB`` with exactly that interface, so a
policy evolved to alpha = 1 runs on the stock robot unchanged.

Observations, in the alpha = 1 robot's order:

- ``object-state``: the stock env's own; ``HerdDexYCB`` measures the palm where
  the alpha = 1 robot's palm is on the end effector;
- ``robot0_proprio-state``: the stock robot's, with ``gripper_qpos`` /
  ``gripper_qvel`` widened to the hand's joints. The 30 joints frozen at
  alpha = 1 read as their fixed values (the episode's start state clipped into
  alpha = 1's ranges, as the alpha = 1 robot's reset leaves them) with zero
  velocity; each synchronised joint reads the stock joint it becomes
  (``stock_joint`` in the space), which places its finger identically;
- ``hand_servo_targets``: integrated from the policy's hand actions exactly as
  :class:`~herd_robosuite.learning.hand_env.HandTaskEnv` does on the alpha = 1
  robot (they move nothing there either).

Actions: the arm's part goes to the stock arm's controller as it is (the same
robosuite controller; the alpha = 1 robot's control site is the stock grip
site). The hand servos move frozen joints and are dropped. The grip command
``g`` is the alpha = 1 robot's absolute servo target in [-1, 1]; robosuite's
stock grippers instead integrate their action (``RethinkGripper`` moves its
command by 0.2 x sign(action) per step, ``JacoThreeFingerGripper`` by 0.01), so
no sequence of stock actions follows a target that moves faster. The adapter
therefore sets the stock gripper's command state (``current_action``, which
robosuite itself resets every episode) to the alpha = 1 robot's per-servo
commands and sends the stock gripper action 0, which ``format_action`` leaves
alone: the stock servos then receive exactly the targets the alpha = 1 servos
receive. The stock model, actuators and controllers are robosuite's.

Episodes start where the alpha = 1 robot's start (``HerdDexYCB`` places a stock
robot of a herd target there: arm, fingers, palm).
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from herd_robosuite.demos.handscene import QPOS_NAMES
from herd_robosuite.learning.hand_env import SERVO_RATE, SERVO_TARGETS_KEY, HandTaskEnv
from herd_robosuite.learning.idle import IdleParts
from herd_robosuite.models.morph import sync_specs
from herd_robosuite.models.space import load_space
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.dexycb_env import normalised_servo_targets


class StockRobotAdapter(gym.Env):
    """A stock-robot ``HerdDexYCB`` with the alpha = 1 robot's observation and action (module docstring).

    :param env: ``HerdDexYCB`` on robosuite's stock ``Sawyer`` or ``Jaco`` (default gripper).
    :param servo_rate: the incremental hand targets' rate (as the policy was trained with).
    :param end_on_success: end episodes once they succeed (as ``HandTaskEnv``).
    """

    def __init__(self, env, *, servo_rate: float = SERVO_RATE, end_on_success: bool = False):
        if env.target is None or env.is_herd_robot:
            raise ValueError(f"StockRobotAdapter needs HerdDexYCB on a stock robot of a herd target; got "
                             f"{type(env.robots[0].robot_model).__name__}")
        self.inner = HandTaskEnv(env, obs_dtype=np.float64, servo_targets="absolute", end_on_success=end_on_success)
        self.env, self.target, self.servo_rate = env, env.target, float(servo_rate)
        self.metadata = self.inner.metadata
        hand, _, _ = demo_states.hand_alone(self.target, 1)  # the alpha = 1 hand: its joints, ranges, servos
        self._hand = hand
        self._hand_joints = [hand.joint(name).id for name in QPOS_NAMES]
        self._servo_lo, self._servo_hi = hand.actuator_ctrlrange[[hand.actuator(f"A_{n}").id for n in QPOS_NAMES]].T
        # The alpha = 1 gripper_qpos: the hand's joints in its model's order; synchronised ones read stock joints.
        syncs = sync_specs(load_space(self.target))
        gripper = env.robots[0].gripper["right"]
        stock_adr = {j[len(gripper.naming_prefix):]: env.sim.model._model.joint(j) for j in gripper.joints}
        names = [hand.joint(i).name for i in range(hand.njnt)]
        self._frozen_slot = np.array([names.index(name) for name in QPOS_NAMES])
        self._sync_slot = np.array([k for k, name in enumerate(names) if name in syncs])
        self._sync_qpos = np.array([stock_adr[syncs[names[k]]["stock_joint"]].qposadr[0] for k in self._sync_slot])
        self._sync_qvel = np.array([stock_adr[syncs[names[k]]["stock_joint"]].dofadr[0] for k in self._sync_slot])
        self._n_hand_joints = len(names)
        # The grip: the alpha = 1 servo command of each stock gripper actuator's joint.
        model = env.sim.model._model
        by_stock_joint = {s["stock_joint"]: s for s in syncs.values() if "ctrlrange" in s}
        joints = [model.joint(int(model.actuator_trnid[model.actuator(a).id, 0])).name[len(gripper.naming_prefix):]
                  for a in gripper.actuators]
        self._grip_signs = np.array([by_stock_joint[j]["command_sign"] for j in joints])
        slices = self.inner.observable_slices()
        prefix = env.robots[0].robot_model.naming_prefix
        self._qpos_slice, self._qvel_slice = slices[prefix + "gripper_qpos"], slices[prefix + "gripper_qvel"]
        stock_dim = self.inner.observation_space.shape[0]
        widen = 2 * (self._n_hand_joints - self._qpos_slice.stop + self._qpos_slice.start)
        self._layout = [(key, size + (widen if key == prefix + "proprio-state" else 0))
                        for key, size in self.inner.observation_layout] + [(SERVO_TARGETS_KEY, len(QPOS_NAMES))]
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(stock_dim + widen + len(QPOS_NAMES),),
                                            dtype=np.float64)
        arm_dim = env.action_dim - gripper.dof
        self._arm = slice(0, arm_dim)
        self._hand_action = slice(arm_dim, arm_dim + len(QPOS_NAMES))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(arm_dim + len(QPOS_NAMES) + 1,), dtype=np.float32)
        self._frozen = np.zeros(len(QPOS_NAMES))
        self._targets = np.zeros(len(QPOS_NAMES))

    # ------------------------------------------------------------------ layout
    @property
    def observation_layout(self) -> list[tuple[str, int]]:
        return list(self._layout)

    def idle_parts(self) -> IdleParts:
        """Nothing is idle on the stock robot: its arm is free and its gripper moves."""
        return IdleParts()

    # ------------------------------------------------------------ translation
    def _start(self, hand_qpos) -> None:
        """The frozen joints and servo targets the alpha = 1 robot's reset leaves for these 30 joints."""
        self._frozen = demo_states.clip_to_ranges(self._hand, self._hand_joints, hand_qpos)
        ctrl = np.clip(self._frozen, self._servo_lo, self._servo_hi)  # as the alpha = 1 reset sets its servos
        self._targets = normalised_servo_targets(ctrl, self._servo_lo, self._servo_hi)

    def _observe(self, stock_obs: np.ndarray) -> np.ndarray:
        data = self.env.sim.data._data
        qpos, qvel = np.zeros(self._n_hand_joints), np.zeros(self._n_hand_joints)
        qpos[self._frozen_slot] = self._frozen
        qpos[self._sync_slot] = data.qpos[self._sync_qpos]
        qvel[self._sync_slot] = data.qvel[self._sync_qvel]
        a, b = self._qpos_slice, self._qvel_slice
        return np.concatenate([stock_obs[: a.start], qpos, stock_obs[a.stop: b.start], qvel, stock_obs[b.stop:],
                               self._targets])

    def stock_action(self, action) -> np.ndarray:
        """The stock robot's action for an alpha = 1 action; sets the stock gripper's command (module docstring)."""
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        self._targets = np.clip(self._targets + self.servo_rate * action[self._hand_action], -1.0, 1.0)
        gripper = self.env.robots[0].gripper["right"]
        commands = self._grip_signs * float(np.clip(action[-1], -1.0, 1.0))
        idle = np.zeros(gripper.dof)  # sign(0) = 0: format_action keeps its state and returns it per servo
        for state in (commands, commands[:1]):  # one state per servo (Rethink), or one for all (Jaco)
            gripper.current_action = state.copy()
            if np.allclose(gripper.format_action(idle), commands, atol=1e-12):
                break
        else:
            raise ValueError(f"{type(gripper).__name__}: no command state gives its servos the commands {commands}")
        return np.concatenate([action[self._arm], idle])

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.inner.reset(seed=seed, options=options)
        self._start(np.zeros(len(QPOS_NAMES)))
        return self._observe(obs), info

    def reset_to_state(self, state):
        if not hasattr(state, "hand_qpos"):
            state = self.env.demo_state(int(state))
        obs, info = self.inner.reset_to_state(state)
        self._start(state.hand_qpos)
        return self._observe(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.inner.step(self.stock_action(action))
        return self._observe(obs), reward, terminated, truncated, info

    @property
    def num_demo_frames(self) -> int:
        return self.env.num_demo_frames

    def close(self):
        self.inner.close()

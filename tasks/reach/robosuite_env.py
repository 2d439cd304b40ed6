"""Reach-with-obstacle on robosuite's Kinova3, as a robosuite ``ManipulationEnv``.

``robosuite.make("HerdReachKinova", robots="Kinova3")`` (after ``import
herd_robosuite``) gives the same task as ``ReachEnv(robot="kinova")``: the
same goal and obstacle placement, the same observation vector (observable
``reach-state``) and the same reward, computed by the shared code of
``env.py``/``reward.py``. The arm runs robosuite's delta JOINT_POSITION
controller, the unit action moving a joint as far per step as in ``ReachEnv``.

robosuite's per-step Python overhead makes this several times slower than
``ReachEnv`` (see the benchmark), so policies are trained there and this class
serves users of robosuite's own API and wrappers.
"""
from __future__ import annotations

import mujoco
import numpy as np
from robosuite.controllers import load_composite_controller_config, load_part_controller_config
from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
from robosuite.models.arenas import EmptyArena
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.mjcf_utils import new_body, new_geom, new_site
from robosuite.utils.observables import Observable, sensor

from herd_robosuite.tasks.reach import goals
from herd_robosuite.tasks.reach.env import ObservationConfig, arm_obstacle_distance, build_observation
from herd_robosuite.tasks.reach.reward import RewardConfig, reward_terms
from herd_robosuite.tasks.reach.robots import KINOVA, OBSTACLE_RGBA, TARGET_RGBA


def kinova_joint_config(max_joint_speed: float = KINOVA.max_joint_speed, control_freq: float = 20) -> dict:
    """robosuite's BASIC composite controller with a delta JOINT_POSITION arm.

    Action 1 moves the joint target by ``max_joint_speed / control_freq``, the
    same displacement per step as ``ReachEnv``'s unit velocity command.
    (robosuite 1.5.2's JOINT_VELOCITY controller cannot be constructed: its
    ``__init__`` assigns a read-only property.)
    """
    config = load_composite_controller_config(controller="BASIC", robot="Kinova3")
    arm = load_part_controller_config(default_controller="JOINT_POSITION")
    step = max_joint_speed / control_freq
    arm.update(output_max=step, output_min=-step, input_type="delta")
    config["body_parts"] = {"right": arm}
    return config


class HerdReachKinova(ManipulationEnv):
    """Kinova Gen3 reaches a green target while keeping its links off a blue sphere."""

    def __init__(
        self,
        robots="Kinova3",
        task: str = "stationary",
        reward_config: RewardConfig | None = None,
        observation_config: ObservationConfig | None = None,
        collisions: bool = False,
        obstacle_max_offset: float = 0.3,
        inside_fraction: float = 0.05,
        controller_configs=None,
        horizon: int = 50,
        control_freq: float = 20,
        has_renderer: bool = False,
        has_offscreen_renderer: bool = False,
        use_camera_obs: bool = False,
        hard_reset: bool = False,
        seed=None,
        **kwargs,
    ):
        self.task = goals.check_task(task)
        if task == "arc":
            raise ValueError("HerdReachKinova offers the stationary sub-tasks ('plane', 'stationary')")
        self.reward_config = reward_config or RewardConfig()
        self.obs_config = observation_config or ObservationConfig()
        self.collisions = collisions
        self.obstacle_max_offset = obstacle_max_offset
        self.inside_fraction = inside_fraction
        self.arm = KINOVA
        self._last_terms = {}
        super().__init__(
            robots=robots,
            controller_configs=controller_configs or kinova_joint_config(control_freq=control_freq),
            gripper_types=None,
            initialization_noise={"magnitude": 0.1, "type": "uniform"},
            use_camera_obs=use_camera_obs,
            has_renderer=has_renderer,
            has_offscreen_renderer=has_offscreen_renderer,
            control_freq=control_freq,
            horizon=horizon,
            hard_reset=hard_reset,
            seed=seed,
            **kwargs,
        )

    # -- model ---------------------------------------------------------------------
    def _load_model(self):
        super()._load_model()
        self.robots[0].robot_model.set_base_xpos([0, 0, 0])
        arena = EmptyArena()
        arena.set_origin([0, 0, 0])
        target = new_body(name="herd_target", pos=(0.4, 0.0, 0.3), mocap=True)
        target.append(new_site(name="herd_target", type="sphere", size=[0.015], rgba=TARGET_RGBA))
        obstacle = new_body(name="herd_obstacle", pos=(0.4, 0.2, 0.3), mocap=True)
        obstacle.append(new_geom(name="herd_obstacle", type="sphere", size=[self.arm.obstacle_radius],
                                 rgba=OBSTACLE_RGBA, contype=0, conaffinity=1 if self.collisions else 0,
                                 group=0))
        arena.worldbody.append(target)
        arena.worldbody.append(obstacle)
        self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[r.robot_model for r in self.robots])

    def _setup_references(self):
        super()._setup_references()
        m = self.sim.model._model
        self._target_mocap = m.body("herd_target").mocapid[0]
        self._obstacle_mocap = m.body("herd_obstacle").mocapid[0]
        self._obstacle_geom = m.geom("herd_obstacle").id
        self._link_geoms = [m.geom(name).id for name in self.arm.link_geoms]
        self._hand = m.body("robot0_right_hand").id
        self._joints = [m.joint(name) for name in self.arm.joints]
        self._dofs = np.array([j.dofadr[0] for j in self._joints])
        self._hinge_qpos = np.array([j.qposadr[0] for j in self._joints])
        self._nearest_arm_point = np.zeros(3)

    # -- measurements --------------------------------------------------------------
    @property
    def fingertip(self) -> np.ndarray:
        return self.sim.data._data.xpos[self._hand].copy()

    @property
    def target(self) -> np.ndarray:
        return self.sim.data._data.mocap_pos[self._target_mocap].copy()

    @property
    def obstacle(self) -> np.ndarray:
        return self.sim.data._data.mocap_pos[self._obstacle_mocap].copy()

    def obstacle_distance(self) -> float:
        return arm_obstacle_distance(self.sim.model._model, self.sim.data._data, self._link_geoms,
                                     self._obstacle_geom, self.arm.obstacle_radius,
                                     nearest_point=self._nearest_arm_point)

    def target_distance(self) -> float:
        return float(np.linalg.norm(self.fingertip - self.target))

    def reach_state(self) -> np.ndarray:
        """The shared observation vector (same layout as ``ReachEnv(robot='kinova')``)."""
        data = self.sim.data._data
        return build_observation(
            self.sim.model._model, data, self._joints, self.obs_config, self.target, self.obstacle,
            self.fingertip, self.target_distance(), self.obstacle_distance(), qvel=data.qvel[self._dofs],
            nearest_arm_point=self._nearest_arm_point, target_velocity=np.zeros(3),  # goals stay put here
        )

    # -- robosuite hooks -----------------------------------------------------------
    def _setup_observables(self):
        observables = super()._setup_observables()

        @sensor(modality="object")
        def reach_state(obs_cache):
            return self.reach_state()

        observables["reach-state"] = Observable(name="reach-state", sensor=reach_state,
                                                sampling_rate=self.control_freq)
        return observables

    def _reset_internal(self):
        super()._reset_internal()
        ws = self.arm.workspace
        planar = self.task == "plane"
        goal = goals.sample_goal(self.rng, ws, planar=planar)
        obstacle = goals.sample_obstacle(self.rng, goal, ws, self.obstacle_max_offset, planar,
                                         self.arm.obstacle_radius + 0.12, inside_radius=self.arm.obstacle_radius,
                                         inside_fraction=self.inside_fraction)
        data = self.sim.data._data
        data.mocap_pos[self._target_mocap] = goal
        data.mocap_pos[self._obstacle_mocap] = obstacle
        mujoco.mj_forward(self.sim.model._model, data)

    def reward(self, action=None):
        displacement = np.zeros(len(self._joints)) if action is None else (
            np.clip(np.asarray(action, float)[: len(self._joints)], -1, 1) * self.arm.max_joint_speed
            / self.control_freq
        )
        angles = self.sim.data._data.qpos[self._hinge_qpos]
        self._last_terms = reward_terms(self.target_distance(), displacement, self.obstacle_distance(), angles,
                                        self.reward_config)
        return self._last_terms["reward"]

    def _post_action(self, action):
        reward, done, info = super()._post_action(action)
        info = dict(info, target_distance=self.target_distance(), obstacle_distance=self.obstacle_distance(),
                    **{k: v for k, v in self._last_terms.items() if k != "reward"})
        return reward, done, info

    def _check_success(self):
        return self.target_distance() < 0.03


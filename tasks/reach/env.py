"""Reach-with-obstacle as a gymnasium environment on plain MuJoCo.

One class serves both arms (``robot="arm5"`` or ``"kinova"``): robosuite's
robot classes cannot take a ball joint, and robosuite's per-step Python costs
about 10x the physics, so training runs here. ``herd_robosuite.tasks.reach.
robosuite_env.HerdReachKinova`` is the same task as a robosuite environment, for
users of robosuite's API; both use this module's observation and reward code.

Action: one number in [-1, 1] per degree of freedom. With ``action_mode=
"velocity"`` (the default) it is the joint velocity as a fraction of
``max_joint_speed``: the policy does all error correction itself, as in the
paper. With ``action_mode="target"`` it is a desired joint configuration,
``home + a·span`` within the joint limits (a rotation vector about the home
orientation for the ball shoulder), and the joints are driven toward it with
velocities proportional to the error, ``v = gain·(q_target − q)`` clipped to
``max_joint_speed``: the law of the real-robot interface
(``herd_robosuite.reach.bridge``), here inside the simulation. With ``action_mode=
"residual"`` the action is added to the physical reference's (``tasks.reach.
reference``: joint velocities straight at the target, within the limit) and the
sum, clipped to [-1, 1], is a velocity-mode action; the policy (which observes the
reference's action, ``ObservationConfig.reference_action``) learns only what the
reference lacks, and runs deployed as a velocity-mode policy (``ReachPolicy.act``
adds the two). In every mode the joint displacement commanded in one control step
(rad) is the ``a`` of the reward's R_A = −‖a‖².

Collisions between arm and obstacle are off by default (training, as in the
paper); the minimum distance from the arm to the obstacle centre, d_O, is
measured every step either way and reported as the clearance.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import gymnasium as gym
import mujoco
import numpy as np

from herd_robosuite.reach.bridge import JointLayout
from herd_robosuite.tasks.reach import goals
from herd_robosuite.tasks.reach.reference import reference_action
from herd_robosuite.tasks.reach.reward import RewardConfig, reward_terms
from herd_robosuite.tasks.reach.robots import ArmSpec, arm_spec, build_model

GEOM_DISTANCE_MAX = 2.0  # m; distances beyond this are reported as this
ACTION_MODES = ("target", "velocity", "residual")
MOVING_TASKS = ("arc", "motion")  # tasks whose target moves along a path
BALL_SPAN = np.pi / 2  # rad: a unit action turns the ball shoulder this far about each axis
UNLIMITED_SPAN = np.pi  # rad: reach of a unit action on a joint without limits


@dataclass(frozen=True)
class ObservationConfig:
    """Switches of the observation {q, q̇, q_T, q_O, d_T, d_O} (section II-C).

    ``cos_sin``: hinge angles as (cos q, sin q) pairs (the paper's choice) or raw
    angles; ball joints always give their raw quaternion. ``distances``: append
    d_T and d_O. ``target_offset``: append the fingertip-to-target vector;
    ``obstacle_offset``: append the vector from the arm's point nearest the
    obstacle to the obstacle centre (the direction that d_O is measured in);
    ``target_velocity``: append the target's velocity over the last control
    step (m/s; zero for goals that stay put). All three are additions beyond
    the paper's set (off unless asked for): d_O alone says how near the
    obstacle is but not where, which the policy would have to work out through
    the arm's forward kinematics, and a tracker that sees only where the target
    is falls behind a moving one by speed/gain, where one that sees its
    velocity can feed it forward. ``reference_action``: append the physical
    reference's action (``tasks.reach.reference``: the joint velocities, as a
    fraction of the limit, that head straight at the target); the ``residual``
    action mode adds the policy's action to it, so the policy learns what the
    reference leaves out (the obstacle) instead of relearning the arm's kinematics.
    """

    cos_sin: bool = True
    distances: bool = True
    target_offset: bool = False
    obstacle_offset: bool = False
    target_velocity: bool = False
    reference_action: bool = False

    def as_dict(self) -> dict:
        return asdict(self)


def observation_layout(arm: ArmSpec, model: mujoco.MjModel, config: ObservationConfig) -> list[tuple[str, int]]:
    """Names and sizes of the observation's blocks, in order."""
    layout = []
    for name in arm.joints:
        kind = model.joint(name).type
        if kind == mujoco.mjtJoint.mjJNT_BALL:
            layout.append((f"q:{name}:quat", 4))
        elif config.cos_sin:
            layout.append((f"q:{name}:cos_sin", 2))
        else:
            layout.append((f"q:{name}:angle", 1))
    layout.append(("qdot", model.nv))
    layout += [("target_pos", 3), ("obstacle_pos", 3)]
    if config.distances:
        layout += [("d_T", 1), ("d_O", 1)]
    if config.target_offset:
        layout.append(("target_offset", 3))
    if config.obstacle_offset:
        layout.append(("obstacle_offset", 3))
    if config.target_velocity:
        layout.append(("target_velocity", 3))
    if config.reference_action:
        layout.append(("reference_action", model.nv))
    return layout


def arm_obstacle_distance(model, data, link_geoms, obstacle_geom: int, obstacle_radius: float,
                          fromto: np.ndarray | None = None, nearest_point: np.ndarray | None = None) -> float:
    """d_O: smallest distance from the arm's link surfaces to the obstacle centre (m).

    MuJoCo's ``mj_geomDistance`` gives the signed surface-to-surface distance
    (convex hulls for meshes); adding the sphere's radius measures to its centre.
    ``nearest_point`` (a 3-array), when given, receives the point of the arm's
    surface where that distance is attained.
    """
    fromto = np.zeros(6) if fromto is None else fromto
    nearest = GEOM_DISTANCE_MAX
    for geom in link_geoms:
        distance = mujoco.mj_geomDistance(model, data, geom, obstacle_geom, GEOM_DISTANCE_MAX, fromto)
        if distance < nearest:
            nearest = distance
            if nearest_point is not None:
                nearest_point[:] = fromto[:3]
    return float(nearest + obstacle_radius)


def build_observation(
    model, data, joints, config: ObservationConfig, target: np.ndarray, obstacle: np.ndarray,
    fingertip: np.ndarray, d_target: float, d_obstacle: float, qvel: np.ndarray | None = None,
    nearest_arm_point: np.ndarray | None = None, target_velocity: np.ndarray | None = None,
    reference_action: np.ndarray | None = None,
) -> np.ndarray:
    """The observation vector in ``observation_layout`` order (shared by both environments)."""
    qpos = data.qpos
    parts = []
    for joint in joints:
        adr = joint.qposadr[0]
        if joint.type == mujoco.mjtJoint.mjJNT_BALL:
            parts.append(qpos[adr : adr + 4])
        elif config.cos_sin:
            parts.append([np.cos(qpos[adr]), np.sin(qpos[adr])])
        else:
            parts.append([qpos[adr]])
    parts += [data.qvel if qvel is None else qvel, target, obstacle]
    if config.distances:
        parts.append([d_target, d_obstacle])
    if config.target_offset:
        parts.append(np.asarray(target) - np.asarray(fingertip))
    if config.obstacle_offset:
        if nearest_arm_point is None:
            raise ValueError("the obstacle_offset observation needs the arm's nearest point to the obstacle")
        parts.append(np.asarray(obstacle) - np.asarray(nearest_arm_point))
    if config.target_velocity:
        if target_velocity is None:
            raise ValueError("the target_velocity observation needs the target's velocity")
        parts.append(target_velocity)
    if config.reference_action:
        if reference_action is None:
            raise ValueError("the reference_action observation needs the reference's action")
        parts.append(reference_action)
    return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts]).astype(np.float32)


class ReachEnv(gym.Env):
    """Reach a target with the fingertip while keeping the arm off a sphere.

    ``task="arc"`` moves the target along an arc: at one speed over the episode
    (``arc_profile="constant"``, the paper's sub-task 2) or in one minimum-jerk
    burst whose peak stays under ``max_target_speed`` (m/s), the way a recorded
    hand moves (``"minimum_jerk"``, see ``goals.arc_phase``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        robot: str = "arm5",
        task: str = "stationary",
        reward: RewardConfig | None = None,
        observation: ObservationConfig | None = None,
        episode_steps: int | None = None,
        collisions: bool = False,
        obstacle_max_offset: float = 0.3,
        inside_fraction: float = 0.05,
        start_noise: float = 0.1,
        action_mode: str = "velocity",
        target_gain: float = 10.0,
        arc_profile: str = "constant",
        max_target_speed: float = 0.8,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (320, 240),
    ):
        self.arm = arm_spec(robot)
        self.task = goals.check_task(task)
        self.reward_config = reward or RewardConfig()
        self.obs_config = observation or ObservationConfig()
        self.episode_steps = int(episode_steps or (100 if task in MOVING_TASKS else 50))
        self.obstacle_max_offset = float(obstacle_max_offset)
        if not 0.0 <= inside_fraction <= 1.0:
            raise ValueError(f"inside_fraction must lie in [0, 1], got {inside_fraction}")
        self.inside_fraction = float(inside_fraction)
        self.start_noise = float(start_noise)
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if action_mode == "residual" and not self.obs_config.reference_action:
            raise ValueError("the residual action mode needs the reference's action observed "
                             "(ObservationConfig(reference_action=True))")
        self.action_mode = action_mode
        self.target_gain = float(target_gain)
        self.arc_profile = goals.check_arc_profile(arc_profile)
        if max_target_speed <= 0:
            raise ValueError(f"max_target_speed must be > 0 (m/s), got {max_target_speed}")
        self.max_target_speed = float(max_target_speed)  # peak of minimum-jerk arcs
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.render_size = render_size
        self._renderer = None

        self.model = build_model(self.arm)
        self.data = mujoco.MjData(self.model)
        self.set_collisions(collisions)
        self.n_substeps = max(1, round(self.arm.control_dt / self.model.opt.timestep))
        self._fingertip = self.model.site(self.arm.fingertip_site).id
        self._target_body = self.model.body("target").mocapid[0]
        self._obstacle_body = self.model.body("obstacle").mocapid[0]
        self._obstacle_geom = self.model.geom("obstacle").id
        self._link_geoms = [self.model.geom(name).id for name in self.arm.link_geoms]
        self._joints = [self.model.joint(name) for name in self.arm.joints]
        self._hinge_qpos = np.array(
            [j.qposadr[0] for j in self._joints if j.type == mujoco.mjtJoint.mjJNT_HINGE], dtype=int
        )
        self._geom_fromto = np.zeros(6)
        self._nearest_arm_point = np.zeros(3)
        self.joint_layout = JointLayout.of_model(self.model, list(self.arm.joints))
        self._home = np.asarray(self.arm.home_qpos, dtype=float)
        self._span, self._low, self._high = self._target_spans()

        self.layout = observation_layout(self.arm, self.model, self.obs_config)
        obs_dim = sum(size for _, size in self.layout)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.model.nu,), dtype=np.float32)

        self._path = np.zeros((1, 3))
        self._t = 0
        self._target_velocity = np.zeros(3)

    # -- configuration -------------------------------------------------------------
    def set_collisions(self, enabled: bool) -> None:
        """Arm-obstacle contacts on (evaluation option) or off (training, the paper's way)."""
        self.collisions = bool(enabled)
        if enabled:
            self.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        else:
            self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)

    # -- measurements --------------------------------------------------------------
    @property
    def fingertip(self) -> np.ndarray:
        return self.data.site_xpos[self._fingertip].copy()

    @property
    def target(self) -> np.ndarray:
        return self.data.mocap_pos[self._target_body].copy()

    @property
    def obstacle(self) -> np.ndarray:
        return self.data.mocap_pos[self._obstacle_body].copy()

    @property
    def link_geoms(self) -> list[int]:
        """Ids of the geoms whose distance to the obstacle is d_O."""
        return list(self._link_geoms)

    @property
    def obstacle_geom(self) -> int:
        return self._obstacle_geom

    def obstacle_distance(self) -> float:
        """d_O: smallest distance from the arm's link surfaces to the obstacle centre (m)."""
        return arm_obstacle_distance(
            self.model, self.data, self._link_geoms, self._obstacle_geom, self.arm.obstacle_radius, self._geom_fromto,
            self._nearest_arm_point,
        )

    def place_obstacle(self, centre) -> float:
        """Move the obstacle (positions only, no physics step); returns the new d_O."""
        self.data.mocap_pos[self._obstacle_body] = np.asarray(centre, dtype=float)
        mujoco.mj_kinematics(self.model, self.data)
        return self.obstacle_distance()

    def target_distance(self) -> float:
        return float(np.linalg.norm(self.fingertip - self.target))

    def hinge_angles(self) -> np.ndarray:
        return self.data.qpos[self._hinge_qpos].copy()

    # -- gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; ``options`` may give ``target_path`` (N×3) and ``obstacle`` (3,)."""
        super().reset(seed=seed)
        options = options or {}
        self._reset_arm()
        path = options.get("target_path")
        if path is not None:
            path = np.asarray(path, dtype=float)
            if path.ndim != 2 or path.shape[1] != 3 or len(path) == 0:
                raise ValueError(f"target_path must have shape (N, 3), got {path.shape}")
            self._path = path
            obstacle = options.get("obstacle")
            obstacle = self._draw_obstacle(path[len(path) // 2]) if obstacle is None else np.asarray(obstacle, float)
            if obstacle.shape != (3,):
                raise ValueError(f"obstacle must be a 3-vector, got shape {obstacle.shape}")
        else:
            self._path, obstacle = self._draw_scene()
        self.data.mocap_pos[self._obstacle_body] = obstacle
        self._t = 0
        self._target_velocity[:] = 0.0
        self.data.mocap_pos[self._target_body] = self._path[0]
        mujoco.mj_forward(self.model, self.data)
        d_target, d_obstacle = self.target_distance(), self.obstacle_distance()
        return self._observation(d_target, d_obstacle), self._info(None, d_target, d_obstacle)

    def joint_targets(self, action: np.ndarray) -> np.ndarray:
        """The joint configuration (qpos) that a target-mode action asks for."""
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        velocity_like = action * self._span  # per DoF: hinge angle or ball rotation-vector component
        target = self.joint_layout.integrate(self._home, velocity_like, 1.0)
        hinge = self._low < self._high
        target[hinge] = np.clip(target[hinge], self._low[hinge], self._high[hinge])
        return target

    def _target_spans(self):
        """Per-DoF span of a unit action, and per-qpos limits (equal low/high = no clip)."""
        span, low, high = np.zeros(self.model.nv), np.zeros(self.model.nq), np.zeros(self.model.nq)
        for joint in self._joints:
            adr, dof = joint.qposadr[0], joint.dofadr[0]
            if joint.type == mujoco.mjtJoint.mjJNT_BALL:
                span[dof : dof + 3] = BALL_SPAN
            elif joint.limited:
                lo, hi = joint.range
                span[dof] = max(hi - self._home[adr], self._home[adr] - lo)
                low[adr], high[adr] = lo, hi
            else:
                span[dof] = UNLIMITED_SPAN
        return span, low, high

    def reference(self) -> np.ndarray:
        """The physical reference's action now (``tasks.reach.reference``), velocity-mode units."""
        return reference_action(self.model, self.data, self._fingertip, self.target, self.arm.control_dt,
                                self.arm.max_joint_speed)

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=float).reshape(self.model.nu), -1.0, 1.0)
        if self.action_mode == "residual":  # on the reference the policy just observed (same state, same target)
            action = np.clip(self._observed_reference + action, -1.0, 1.0)
        if self.action_mode == "target":
            error = self.joint_layout.error(self.joint_targets(action), self.data.qpos)
            joint_speed = np.clip(self.target_gain * error, -self.arm.max_joint_speed, self.arm.max_joint_speed)
        else:
            joint_speed = action * self.arm.max_joint_speed
        self.data.ctrl[:] = joint_speed
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        displacement = joint_speed * self.arm.control_dt
        d_target, d_obstacle = self.target_distance(), self.obstacle_distance()
        terms = reward_terms(d_target, displacement, d_obstacle, self.hinge_angles(), self.reward_config)
        info = self._info(terms, d_target, d_obstacle)
        truncated = not self.advance_target()
        if not truncated and len(self._path) > 1:
            d_target = self.target_distance()  # the target moved; nothing else did
        return self._observation(d_target, d_obstacle), float(terms["reward"]), False, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            raise RuntimeError("create the environment with render_mode='rgb_array' to render")
        if self._renderer is None:
            width, height = self.render_size
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera="overview")
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- internals -----------------------------------------------------------------
    def _reset_arm(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        qpos = np.asarray(self.arm.home_qpos, dtype=float).copy()
        noise = self.np_random.uniform(-self.start_noise, self.start_noise, size=self.model.nv)
        for joint in self._joints:
            adr, dof = joint.qposadr[0], joint.dofadr[0]
            if joint.type == mujoco.mjtJoint.mjJNT_BALL:
                quat = qpos[adr : adr + 4]
                mujoco.mju_quatIntegrate(quat, noise[dof : dof + 3], 1.0)
                qpos[adr : adr + 4] = quat
            else:
                qpos[adr] += noise[dof]
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)

    def _draw_obstacle(self, anchor: np.ndarray) -> np.ndarray:
        """An obstacle near ``anchor`` that does not already touch the arm at its start pose."""
        ws = self.arm.workspace
        planar = self.task == "plane"
        min_shoulder = self.arm.obstacle_radius + 0.12
        for _ in range(100):
            centre = goals.sample_obstacle(
                self.np_random, anchor, ws, self.obstacle_max_offset, planar, min_shoulder,
                inside_radius=self.arm.obstacle_radius, inside_fraction=self.inside_fraction,
            )
            self.data.mocap_pos[self._obstacle_body] = centre
            mujoco.mj_kinematics(self.model, self.data)
            if self.obstacle_distance() > self.arm.obstacle_radius + 0.03:
                return centre
        return centre

    def sample_path(self, rng: np.random.Generator) -> np.ndarray:
        """A moving target's path for this env's task (``arc`` or ``motion``), one point per control step."""
        ws = self.arm.workspace
        if self.task == "arc":
            return goals.sample_arc(rng, ws, self.episode_steps, self.arc_profile,
                                    self.max_target_speed * self.arm.control_dt)
        if self.task == "motion":
            return goals.sample_motion(rng, ws, self.episode_steps, self.arm.control_dt)
        raise ValueError(f"task {self.task!r} has no moving target; expected one of {MOVING_TASKS}")

    def _draw_scene(self) -> tuple[np.ndarray, np.ndarray]:
        ws = self.arm.workspace
        if self.task in MOVING_TASKS:
            path = self.sample_path(self.np_random)
            anchor = path[self.np_random.integers(len(path))]
        else:
            goal = goals.sample_goal(self.np_random, ws, planar=self.task == "plane")
            path, anchor = goal[None, :], goal
        return path, self._draw_obstacle(anchor)

    def _observation(self, d_target: float, d_obstacle: float) -> np.ndarray:
        return build_observation(
            self.model, self.data, self._joints, self.obs_config, self.target, self.obstacle, self.fingertip,
            d_target, d_obstacle, nearest_arm_point=self._nearest_arm_point, target_velocity=self._target_velocity,
            reference_action=self._observe_reference() if self.obs_config.reference_action else None,
        )

    def _observe_reference(self) -> np.ndarray:
        self._observed_reference = self.reference()
        return self._observed_reference

    def observe(self) -> np.ndarray:
        """The current observation (for loops that move the arm by other means, e.g. the bridge)."""
        return self._observation(self.target_distance(), self.obstacle_distance())

    def advance_target(self) -> bool:
        """Move on to the path's next target point; False once the episode's steps are used up."""
        self._t += 1
        if self._t >= self.episode_steps:
            return False
        previous = self.target
        self.data.mocap_pos[self._target_body] = self._path[min(self._t, len(self._path) - 1)]
        self._target_velocity[:] = (self.target - previous) / self.arm.control_dt
        return True

    def _info(self, terms: dict | None, d_target: float, d_obstacle: float) -> dict:
        info = {
            "target_distance": d_target,
            "obstacle_distance": d_obstacle,
            "goal_inside_obstacle": bool(np.linalg.norm(self.target - self.obstacle) < self.arm.obstacle_radius),
        }
        if terms is not None:
            info.update({k: v for k, v in terms.items() if k != "reward"})
        return info

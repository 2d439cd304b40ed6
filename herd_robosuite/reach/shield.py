"""A safety shield for reach policies: the nearest safe joint velocity to the policy's.

A learned policy keeps the arm off the obstacle only as well as its reward
taught it to: the obstacle term is a soft repulsion, so a path that runs close
by still lets a link dip into the sphere now and then. On a robot one wants a
guarantee, so the shield sits between the policy and the joints, the way a
velocity damper (Faverjon and Tournassoud, 1987) or a discrete-time control
barrier function does: for every link within ``influence`` of the obstacle's
surface, the link's surface distance ``d`` may shrink in one control step by
at most ``rate · (d − margin)``, and commanding zero velocity for
``brake_steps`` steps afterwards must leave it above ``margin``: a heavy arm
cannot stop at once, so a one-step rule alone lets it arrive too fast to brake.

The joints do not move as commanded at once: the velocity servos are
torque-limited, so a heavy arm carries its current velocity well into the next
step (on the Kinova Gen3 about two thirds of a step's motion comes from the
velocity it already had). So the shield predicts the step's joint motion with
the model itself: it runs the control step from the current state for the
policy's action and for small changes of each action component, which gives
the motion as an affine function of the action. Through the link's Jacobian
at its point nearest the obstacle that makes each rule one linear inequality
on the action. The shield returns the action closest (Euclidean, in the
policy's normalised units) to the policy's that meets all of them within
[-1, 1], or brakes where none is found; when the policy's own action already
meets them, it passes unchanged, and away from the obstacle the shield costs
one distance query per link.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from scipy.optimize import minimize

from herd_robosuite.tasks.reach.env import GEOM_DISTANCE_MAX, ReachEnv


FEASIBILITY_TOLERANCE = 1e-5  # m: a rule is kept when its predicted gap is this close to its floor


@dataclass(frozen=True)
class ShieldConfig:
    """How close the shield lets the arm come. Distances in m, from the obstacle's surface."""

    margin: float = 0.005  # the arm's surface is held at least this far outside the sphere
    influence: float = 0.15  # links farther than this from the surface are left alone
    rate: float = 0.5  # fraction of the gap beyond ``margin`` that may close in one control step
    brake_steps: int = 2  # control steps of zero velocity command the arm must be able to stop within

    def __post_init__(self):
        if not self.margin >= 0:
            raise ValueError(f"shield margin must be >= 0 (m), got {self.margin}")
        if not self.influence > self.margin:
            raise ValueError(f"shield influence ({self.influence} m) must exceed its margin ({self.margin} m)")
        if not 0 < self.rate <= 1:
            raise ValueError(f"shield rate must lie in (0, 1], got {self.rate}")
        if not (isinstance(self.brake_steps, int) and self.brake_steps >= 1):
            raise ValueError(f"shield brake_steps must be an integer >= 1, got {self.brake_steps!r}")

    def as_dict(self) -> dict:
        return asdict(self)


class ObstacleShield:
    """Filters a velocity-mode ``ReachEnv``'s actions so that no link enters the obstacle."""

    max_iterations = 4  # linearisations of the motion per control step

    def __init__(self, env: ReachEnv, config: ShieldConfig | None = None):
        if env.action_mode != "velocity":
            raise ValueError(f"the shield filters joint-velocity actions; this policy's env uses {env.action_mode!r} "
                             "actions (follow without the shield: --no-shield, or shield=None)")
        self.env = env
        self.config = config or ShieldConfig()
        self.interventions = 0  # control steps at which the policy's action was changed
        model = env.model
        self._bodies = [int(model.geom_bodyid[g]) for g in env.link_geoms]
        self._fromto = np.zeros(6)
        self._jacp = np.zeros((3, model.nv))
        self._scratch = mujoco.MjData(model)

    def near_links(self) -> list[tuple[float, np.ndarray]]:
        """(surface gap, push direction ∂gap/∂qvel) of each link within ``influence`` of the obstacle."""
        env = self.env
        model, data = env.model, env.data
        centre = env.obstacle
        links = []
        for geom, body in zip(env.link_geoms, self._bodies):
            gap = mujoco.mj_geomDistance(model, data, geom, env.obstacle_geom, GEOM_DISTANCE_MAX, self._fromto)
            if gap > self.config.influence:
                continue
            point = self._fromto[:3]
            away = point - centre
            norm = np.linalg.norm(away)
            if norm < 1e-9:  # the link's nearest point is the centre itself: no direction to push
                continue
            mujoco.mj_jac(model, data, self._jacp, None, point, body)
            links.append((float(gap), away / norm @ self._jacp))
        return links

    def step_motion(self, action: np.ndarray) -> np.ndarray:
        """Joint motion (velocity coordinates) from the current state under ``action``: two rows,
        after this control step, and after ``brake_steps`` more steps commanding zero velocity."""
        env, scratch = self.env, self._scratch
        mujoco.mj_copyData(scratch, env.model, env.data)
        scratch.ctrl[:] = action * env.arm.max_joint_speed
        mujoco.mj_step(env.model, scratch, nstep=env.n_substeps)
        after_step = env.joint_layout.error(scratch.qpos, env.data.qpos)
        scratch.ctrl[:] = 0.0
        mujoco.mj_step(env.model, scratch, nstep=env.n_substeps * self.config.brake_steps)
        return np.stack([after_step, env.joint_layout.error(scratch.qpos, env.data.qpos)])

    def step_response(self, action: np.ndarray, delta: float = 0.1, base: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """``(b, A)`` with the motions of ``step_motion`` ≈ ``b + A·(a − action)`` near ``action``.

        ``b`` is (2, nv), ``A`` (2, nv, nu). Each column of ``A`` is a finite
        difference toward the inside of [-1, 1], so no probe is clipped.
        ``base``: ``step_motion(action)`` where the caller has simulated it already.
        """
        base = self.step_motion(action) if base is None else base
        columns = []
        for k in range(len(action)):
            probe = action.copy()
            step = -delta if action[k] > 0 else delta
            probe[k] += step
            columns.append((self.step_motion(probe) - base) / step)
        return base, np.stack(columns, axis=-1)

    def floors(self, gap: float) -> tuple[float, float]:
        """The least gap a link now ``gap`` away may have after this step, and once braked."""
        margin = self.config.margin
        return gap - self.config.rate * (gap - margin), margin

    def constraints(self, links: list[tuple[float, np.ndarray]], around: np.ndarray,
                    motion: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``G`` and bounds ``h`` of ``G·a ≥ h``, two per near link, linearised ``around`` an action.

        With ``m(a) = b + A·(a − around)`` the predicted motion, a link's gap
        ``gap + push·m(a)`` must stay above its ``floors``: after this step,
        and once the arm has braked. ``motion``: ``step_motion(around)``, if known.
        """
        (step_base, brake_base), (step_response, brake_response) = self.step_response(around, base=motion)
        rows, bounds = [], []
        for gap, push in links:
            for base, response, floor in zip((step_base, brake_base), (step_response, brake_response),
                                             self.floors(gap)):
                rows.append(push @ response)
                bounds.append(floor - gap - push @ base + push @ response @ around)
        return np.array(rows), np.array(bounds)

    def filter(self, action: np.ndarray) -> np.ndarray:
        """The action nearest ``action`` that keeps every near link's gap from closing too fast.

        The servos' torque limits make the motion nonlinear in the action, so
        the rules are linearised again around each solution, up to
        ``max_iterations`` times (sequential quadratic programming). If that
        does not end on an action that keeps the rules, the shield falls back
        to braking (zero velocity command), which the braking rule of the step
        before keeps safe, unless the last iterate violates the rules less.
        """
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        links = self.near_links()
        if not links:
            return action
        # One rollout tells whether the policy's action keeps the rules; linearising takes nu more.
        motion = self.step_motion(action)
        if self.slack(links, motion) >= -FEASIBILITY_TOLERANCE:
            return action
        self.interventions += 1
        around = action
        for iteration in range(self.max_iterations):
            G, h = self.constraints(links, around, motion)
            motion = None  # known only for the policy's own action
            if iteration > 0 and (G @ around - h).min() >= -FEASIBILITY_TOLERANCE:  # exact where linearised
                return around
            result = minimize(
                lambda a: 0.5 * np.sum((a - action) ** 2), around, jac=lambda a: a - action, method="SLSQP",
                bounds=[(-1.0, 1.0)] * len(action),
                constraints=[{"type": "ineq", "fun": lambda a, G=G, h=h: G @ a - h, "jac": lambda a, G=G: G}],
            )
            around = np.clip(result.x, -1.0, 1.0)
        brake = np.zeros_like(action)
        return max((around, brake), key=lambda a: self.worst_slack(links, a))

    def worst_slack(self, links: list[tuple[float, np.ndarray]], action: np.ndarray) -> float:
        """How far (m) ``action`` keeps above the ``floors`` at worst, from simulated motion; < 0 breaks one."""
        return self.slack(links, self.step_motion(action))

    def slack(self, links: list[tuple[float, np.ndarray]], motion: np.ndarray) -> float:
        """:meth:`worst_slack` of the action whose ``step_motion`` is ``motion``."""
        return min(
            min(gap + push @ moved - floor for moved, floor in zip(motion, self.floors(gap))) for gap, push in links
        )

"""What the arm can physically do on a path: the reference that a following policy is measured against.

A policy's tracking error alone says little: on a fast recording no controller
keeps up, and on a slow one any error is the policy's. The reference is the
simplest controller that goes straight at the target as fast as the arm allows:
each control step, damped least squares on the fingertip's position Jacobian
asks for the joint velocities that would close the whole fingertip-to-target
error in that step,

    q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ (target − fingertip) / dt,

scaled down as a whole (so the fingertip still heads straight at the target)
until no joint exceeds the arm's ``max_joint_speed``. It ignores the obstacle
and sees the target only as it is now, as the policy does. Run on the same
mapped path, environment and settle as the policy (``follow``), its error is
the part of the policy's error that is physics: the speed the arm cannot reach.
"""
from __future__ import annotations

import mujoco
import numpy as np

DLS_DAMPING = 0.01  # m: λ, keeps the step bounded near singular configurations


def reference_action(model, data, fingertip_site: int, target, control_dt: float, max_joint_speed: float,
                     damping: float = DLS_DAMPING) -> np.ndarray:
    """The reference's joint velocities for the current state, as a fraction of ``max_joint_speed`` (in [-1, 1])."""
    mujoco.mj_kinematics(model, data)  # the state as it is now (a step leaves the last substep's)
    mujoco.mj_comPos(model, data)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, fingertip_site)
    error = np.asarray(target, dtype=float) - data.site_xpos[fingertip_site]
    speed = jacp.T @ np.linalg.solve(jacp @ jacp.T + damping**2 * np.eye(3), error / control_dt)
    fastest = float(np.max(np.abs(speed)))
    if fastest > max_joint_speed:
        speed *= max_joint_speed / fastest
    return speed / max_joint_speed


class JacobianReference:
    """The reference (module docstring) as a controller of a velocity-mode ``ReachEnv``: ``act(obs)`` like a policy."""

    def __init__(self, env, damping: float = DLS_DAMPING):
        if env.action_mode != "velocity":
            raise ValueError(f"the reference drives joint velocities; make the env with action_mode='velocity', "
                             f"not {env.action_mode!r}")
        if env.model.nu != env.model.nv:
            raise ValueError(f"expected one velocity servo per degree of freedom, got {env.model.nu} for {env.model.nv}")
        self.env = env
        self.damping = float(damping)

    def act(self, obs=None) -> np.ndarray:
        """The action for the env's current state and target (``obs`` is not needed)."""
        env = self.env
        return reference_action(env.model, env.data, env.model.site(env.arm.fingertip_site).id, env.target,
                                env.arm.control_dt, env.arm.max_joint_speed, self.damping)

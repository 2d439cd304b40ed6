"""A robot command bridge: joint targets in, limited joint-velocity commands out.

This is the paper's real-robot interface: the policy decides joint targets, and
the bridge sends the robot joint velocities proportional to the error between
desired and current joint angles, ``v = gain · (q_target − q)``, clipped to a
velocity limit and rate-limited by an acceleration limit, at a fixed rate. The
robot's own controller closes the fast loop (the Kinova Gen3 runs 1 kHz on
board).

Robots plug in through ``JointBackend``: ``read_positions()`` and
``send_velocities()``, plus ``wait()`` to pace the loop. ``SimulatedBackend``
drives a MuJoCo model with velocity servos (the reach environments' models);
a ROS backend would implement the same three methods on a joint-state
subscriber and a joint-velocity publisher (see the README).

Ball joints are supported: their position is a quaternion and their error and
velocity are 3-vectors (rotation vector, local frame), as MuJoCo uses.
"""
from __future__ import annotations

import abc
import time
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class BridgeLimits:
    """How commands are shaped. Speeds in rad/s, accelerations in rad/s²."""

    gain: float = 5.0  # 1/s: velocity per unit joint error
    max_velocity: float = 1.2
    max_acceleration: float = 6.0
    rate: float = 100.0  # Hz: how often a command is sent

    def __post_init__(self):
        for name in ("gain", "max_velocity", "max_acceleration", "rate"):
            if not getattr(self, name) > 0:
                raise ValueError(f"bridge limit {name} must be > 0, got {getattr(self, name)}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate


@dataclass(frozen=True)
class JointLayout:
    """Which slices of the position (nq) and velocity (nv) vectors are ball joints."""

    nq: int
    nv: int
    balls: tuple[tuple[int, int], ...] = ()  # (qpos address, dof address) of each ball joint

    @classmethod
    def of_model(cls, model: mujoco.MjModel, joints: list[str]) -> "JointLayout":
        balls, nq, nv = [], 0, 0
        for name in joints:
            joint = model.joint(name)
            if joint.type == mujoco.mjtJoint.mjJNT_BALL:
                balls.append((nq, nv))
                nq, nv = nq + 4, nv + 3
            elif joint.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                nq, nv = nq + 1, nv + 1
            else:
                raise ValueError(f"joint {name!r}: the bridge drives hinge, slide and ball joints only")
        return cls(nq, nv, tuple(balls))

    def error(self, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        """target − current in velocity coordinates (rotation vectors for ball joints)."""
        target, current = np.asarray(target, float), np.asarray(current, float)
        if target.shape != (self.nq,) or current.shape != (self.nq,):
            raise ValueError(f"joint positions must have shape ({self.nq},), got {target.shape} and {current.shape}")
        ball_q = {q for q, _ in self.balls}
        out, q, v = np.zeros(self.nv), 0, 0
        while q < self.nq:
            if q in ball_q:
                mujoco.mju_subQuat(out[v : v + 3], target[q : q + 4], current[q : q + 4])
                q, v = q + 4, v + 3
            else:
                out[v] = target[q] - current[q]
                q, v = q + 1, v + 1
        return out

    def integrate(self, position: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
        """position advanced by velocity for dt (the inverse of ``error``)."""
        position = np.asarray(position, float).copy()
        ball_q = {q: v for q, v in self.balls}
        q, v = 0, 0
        while q < self.nq:
            if q in ball_q:
                quat = position[q : q + 4]
                mujoco.mju_quatIntegrate(quat, np.asarray(velocity[v : v + 3], float), dt)
                position[q : q + 4] = quat
                q, v = q + 4, v + 3
            else:
                position[q] += velocity[v] * dt
                q, v = q + 1, v + 1
        return position


class JointBackend(abc.ABC):
    """A robot that reports joint positions and takes joint-velocity commands."""

    layout: JointLayout

    @abc.abstractmethod
    def read_positions(self) -> np.ndarray:
        """Current joint positions (nq,)."""

    @abc.abstractmethod
    def send_velocities(self, velocities: np.ndarray) -> None:
        """Command joint velocities (nv,), held until the next command."""

    @abc.abstractmethod
    def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass: sleep on a real robot, step the physics in simulation."""

    def stop(self) -> None:
        self.send_velocities(np.zeros(self.layout.nv))


class SimulatedBackend(JointBackend):
    """A MuJoCo model whose actuators are velocity servos, one per joint DoF, in joint order."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, joints: list[str]):
        self.model, self.data = model, data
        self.layout = JointLayout.of_model(model, joints)
        if model.nu != self.layout.nv:
            raise ValueError(f"model has {model.nu} actuators; a velocity servo per DoF ({self.layout.nv}) is needed")
        self._qpos = np.concatenate(
            [np.arange(model.joint(j).qposadr[0], model.joint(j).qposadr[0] + _qsize(model, j)) for j in joints]
        )
        self.sim_time = 0.0

    def read_positions(self) -> np.ndarray:
        return self.data.qpos[self._qpos].copy()

    def send_velocities(self, velocities: np.ndarray) -> None:
        self.data.ctrl[:] = velocities

    def wait(self, seconds: float) -> None:
        n = max(1, round(seconds / self.model.opt.timestep))
        mujoco.mj_step(self.model, self.data, nstep=n)
        self.sim_time += n * self.model.opt.timestep


def _qsize(model: mujoco.MjModel, joint: str) -> int:
    return 4 if model.joint(joint).type == mujoco.mjtJoint.mjJNT_BALL else 1


class CommandBridge:
    """Turns joint targets into limited velocity commands for a backend."""

    def __init__(self, backend: JointBackend, limits: BridgeLimits | None = None):
        self.backend = backend
        self.limits = limits or BridgeLimits()
        self.last_velocity = np.zeros(backend.layout.nv)

    def velocity_for(self, target: np.ndarray) -> np.ndarray:
        """The next command toward ``target``: proportional, velocity-clipped, acceleration-limited."""
        lim = self.limits
        wanted = lim.gain * self.backend.layout.error(target, self.backend.read_positions())
        wanted = np.clip(wanted, -lim.max_velocity, lim.max_velocity)
        max_change = lim.max_acceleration * lim.period
        return self.last_velocity + np.clip(wanted - self.last_velocity, -max_change, max_change)

    def tick(self, target: np.ndarray) -> np.ndarray:
        """Send one command and let one period pass; returns the command sent."""
        velocity = self.velocity_for(target)
        self.backend.send_velocities(velocity)
        self.last_velocity = velocity
        self.backend.wait(self.limits.period)
        return velocity

    def hold(self, target: np.ndarray, seconds: float) -> np.ndarray:
        """Track ``target`` for ``seconds``; returns the commands sent, (ticks, nv)."""
        ticks = max(1, round(seconds * self.limits.rate))
        return np.array([self.tick(target) for _ in range(ticks)])

    def stop(self) -> None:
        """Ramp to zero velocity within the acceleration limit, then send zero."""
        while np.abs(self.last_velocity).max(initial=0.0) > 1e-9:
            max_change = self.limits.max_acceleration * self.limits.period
            self.last_velocity = self.last_velocity - np.clip(self.last_velocity, -max_change, max_change)
            self.backend.send_velocities(self.last_velocity)
            self.backend.wait(self.limits.period)
        self.backend.stop()


class WallClockPacer:
    """Keeps a real-robot loop at the bridge rate (``time.sleep`` to the next tick)."""

    def __init__(self, rate: float):
        self.period = 1.0 / rate
        self.next_tick = time.monotonic()

    def wait(self) -> None:
        self.next_tick += self.period
        delay = self.next_tick - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            self.next_tick = time.monotonic()

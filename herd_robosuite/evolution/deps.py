"""The geometry of DEPS's path search (HERD §3.3, supplementary D): neighbours, Jacobian, direction, step.

Pure functions of arrays, so that every rule is tested on its own; the loop that
uses them is :mod:`herd_robosuite.evolution.evolve`.

- :func:`neighbours`: robots ahead of ``alpha`` toward ``goal``, each coordinate
  advanced by a uniform fraction of the sample range ``r`` (never past the goal).
  The batches NPG trains on and the robots the Jacobian is estimated from.
- :func:`coordinate_neighbours`: one robot per coordinate not at its goal, that
  coordinate alone advanced by ``r``: the Jacobian's other design, whose least
  squares is a finite difference per parameter.
- :func:`fit_jacobian`: least squares of the task signal on the offsets,
  ``signal_i ~ c + J . delta_i``; the minimum-norm solution where the offsets do
  not determine every coordinate (fewer robots than parameters, or a coordinate
  already at its goal).
- :func:`direction`: ``J/|J| + lam * (goal - alpha)/|goal - alpha|``, with every
  coordinate that points away from its goal (or sits at it) set to 0, so that the
  robot only ever moves toward the target.
- :func:`step`: ``alpha + xi * d/|d|``, where ``|.|`` is the step metric: ``"l2"``
  (a step of length xi in [0, 1]^D) or ``"linf"`` (the largest coordinate moves by
  xi: along the straight line every parameter advances by xi, REvolveR's scalar
  schedule). Coordinates stop at their goal values; within one step of the goal
  (in the same metric) the step lands on the goal.
"""
from __future__ import annotations

import numpy as np

STEP_METRICS = ("l2", "linf")
_EPS = 1e-12


def _norm(vector: np.ndarray, metric: str) -> float:
    if metric not in STEP_METRICS:
        raise ValueError(f"unknown step metric {metric!r}; expected one of {STEP_METRICS}")
    return float(np.linalg.norm(vector) if metric == "l2" else np.max(np.abs(vector), initial=0.0))


def _between(values: np.ndarray, alpha: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``values`` clipped, per coordinate, to the segment from ``alpha`` to ``goal``."""
    return np.clip(values, np.minimum(alpha, goal), np.maximum(alpha, goal))


def neighbours(alpha, goal, sample_range: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` robots ahead of ``alpha`` toward ``goal``: ``alpha + u * r * sign(goal - alpha)``, u ~ U[0, 1]^D.

    Coordinates already at their goal stay there; none passes its goal.
    """
    alpha, goal = np.asarray(alpha, dtype=float), np.asarray(goal, dtype=float)
    if sample_range < 0:
        raise ValueError(f"the sample range must be >= 0, got {sample_range}")
    offsets = rng.uniform(0.0, 1.0, size=(int(count), alpha.size)) * sample_range * np.sign(goal - alpha)
    return _between(alpha + offsets, alpha, goal)


def coordinate_neighbours(alpha, goal, sample_range: float) -> np.ndarray:
    """One robot per coordinate not yet at its goal: ``alpha`` with that coordinate alone advanced by ``r``
    toward its goal (never past it). With ``alpha`` itself among the robots, :func:`fit_jacobian`'s least
    squares is then each parameter's finite difference, ``(signal_i - signal_alpha) / offset_i``."""
    alpha, goal = np.asarray(alpha, dtype=float), np.asarray(goal, dtype=float)
    if sample_range <= 0:
        raise ValueError(f"the sample range must be > 0, got {sample_range}")
    moving = np.flatnonzero(alpha != goal)
    robots = np.tile(alpha, (moving.size, 1))
    robots[np.arange(moving.size), moving] += sample_range * np.sign(goal - alpha)[moving]
    return _between(robots, alpha, goal)


def fit_jacobian(offsets, signal) -> tuple[np.ndarray, float]:
    """Least-squares fit ``signal ~ c + J . offsets``; returns ``(J, c)``.

    :param offsets: [n, D] robots minus the robot the Jacobian is taken at.
    :param signal: [n] the task signal measured on each robot.

    A signal that is the same on every robot (every episode succeeded, or none) has
    no slope, and ``J`` is then exactly zero. Least squares would leave rounding
    residue divided by the offsets' size (72 robots of 40 parameters: 5e-15 at
    r = 0.03, 1.4e-12 at r = 1e-4), and the direction normalises any Jacobian
    above 1e-12 to unit length.
    """
    offsets, signal = np.asarray(offsets, dtype=float), np.asarray(signal, dtype=float)
    if offsets.ndim != 2 or signal.shape != (offsets.shape[0],):
        raise ValueError(f"need offsets [n, D] and a signal [n]; got {offsets.shape} and {signal.shape}")
    if signal.size and np.ptp(signal) == 0:
        return np.zeros(offsets.shape[1]), float(signal[0])
    design = np.hstack([np.ones((offsets.shape[0], 1)), offsets])
    solution, *_ = np.linalg.lstsq(design, signal, rcond=None)
    return solution[1:], float(solution[0])


def direction(alpha, goal, jacobian=None, weight: float = 1.0) -> np.ndarray:
    """The unnormalised step direction: ``J/|J| + weight * (goal - alpha)/|goal - alpha|``, toward the goal only.

    A zero (or absent) Jacobian leaves the straight line to the goal. Coordinates
    at their goal, or whose component points away from it, get 0. Should that
    remove everything (a gradient exactly opposite the goal), the straight line is
    returned, so the search always advances.
    """
    alpha, goal = np.asarray(alpha, dtype=float), np.asarray(goal, dtype=float)
    to_goal = goal - alpha
    distance = np.linalg.norm(to_goal)
    if distance <= _EPS:
        return np.zeros_like(alpha)
    out = weight * to_goal / distance
    if jacobian is not None:
        jacobian = np.asarray(jacobian, dtype=float)
        size = np.linalg.norm(jacobian)
        if size > _EPS:
            out = out + jacobian / size
    out = np.where(np.sign(out) == np.sign(to_goal), out, 0.0)
    out[np.abs(to_goal) <= _EPS] = 0.0
    if not np.any(out):
        out = to_goal / distance
    return out


def step(alpha, goal, heading, size: float, metric: str = "l2") -> np.ndarray:
    """``alpha`` moved by ``size`` (in ``metric``) along ``heading``; onto ``goal`` once within one step of it."""
    alpha, goal, heading = (np.asarray(v, dtype=float) for v in (alpha, goal, heading))
    if size <= 0:
        raise ValueError(f"the step size must be > 0, got {size}")
    if _norm(goal - alpha, metric) <= size:
        return goal.copy()
    length = _norm(heading, metric)
    if length <= _EPS:
        raise ValueError("the heading is zero: nothing to step along")
    return _between(alpha + size * heading / length, alpha, goal)


def rounds_along_line(dim: int, size: float, metric: str = "l2") -> int:
    """Steps from 0 to 1 along the straight line of ``dim`` parameters (the linear path's round count)."""
    length = _norm(np.ones(dim), metric)
    return int(np.ceil(length / size - 1e-9))

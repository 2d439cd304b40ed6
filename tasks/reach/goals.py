"""Where targets and obstacles are placed: the paper's sub-tasks.

* ``plane``: sub-task 1 restricted to the horizontal plane through the shoulder
  (the paper's "z = 0 plane" start for high-DoF robots);
* ``stationary``: sub-task 1, a fixed goal in 3-D with the obstacle near it;
* ``arc``: sub-task 2, the target moves along an arc (a piece of a circle in a
  random plane) during the episode, the obstacle near the arc. With the
  ``constant`` profile it sweeps the arc at one speed over the whole episode
  (the paper's arcs); with ``minimum_jerk`` it waits a moment, sweeps the arc
  with the bell-shaped speed of a human reaching movement (Flash and Hogan's
  minimum-jerk profile, peak 1.875x the mean speed) in a random share of the
  episode, and holds the end point: a hand that moves in bursts and stops,
  as the recorded wrist does;
* ``motion``: the target moves as a human hand does (``sample_motion``): a chain of
  minimum-jerk reaches and arcs whose peak speeds are drawn from 0.2-1.2 m/s,
  with pauses between them and reversals that go back the way they came.

In every case the obstacle centre is drawn uniformly (in volume, or in area
for the plane) within ``max_offset`` of a goal point, and in a share
``inside_fraction`` of episodes inside the obstacle's radius of it: goals inside
the obstacle are part of the task, as in the paper's Table I. The reward keeps
the arm about 7 cm from the obstacle centre with Table II's constants (where
the obstacle gradient c3·dR_O/dd_O equals the target gradient c1·δ), so such
goals cannot be reached; the robot should stop at the closest safe point.
"""
from __future__ import annotations

import numpy as np

from herd_robosuite.tasks.reach.robots import Workspace

TASKS = ("plane", "stationary", "arc", "motion")
MOTION_SPEEDS = (0.2, 1.2)  # m/s: peak speeds of the ``motion`` task's movements, a human hand's range
ARC_PROFILES = ("constant", "minimum_jerk")
MIN_JERK_PEAK = 1.875  # peak / mean speed of the minimum-jerk profile


def check_task(task: str) -> str:
    if task not in TASKS:
        raise ValueError(f"unknown reach task {task!r}: expected one of {TASKS}")
    return task


def check_arc_profile(profile: str) -> str:
    if profile not in ARC_PROFILES:
        raise ValueError(f"unknown arc profile {profile!r}: expected one of {ARC_PROFILES}")
    return profile


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """Share of the way covered at normalised time ``tau`` in [0, 1]: 10τ³ − 15τ⁴ + 6τ⁵."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def arc_phase(rng: np.random.Generator, n_points: int, profile: str, length: float,
              max_step: float | None) -> np.ndarray:
    """Share of the arc reached at each of ``n_points`` steps (0 at the start, 1 at the end).

    ``minimum_jerk``: a pause of up to a fifth of the points, then the sweep over a
    random number of steps, from the fewest that keep the peak step under
    ``max_step`` (m) to 2.5 times that (where the points allow), so that the
    fast movements a tracker falls behind on are common; then the end point holds.
    """
    check_arc_profile(profile)
    if profile == "constant" or n_points < 3:
        return np.linspace(0.0, 1.0, n_points)
    pause = int(rng.integers(0, n_points // 5 + 1))
    available = n_points - 1 - pause  # step intervals left for the sweep
    slowest_allowed = 1 if max_step is None else int(np.ceil(MIN_JERK_PEAK * length / max_step))
    shortest = min(max(slowest_allowed, 5), available)
    duration = int(rng.integers(shortest, min(available, int(2.5 * shortest)) + 1))
    return minimum_jerk((np.arange(n_points) - pause) / duration)


def sample_goal(rng: np.random.Generator, ws: Workspace, planar: bool) -> np.ndarray:
    """A point of the reachable shell, uniform in volume (or in area when planar)."""
    shoulder = np.asarray(ws.shoulder)
    for _ in range(1000):
        if planar:
            offset = rng.uniform(-ws.r_max, ws.r_max, size=3)
            offset[2] = ws.plane_z - shoulder[2]
        else:
            offset = rng.uniform(-ws.r_max, ws.r_max, size=3)
        point = shoulder + offset
        if ws.contains(point):
            return point
    raise RuntimeError("could not draw a goal inside the workspace; check its bounds")


def sample_obstacle(
    rng: np.random.Generator, anchor: np.ndarray, ws: Workspace, max_offset: float, planar: bool,
    min_shoulder_distance: float, inside_radius: float = 0.0, inside_fraction: float = 0.0,
) -> np.ndarray:
    """An obstacle centre near ``anchor``: within ``inside_radius`` of it with probability
    ``inside_fraction``, else uniformly within ``max_offset`` (in volume, or area if planar).

    The centre keeps ``min_shoulder_distance`` from the shoulder, where no arm
    motion could clear it.
    """
    shoulder = np.asarray(ws.shoulder)
    reach = inside_radius if rng.uniform() < inside_fraction else max_offset
    for _ in range(1000):
        direction = rng.normal(size=3)
        if planar:
            direction[2] = 0.0
        direction /= np.linalg.norm(direction) + 1e-12
        distance = reach * rng.uniform() ** (1 / 2 if planar else 1 / 3)
        centre = anchor + direction * distance
        if np.linalg.norm(centre - shoulder) >= min_shoulder_distance and centre[2] >= ws.z_min:
            return centre
    raise RuntimeError("could not place the obstacle; check max_offset and the workspace")


def sample_arc(rng: np.random.Generator, ws: Workspace, n_points: int, profile: str = "constant",
               max_step: float | None = None) -> np.ndarray:
    """``n_points`` positions along an arc inside the workspace, shape (n_points, 3).

    ``profile`` times the motion along it (see ``arc_phase``); ``max_step`` caps
    a minimum-jerk arc's peak step (m), shortening the arc where the episode is
    too short to sweep all of it that slowly.
    """
    for _ in range(1000):
        centre = sample_goal(rng, ws, planar=False)
        radius = rng.uniform(0.05, 0.15)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        v = np.cross(u, rng.normal(size=3))
        v /= np.linalg.norm(v)
        start = rng.uniform(0, 2 * np.pi)
        sweep = rng.uniform(0.5 * np.pi, 1.5 * np.pi) * rng.choice([-1.0, 1.0])
        if profile == "minimum_jerk" and max_step is not None:
            longest = max_step * (0.8 * n_points) / MIN_JERK_PEAK  # sweepable after the longest pause
            sweep *= min(1.0, longest / (radius * abs(sweep)))
        phi = start + sweep * arc_phase(rng, n_points, profile, radius * abs(sweep), max_step)
        points = centre + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
        if all(ws.contains(p) for p in points):
            return points
    raise RuntimeError("could not draw an arc inside the workspace")


def _min_jerk_samples(length: float, peak_speed: float, dt: float) -> np.ndarray:
    """Shares of the way (0..1) at each control step of a minimum-jerk movement of ``length`` m at ``peak_speed``."""
    duration = max(MIN_JERK_PEAK * length / peak_speed, 2 * dt)
    steps = max(2, int(np.ceil(duration / dt)))
    return minimum_jerk(np.arange(1, steps + 1) / steps)


def sample_motion(rng: np.random.Generator, ws: Workspace, n_points: int, dt: float,
                  speeds: tuple[float, float] = MOTION_SPEEDS) -> np.ndarray:
    """``n_points`` positions (one per control step of ``dt`` s) of a human-like hand motion in the workspace.

    From a random start, movements follow each other until the points are filled:
    a straight reach (5-25 cm), an arc (radius 5-15 cm, a quarter to three quarters
    of a turn), a reversal (back along the previous movement, a third to all of
    it), each timed by the minimum-jerk profile with a peak speed drawn
    uniformly from ``speeds`` (m/s); and pauses of 0.1-0.8 s. A movement that
    would leave the workspace is drawn again.
    """
    points = [sample_goal(rng, ws, planar=False)]
    previous = None  # the last movement's points, for a reversal
    while len(points) < n_points:
        here = points[-1]
        kind = rng.choice(["reach", "arc", "reverse", "pause"], p=[0.35, 0.3, 0.15, 0.2])
        if kind == "pause":
            points += [here] * max(1, int(round(rng.uniform(0.1, 0.8) / dt)))
            continue
        peak = rng.uniform(*speeds)
        for _ in range(100):
            if kind == "reverse" and previous is not None and len(previous) > 1:
                back = previous[::-1][: max(2, int(len(previous) * rng.uniform(1 / 3, 1.0)))]
                segments = np.linalg.norm(np.diff(back, axis=0), axis=1)
                share = _min_jerk_samples(max(float(np.sum(segments)), 1e-3), peak, dt)
                cumulative = np.r_[0.0, np.cumsum(segments)]
                along = share * cumulative[-1]
                move = np.stack([np.interp(along, cumulative, back[:, k]) for k in range(3)], axis=1)
            elif kind == "arc":
                radius = rng.uniform(0.05, 0.15)
                u = rng.normal(size=3)
                u /= np.linalg.norm(u)
                v = np.cross(u, rng.normal(size=3))
                v /= np.linalg.norm(v)
                sweep = rng.uniform(0.5 * np.pi, 1.5 * np.pi) * rng.choice([-1.0, 1.0])
                centre = here - radius * u  # the arc starts here (phase 0 along u)
                phi = sweep * _min_jerk_samples(radius * abs(sweep), peak, dt)
                move = centre + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
            else:
                direction = rng.normal(size=3)
                direction /= np.linalg.norm(direction)
                length = rng.uniform(0.05, 0.25)
                move = here + np.outer(_min_jerk_samples(length, peak, dt) * length, direction)
            if all(ws.contains(p) for p in move):
                break
        else:
            continue  # no such movement fits from here: draw another kind
        points += list(move)
        previous = np.vstack([here[None], move])
    return np.array(points[:n_points])

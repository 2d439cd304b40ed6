"""Measuring reach policies: Table I over random goals, and following a recorded hand.

Both run the deterministic (mean) action. Clearance is d_O, the distance from
the arm's link surfaces to the obstacle centre; the obstacle is penetrated when
it drops below the obstacle radius. By default contacts stay off, as in
training, so that a penetration shows up in the clearance instead of being
hidden by the contact solver pushing the arm back.
"""
from __future__ import annotations

import mujoco
import numpy as np
from tqdm.auto import tqdm

from herd_robosuite.reach.bridge import BridgeLimits, CommandBridge, SimulatedBackend
from herd_robosuite.reach.policy_io import ReachPolicy
from herd_robosuite.tasks.reach.reference import JacobianReference
from herd_robosuite.reach.shield import ObstacleShield, ShieldConfig

# What following should reach: a mean error at most 1.5x the reference's + 0.5 cm, and no penetration.
REFERENCE_GOAL = (1.5, 0.005)  # (factor, m)
EVAL_SEED = 20_220_000  # goals of the Table I evaluation: episode i uses seed EVAL_SEED + i


def evaluate(
    policy: ReachPolicy, n_goals: int = 100, seed: int = EVAL_SEED, collisions: bool = False,
    task: str = "stationary", progress: bool = False,
) -> dict:
    """Final target error and minimum clearance over ``n_goals`` random goals.

    Also the tracking error, the fingertip-to-target distance averaged over every
    step of every episode (for ``arc`` targets it includes the approach from the
    home pose; ``evaluate_tracking`` measures following as ``follow`` does).
    """
    if n_goals < 1:
        raise ValueError(f"n_goals must be >= 1, got {n_goals}")
    env = policy.make_env(task=task, collisions=collisions)
    radius = env.arm.obstacle_radius
    errors, clearances, inside, tracking = [], [], [], []
    for episode in tqdm(range(n_goals), desc="evaluating", disable=not progress):
        obs, info = env.reset(seed=seed + episode)
        inside.append(info["goal_inside_obstacle"])
        clearance = info["obstacle_distance"]
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs))
            clearance = min(clearance, info["obstacle_distance"])
            tracking.append(info["target_distance"])
            done = terminated or truncated
        errors.append(info["target_distance"])
        clearances.append(clearance)
    env.close()
    errors, clearances, inside = np.array(errors), np.array(clearances), np.array(inside)
    cm = lambda x: round(100 * float(x), 2)  # noqa: E731
    return {
        "robot": policy.robot,
        "algo": policy.algo,
        "policy": str(policy.path),
        "goals": n_goals,
        "mean_target_error_cm": cm(errors.mean()),
        "median_target_error_cm": cm(np.median(errors)),
        "mean_target_error_outside_obstacle_cm": cm(errors[~inside].mean()) if (~inside).any() else None,
        "mean_target_error_inside_obstacle_cm": cm(errors[inside].mean()) if inside.any() else None,
        "goals_inside_obstacle": int(inside.sum()),
        "mean_tracking_error_cm": cm(np.mean(tracking)),
        "mean_min_clearance_cm": cm(clearances.mean()),
        "min_min_clearance_cm": cm(clearances.min()),
        "obstacle_radius_cm": cm(radius),
        "episodes_penetrating_obstacle": int((clearances < radius).sum()),
        "collisions": collisions,
    }


def mean_return(policy: ReachPolicy, n_episodes: int = 10, seed: int = EVAL_SEED, **env_overrides) -> float:
    """Mean undiscounted episode return of the deterministic policy on fixed episodes."""
    env = policy.make_env(**env_overrides)
    total = 0.0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
            total += reward
            done = terminated or truncated
    env.close()
    return total / n_episodes


def default_obstacle(path: np.ndarray, radius: float, shoulder, seed: int = 0, gap: float = 0.04,
                     accept=None) -> np.ndarray:
    """An obstacle beside a trajectory: its surface ``gap`` from the nearest path point.

    Among candidate centres at that distance from the path, the one nearest the
    path's middle (not nearer the shoulder than 0.15 m, and passing ``accept``,
    e.g. clear of the arm's start pose) is taken, so the arm has to pass close
    by it while following.
    """
    rng = np.random.default_rng(seed)
    middle = path.mean(axis=0)
    best, best_score = None, np.inf
    for _ in range(4000):
        anchor = path[rng.integers(len(path))]
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        centre = anchor + direction * (radius + gap)
        nearest = np.linalg.norm(path - centre, axis=1).min()
        if nearest < radius + gap - 1e-6 or np.linalg.norm(centre - np.asarray(shoulder)) < 0.15 + radius:
            continue
        score = np.linalg.norm(centre - middle)
        if score < best_score and (accept is None or accept(centre)):
            best, best_score = centre, score
    if best is None:
        raise RuntimeError("could not place an obstacle beside the trajectory; give one explicitly")
    return best


def follow(
    policy: ReachPolicy, path: np.ndarray, obstacle: np.ndarray | None = None, settle_steps: int = 40,
    collisions: bool = False, bridge: BridgeLimits | None = None, shield: ShieldConfig | None = None,
    frames_every: int = 0, progress: bool = False, reference: bool = True,
) -> dict:
    """Follow ``path`` (N×3, one point per control step) while avoiding the obstacle.

    The first ``settle_steps`` hold the path's first point so the arm can get
    there from its home pose; tracking error counts from the first point of the
    recording on. With ``bridge`` set, actions go through the command bridge
    (joint targets → limited joint velocities) to a simulated backend instead of
    straight to the velocity servos. With ``shield`` set, every action passes
    the obstacle shield first (``herd_robosuite.reach.shield``). With ``reference``
    (the default), the physical reference (``herd_robosuite.tasks.reach.reference``) runs
    the same path, env and settle, and the figures carry its errors, the policy's
    ratio to it and the goal (``REFERENCE_GOAL``). Returns the figures and the time
    series.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2:
        raise ValueError(f"path must have shape (N >= 2, 3), got {path.shape}")
    render = frames_every > 0
    env = policy.make_env(
        task="stationary", episode_steps=settle_steps + len(path), collisions=collisions,
        render_mode="rgb_array" if render else None,
    )
    radius = env.arm.obstacle_radius
    full_path = np.concatenate([np.repeat(path[:1], settle_steps, axis=0), path])
    if obstacle is None:
        env.reset(seed=0, options={"target_path": full_path, "obstacle": path[0]})

        def clear_of_start_pose(centre):
            return env.place_obstacle(centre) > radius + 0.05

        obstacle = default_obstacle(path, radius, env.arm.workspace.shoulder, accept=clear_of_start_pose)
    obstacle = np.asarray(obstacle, float)
    run = _track(env, policy.act, full_path, obstacle, bridge=bridge, shield=shield, frames_every=frames_every,
                 progress=progress)
    error = run["tracking_error"][settle_steps:]
    figures = {
        "robot": policy.robot,
        "policy": str(policy.path),
        "frames": len(path),
        "control_rate_hz": round(1.0 / env.arm.control_dt, 3),
        **_error_figures(error, run["clearance"], radius),
        "obstacle": [round(float(x), 4) for x in obstacle],
        "bridge": bridge is not None,
        "shield": None if shield is None else shield.as_dict(),
        "shield_interventions": run["shield_interventions"],
    }
    out = {"fingertip": run["fingertip"], "target": run["target"], "clearance": run["clearance"],
           "shielded": run["shielded"], "tracking_error": error, "settle_steps": settle_steps,
           "frames": run["frames"], "control_dt": env.arm.control_dt}
    if reference:
        ref_env = policy.make_env(task="stationary", episode_steps=settle_steps + len(path), collisions=collisions,
                                  action_mode="velocity")
        ref = _track(ref_env, JacobianReference(ref_env).act, full_path, obstacle)
        ref_error = ref["tracking_error"][settle_steps:]
        figures["reference"] = _error_figures(ref_error, ref["clearance"], radius)
        # How fast the arm moved its fingertip going flat out: the speed a recording can be slowed to.
        figures["reference"]["peak_fingertip_speed_m_s"] = round(
            float(np.linalg.norm(np.diff(ref["fingertip"][settle_steps:], axis=0), axis=1).max() / env.arm.control_dt), 3)
        figures["reference_ratio"] = round(float(error.mean() / max(ref_error.mean(), 1e-9)), 3)
        goal = REFERENCE_GOAL[0] * ref_error.mean() + REFERENCE_GOAL[1]
        figures["reference_goal_cm"] = round(100 * float(goal), 2)
        figures["within_reference_goal"] = bool(error.mean() <= goal and not figures["obstacle_penetrated"])
        out["reference_fingertip"], out["reference_tracking_error"] = ref["fingertip"], ref_error
    out["figures"] = figures
    return out


def _error_figures(error: np.ndarray, clearance: np.ndarray, radius: float) -> dict:
    return {
        "mean_tracking_error_cm": round(100 * float(error.mean()), 2),
        "max_tracking_error_cm": round(100 * float(error.max()), 2),
        "min_clearance_cm": round(100 * float(clearance.min()), 2),
        "obstacle_radius_cm": round(100 * radius, 2),
        "obstacle_penetrated": bool(clearance.min() < radius),
    }


def _track(env, act, full_path: np.ndarray, obstacle: np.ndarray, bridge: BridgeLimits | None = None,
           shield: ShieldConfig | None = None, frames_every: int = 0, progress: bool = False) -> dict:
    """One run of ``act`` (observation -> action) along ``full_path``; closes ``env``."""
    obs, info = env.reset(seed=0, options={"target_path": full_path, "obstacle": obstacle})
    command_bridge = None
    if bridge is not None:
        backend = SimulatedBackend(env.model, env.data, list(env.arm.joints))
        command_bridge = CommandBridge(backend, bridge)
    obstacle_shield = None if shield is None else ObstacleShield(env, shield)
    fingertip, targets, clearance, shielded, frames = [], [], [], [], []
    for step in tqdm(range(len(full_path)), desc="following", disable=not progress):
        target = env.target
        action = act(obs)
        if obstacle_shield is not None:
            before = obstacle_shield.interventions
            action = obstacle_shield.filter(action)
            shielded.append(obstacle_shield.interventions > before)
        if command_bridge is None:
            obs, _, _, _, info = env.step(action)
        else:
            obs, info = _bridged_step(env, command_bridge, action)
        mujoco.mj_kinematics(env.model, env.data)  # where the step left the arm (a step's own positions lag a substep)
        fingertip.append(env.fingertip)
        targets.append(target)
        clearance.append(info["obstacle_distance"])
        if frames_every > 0 and step % frames_every == 0:
            frames.append(env.render())
    env.close()
    fingertip, targets = np.array(fingertip), np.array(targets)
    return {
        "fingertip": fingertip, "target": targets, "clearance": np.array(clearance),
        "tracking_error": np.linalg.norm(fingertip - targets, axis=1),
        "shielded": np.array(shielded, dtype=bool),  # per step: the shield changed the action (empty without it)
        "shield_interventions": None if obstacle_shield is None else obstacle_shield.interventions,
        "frames": frames,
    }


def evaluate_tracking(policy: ReachPolicy, n_paths: int = 30, seed: int = EVAL_SEED, settle_steps: int = 40,
                      shield: ShieldConfig | None = None, progress: bool = False) -> dict:
    """``follow`` on ``n_paths`` paths of the policy's own training distribution (arcs, or human-like motion).

    Each arc gets the obstacle that ``follow`` places beside a recording, and the
    first point is held for ``settle_steps``, so this is the motion-capture test
    on synthetic paths: what a sub-task-2 policy is selected on, never the
    recording itself.
    """
    if n_paths < 1:
        raise ValueError(f"n_paths must be >= 1, got {n_paths}")
    env = policy.make_env(task="motion" if policy.meta["env"].get("task") == "motion" else "arc")
    errors, clearances, penetrated = [], [], 0
    for i in tqdm(range(n_paths), desc="tracking", disable=not progress):
        path = env.sample_path(np.random.default_rng(seed + i))
        figures = follow(policy, path, settle_steps=settle_steps, shield=shield, reference=False)["figures"]
        errors.append(figures["mean_tracking_error_cm"])
        clearances.append(figures["min_clearance_cm"])
        penetrated += figures["obstacle_penetrated"]
    env.close()
    return {
        "paths": n_paths,
        "mean_tracking_error_cm": round(float(np.mean(errors)), 2),
        "mean_min_clearance_cm": round(float(np.mean(clearances)), 2),
        "paths_penetrating_obstacle": int(penetrated),
    }


def _bridged_step(env, command_bridge: CommandBridge, action: np.ndarray):
    """One control step through the bridge: the action becomes a joint target, held for dt."""
    backend = command_bridge.backend
    velocity = np.clip(np.asarray(action, float), -1, 1) * env.arm.max_joint_speed
    target = backend.layout.integrate(backend.read_positions(), velocity, env.arm.control_dt)
    command_bridge.hold(target, env.arm.control_dt)
    info = {"target_distance": env.target_distance(), "obstacle_distance": env.obstacle_distance()}
    env.advance_target()
    return env.observe(), info

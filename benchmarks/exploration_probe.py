"""A carried policy where its run stands: how much of its failure is exploration noise, and where DEPS would steer.

Loads an evolution run's policy from its checkpoint (the round's best-measured
one with ``--kept``, else the current one), or a saved policy file (with
``--alpha`` and ``--target``), and measures it on the robot the run stands on (or
``--alpha``): sampled episodes at its own std and at narrower ones
(the log-std shifted by log of each scale), and its mean action. Every episode
starts from the demonstration's initial state, as the evolution's measurements do::

    python benchmarks/exploration_probe.py \\
        benchmarks/results/evolution_runs/sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-cap2400k-seed0 \\
        --kept --alpha 0.7542032219501575 --scales 1,0.5,0.25 --episodes 24 --workers 2

prints one JSON line per measurement (the expert on the hand:
``python benchmarks/exploration_probe.py tasks/data/experts/008_pudding_box_synthetic/sawyer/policy.safetensors --alpha 0``). A policy whose mean succeeds while its
sampled episodes fail is held back by the gate (``herd evolve --gate sampled``)
for its noise, not for what it does (README, Evolution).

With ``--jacobian N`` it also fits, as a ``deps`` run would on that robot, the
least-squares slope of episode success against the robot parameters from N
sampled episodes (the first 12 on the robot itself, the rest on robots drawn up
to the run's sample range ahead, ``herd_robosuite.evolution.deps``), and prints the
parameters with the steepest falls and those the DEPS direction would hold back;
``--jacobian-mean`` takes the policy's mean action instead, as ``herd evolve --gate
mean`` does. At a cliff of the straight line it says whether DEPS would have
steered around it (README, Evolution)::

    python benchmarks/exploration_probe.py \\
        benchmarks/results/evolution_runs/sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-cap2400k-seed0 \\
        --kept --alpha 0.7542032219501575 --scales 1 --episodes 1 --jacobian 72 --jacobian-mean --seed 1

With ``--advance DELTAS`` it also advances each parameter alone by each delta
(toward its goal, clipped at 1) and names those whose advance alone makes the
policy's mean action fail: a finite difference per parameter, one
deterministic episode each (D + 1 episodes a delta), that says which of a
cliff's parameters make it (README, Evolution)::

    python benchmarks/exploration_probe.py \
        benchmarks/results/evolution_runs/sawyer-deps-on-failure-jac-mean-default-l2-on-alpha-held-r0.03-restore3-fade-std0.5-minstep0.00375-cap3600k-seed0 \
        --kept --scales 1 --episodes 1 --advance 0.003,0.01,0.03
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import NamedTuple

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402


class RunPolicy(NamedTuple):
    """A policy of a run's checkpoint, and where the run stands."""

    policy: object
    alpha: np.ndarray
    target: str
    scene: str | None
    sample_range: float  # how far ahead the run now draws robots (its r, shrunk by every passing batch)


def checkpoint_policy(run_dir: Path, kept: bool) -> RunPolicy:
    """The run's current policy, or with ``kept`` the round's best-measured one, and where the run stands."""
    from herd_robosuite.evolution.evolve import CHECKPOINT
    from herd_robosuite.learning.serialization import read_tensors
    from herd_robosuite.learning.train import restore_policy

    tensors, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    prefix = "kept.policy." if kept else "policy."
    if not any(k.startswith(prefix) for k in tensors):
        raise SystemExit(f"exploration_probe: error: {run_dir / CHECKPOINT} keeps no policy of its round")
    policy = restore_policy(tensors, (meta["kept"] if kept else meta)["policy_config"], prefix=prefix)
    return RunPolicy(policy, np.asarray(meta["state"]["alpha"]), meta["config"]["target"], meta["config"]["scene"],
                     float(meta["state"]["sample_range"]))


def summarise_jacobian(jacobian: np.ndarray, alpha: np.ndarray, names: list[str], steepest: int = 6) -> dict:
    """The parameters whose advance costs the most success, and those DEPS's direction holds back
    (its component set to 0: the slope outweighs the straight line's pull; ``deps.direction``)."""
    from herd_robosuite.evolution import deps

    goal = np.ones_like(alpha)
    heading = deps.direction(alpha, goal, jacobian, 1.0)
    slopes = np.round(jacobian, 2)
    order = np.argsort(slopes)
    return {"steepest_falls": [[names[i], float(slopes[i])] for i in order[:steepest] if slopes[i] < 0],
            "held_back": [names[i] for i in np.flatnonzero((heading == 0) & (alpha < goal))],
            "jacobian_norm": round(float(np.linalg.norm(jacobian)), 3)}


def episode_success(policy, factory, robots: np.ndarray, seed: int, workers: int, deterministic: bool) -> np.ndarray:
    """One episode per row of ``robots`` from the demonstration's initial state, as the evolution's measurements
    run; 1.0 where it succeeded."""
    from herd_robosuite.evolution.evolve import EvolveConfig
    from herd_robosuite.learning.sampler import Sampler

    with Sampler(factory, n_workers=workers) as sampler:
        episodes = sampler.sample(policy, n_episodes=len(robots), seed=seed, horizon=EvolveConfig.horizon,
                                  deterministic=deterministic, episode_start=lambda index: (0, 0),
                                  episode_alpha=lambda index: robots[index])
    return np.array([float(ep.success) for ep in episodes])


def fit_jacobian_at(policy, factory, alpha: np.ndarray, sample_range: float, n_episodes: int, seed: int,
                    workers: int, on_alpha: int = 12, deterministic: bool = False) -> dict:
    """Success on ``on_alpha`` episodes at ``alpha`` and ``n_episodes - on_alpha`` on robots drawn ahead of it
    within ``sample_range`` (``deps.neighbours``), and its least-squares Jacobian; sampled actions, or with
    ``deterministic`` the policy's mean (``herd evolve --gate mean``: success then varies with the robot alone)."""
    from herd_robosuite.evolution import deps

    on_alpha = min(on_alpha, n_episodes)
    rng = np.random.default_rng([seed, 2])
    robots = np.vstack([np.tile(alpha, (on_alpha, 1)),
                        deps.neighbours(alpha, np.ones_like(alpha), sample_range, n_episodes - on_alpha, rng)])
    success = episode_success(policy, factory, robots, seed, workers, deterministic)
    jacobian, _ = deps.fit_jacobian(robots - alpha, success)
    return {"jacobian": jacobian, "success_on_alpha": float(success[:on_alpha].mean()),
            "success_ahead": float(success[on_alpha:].mean()) if n_episodes > on_alpha else None}


def advanced_alone(alpha: np.ndarray, delta: float) -> tuple[np.ndarray, np.ndarray]:
    """The robots ``alpha`` with one parameter advanced by ``delta`` toward its goal (1), one row per
    parameter not yet at its goal, and the index of the parameter each row advances."""
    from herd_robosuite.evolution import deps

    goal = np.ones_like(alpha)
    return deps.coordinate_neighbours(alpha, goal, delta), np.flatnonzero(alpha != goal)


def advance_alone(policy, factory, alpha: np.ndarray, names: list[str], deltas: list[float], workers: int) -> dict:
    """The mean action's success on ``alpha`` and, for each delta, the parameters whose advance alone by it
    makes the mean action fail (:func:`advanced_alone`; the episodes are deterministic: one a robot)."""
    rows = [advanced_alone(alpha, delta) for delta in deltas]
    robots = np.vstack([alpha[None]] + [r for r, _ in rows])
    success = episode_success(policy, factory, robots, seed=0, workers=workers, deterministic=True).astype(bool)
    breaks, offset = {}, 1
    for delta, (_, moved) in zip(deltas, rows):
        breaks[delta] = [names[i] for i, ok in zip(moved, success[offset:offset + len(moved)]) if not ok]
        offset += len(moved)
    return {"mean_action_success_on_alpha": float(success[0]), "fails_when_advanced_alone": breaks,
            "parameters_advanced": {delta: len(moved) for delta, (_, moved) in zip(deltas, rows)}}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", type=Path, help="an evolution run folder, or a policy file")
    parser.add_argument("--kept", action="store_true", help="the round's best-measured policy, not the current one")
    parser.add_argument("--target", default="sawyer", help="a policy file's target robot (a run says its own)")
    parser.add_argument("--alpha", type=float, help="every parameter at this value (default: where the run stands)")
    parser.add_argument("--scales", default="1,0.5,0.25", help="factors on the policy's std, comma-separated")
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--seed", type=int, default=777)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--jacobian", type=int, default=0, metavar="N",
                        help="also fit DEPS's Jacobian there from N sampled episodes (0: not)")
    parser.add_argument("--jacobian-mean", action="store_true",
                        help="the Jacobian's episodes take the policy's mean action, as under herd evolve --gate mean")
    parser.add_argument("--sample-range", type=float,
                        help="how far ahead the Jacobian's robots are drawn (default: the run's r; 0.03, herd evolve's default, for a file)")
    parser.add_argument("--advance", metavar="DELTAS",
                        help="also advance each parameter alone by each delta (comma-separated) and name those "
                             "whose advance makes the mean action fail")
    args = parser.parse_args()
    try:
        deltas = [float(s) for s in args.advance.split(",")] if args.advance else []
    except ValueError:
        parser.error(f"--advance takes numbers separated by commas, got {args.advance!r}")
    if not all(math.isfinite(d) and 0 < d <= 1 for d in deltas):
        parser.error(f"every --advance delta must lie in (0, 1], got {args.advance!r}")
    try:
        scales = [float(s) for s in args.scales.split(",")]
    except ValueError:
        parser.error(f"--scales takes numbers separated by commas, got {args.scales!r}")
    if not all(math.isfinite(s) and s > 0 for s in scales):
        parser.error(f"every scale must be a positive number, got {args.scales!r}")
    if args.jacobian < 0 or (args.sample_range is not None and not (math.isfinite(args.sample_range) and args.sample_range > 0)):
        parser.error("--jacobian takes a number of episodes >= 0 and --sample-range a positive number")

    from herd_robosuite.learning.evaluation import evaluate_policy
    from herd_robosuite.evolution.evolve import EvolveConfig
    from herd_robosuite.learning.hand_task import HERD, HandTaskFactory
    from herd_robosuite.models.space import load_space

    if args.source.is_dir():
        policy, alpha, target, scene, sample_range = checkpoint_policy(args.source, args.kept)
    else:
        from herd_robosuite.learning.policies import load_policy

        if args.alpha is None:
            parser.error("a policy file needs --alpha (a run folder says where it stands)")
        policy, target, scene, sample_range = load_policy(args.source), args.target, None, EvolveConfig.sample_range
        alpha = np.zeros(load_space(target).dim)
    if args.alpha is not None:
        alpha = np.full(alpha.shape, args.alpha)
    factory = HandTaskFactory(scene=scene, robot=HERD, target=target, alpha=tuple(float(a) for a in alpha))
    own = policy.log_std.detach().clone()
    where = {"source": args.source.name, "kept": args.kept, "alpha_mean": round(float(alpha.mean()), 6)}
    for scale in scales:
        with torch.no_grad():
            policy.log_std.copy_(own + math.log(scale))
        result = evaluate_policy(policy, factory, n_episodes=args.episodes, seed=args.seed, deterministic=False,
                                 start_state=0, n_workers=args.workers)
        print(json.dumps({**where, "std_scale": scale, "sampled_success": result["success"],
                          "episodes": result["episodes"]}), flush=True)
    mean = evaluate_policy(policy, factory, n_episodes=1, deterministic=True, start_state=0, n_workers=1)
    print(json.dumps({**where, "mean_action_success": mean["success"]}), flush=True)
    if args.jacobian:
        with torch.no_grad():
            policy.log_std.copy_(own)
        sample_range = args.sample_range or sample_range
        # As herd evolve measures: 12 sampled episodes on alpha, or the mean action's one (its episodes are all the same).
        fit = fit_jacobian_at(policy, factory, alpha, sample_range, args.jacobian, args.seed, args.workers,
                              on_alpha=1 if args.jacobian_mean else 12, deterministic=args.jacobian_mean)
        print(json.dumps({**where, "jacobian_episodes": args.jacobian, "jacobian_actions":
                          "mean" if args.jacobian_mean else "sampled", "sample_range": sample_range,
                          "success_on_alpha": fit["success_on_alpha"], "success_ahead": fit["success_ahead"],
                          **summarise_jacobian(fit["jacobian"], alpha, list(load_space(target).names))}), flush=True)
    if deltas:
        found = advance_alone(policy, factory, alpha, list(load_space(target).names), deltas, args.workers)
        for delta in deltas:
            print(json.dumps({**where, "advance": delta,
                              "mean_action_success_on_alpha": found["mean_action_success_on_alpha"],
                              "parameters_advanced": found["parameters_advanced"][delta],
                              "fails_when_advanced_alone": found["fails_when_advanced_alone"][delta]}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

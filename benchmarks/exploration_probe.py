"""How much of a carried policy's failure on its robot is exploration noise.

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
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402


def checkpoint_policy(run_dir: Path, kept: bool):
    """The run's current policy, or with ``kept`` the round's best-measured one, and the run's alpha and target."""
    from herd_robosuite.learning.evolve import CHECKPOINT
    from herd_robosuite.learning.policies import GaussianMLPPolicy
    from herd_robosuite.learning.serialization import read_tensors

    tensors, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    prefix = "kept.policy." if kept else "policy."
    if not any(k.startswith(prefix) for k in tensors):
        raise SystemExit(f"exploration_probe: error: {run_dir / CHECKPOINT} keeps no policy of its round")
    policy = GaussianMLPPolicy.from_config((meta["kept"] if kept else meta)["policy_config"])
    policy.load_state_dict({k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)})
    return policy, np.asarray(meta["state"]["alpha"]), meta["config"]["target"], meta["config"]["scene"]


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
    args = parser.parse_args()
    try:
        scales = [float(s) for s in args.scales.split(",")]
    except ValueError:
        parser.error(f"--scales takes numbers separated by commas, got {args.scales!r}")
    if not all(math.isfinite(s) and s > 0 for s in scales):
        parser.error(f"every scale must be a positive number, got {args.scales!r}")

    from herd_robosuite.learning.evaluation import evaluate_policy
    from herd_robosuite.learning.hand_task import HERD, HandTaskFactory

    if args.source.is_dir():
        policy, alpha, target, scene = checkpoint_policy(args.source, args.kept)
    else:
        from herd_robosuite.learning.policies import load_policy
        from herd_robosuite.models.space import load_space

        if args.alpha is None:
            parser.error("a policy file needs --alpha (a run folder says where it stands)")
        policy, target, scene = load_policy(args.source), args.target, None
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
    return 0


if __name__ == "__main__":
    sys.exit(main())

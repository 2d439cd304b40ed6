#!/usr/bin/env python
"""How much action noise the demonstration's grasp survives: the replay with Gaussian noise per action group.

    .venv/bin/python scripts/probe_replay_noise.py 008_pudding_box_synthetic --episodes 3

Replays the scene's retargeted demonstration on the alpha = 0 hand (``bench_tasks.replay_demo``)
with i.i.d. noise added each step to one group of the normalised action: the arm's OSC command,
the six elbow servos (hand placement), or the 24 finger/wrist servos. One JSON line per (group,
std): the steps at the goal of each episode (success needs 30). An exploring policy adds noise
of its own std to every action dimension; where the replay does not survive a given std, an
NPG policy exploring with it never sees the grasp succeed from the demonstration's start.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--stds", default="0.02,0.05,0.1,0.3", help="noise std values (normalised action units)")
    parser.add_argument("--target", default="sawyer", choices=("sawyer", "jaco"))
    args = parser.parse_args(argv)

    import herd_robosuite  # noqa: F401
    from herd_robosuite.bench.tasks import replay_demo
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.demos.handscene import QPOS_NAMES
    from herd_robosuite.models.adroit import ELBOW_JOINTS

    env = make_env("HerdDexYCB", args.target, 0.0, scene=args.scene)
    hand_start = env.action_dim - env.robots[0].gripper["right"].dof  # the hand's servos follow the arm's command
    n_elbow = len(ELBOW_JOINTS)  # the elbow servos come first among them (QPOS_NAMES order)
    groups = {
        "arm": slice(0, hand_start),
        "elbow": slice(hand_start, hand_start + n_elbow),
        "fingers": slice(hand_start + n_elbow, hand_start + len(QPOS_NAMES)),
    }
    for name, dims in groups.items():
        for std in (float(v) for v in args.stds.split(",")):
            steps = []
            for episode in range(args.episodes):
                rng = np.random.default_rng(episode)

                def perturb(action, _step, dims=dims, std=std, rng=rng):
                    noisy = action.copy()
                    noisy[dims] += std * rng.standard_normal(noisy[dims].shape)
                    return noisy

                steps.append(replay_demo(env, perturb=perturb)["success_steps"])
            print(json.dumps({"scene": args.scene, "group": name, "std": std, "steps_at_goal": steps,
                              "successes": sum(s >= env.success_steps_required for s in steps)}), flush=True)
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

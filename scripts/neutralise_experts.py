"""Re-ship every shipped expert with its weights for the hand's idle parts zeroed (``expert.neutralise_expert``).

    .venv/bin/python scripts/neutralise_experts.py [--episodes 50] [--target sawyer]

Experts trained before ``TrainConfig.hold_idle`` existed carry drifted weights for
the arm's and the grip's actions and for readings that never change on the hand;
an idle action's neutral value can also change with its robot (the Jaco grip's, when
its command took robosuite's sign: +1 closes).
Each is neutralised, re-evaluated on the hand (deterministic, from frame 0) and
re-shipped; an expert that is already neutral is left as it is.
"""
from __future__ import annotations

import argparse
import json
import shlex
import sys

from herd_robosuite.learning.expert import EXPERT_ROOT, neutralise_expert


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--target", action="append", help="only this target's experts (repeatable; default: all)")
    args = parser.parse_args(argv)
    command = "python " + " ".join(shlex.quote(a) for a in sys.argv)
    for policy in sorted(EXPERT_ROOT.glob("*/*/policy.safetensors")):
        scene, target = policy.parent.parent.name, policy.parent.name
        if args.target and target not in args.target:
            continue
        evaluation = neutralise_expert(scene, target, command=command, episodes=args.episodes, workers=args.workers)
        print(json.dumps({"scene": scene, "target": target, "success": evaluation["success"],
                          "length_mean": evaluation["length_mean"]}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

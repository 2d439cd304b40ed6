"""Benchmark of the evolvable robot (same figures as ``herd bench models --json``).

    python benchmarks/bench_models.py [--quick] [--stability-only]

``--stability-only`` runs the stability sweep alone (no timing, so another job may run beside it)
and writes it to ``benchmarks/results/stability_sweep.json`` as well.
"""
import argparse
import json
from pathlib import Path

from herd_robosuite.bench.models import run, stability
from herd_robosuite.utils.quiet import mujoco_warnings_to_stderr

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--stability-only", action="store_true")
    args = parser.parse_args()
    mujoco_warnings_to_stderr()  # the JSON goes to stdout
    if args.stability_only:
        result = dict(stability(args.quick), quick=args.quick)
        if not args.quick:
            out = Path(__file__).resolve().parent / "results" / "stability_sweep.json"
            out.write_text(json.dumps(result, indent=2) + "\n")
    else:
        result = run(quick=args.quick)
    print(json.dumps(result, indent=2))

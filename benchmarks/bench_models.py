"""Benchmark of the evolvable robot (same figures as ``herd bench models --json``).

    python benchmarks/bench_models.py [--quick]
"""
import argparse
import json

from herd_robosuite.bench_models import run
from herd_robosuite._quiet import mujoco_warnings_to_stderr

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    mujoco_warnings_to_stderr()  # the JSON goes to stdout
    print(json.dumps(run(quick=parser.parse_args().quick), indent=2))

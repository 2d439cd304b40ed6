"""Hands of human proportions: every shipped demo with its hand's bones rescaled, retargeted and replayed.

    python benchmarks/bench_proportions.py [--scenes 008_pudding_box_synthetic ...] [--hands long_fingers ...]

For each scene and each hand of ``herd_robosuite.demos.dexycb.proportions.PROPORTIONS``,
``write_rescaled_sequence`` writes the scene with every bone of the recorded hand
scaled (0.85-1.2 per segment) into a temporary folder; ``herd retarget`` fits the
Adroit hand to it as it is (``fitted``) and with ``--calibrate-bones`` (``calibrated``:
the recorded bones rescaled to Adroit's first), and the alpha = 0 Sawyer-target robot
replays each's states open loop (``bench_tasks.replay_demo``), as it replays the
original's shipped states. Reported: keypoint fit (to the keypoints the fit was given),
penetration (mean and worst frame) and the replay's outcome, against the original's.

Writes ``benchmarks/results/proportions.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
RESULTS = Path(__file__).resolve().parent / "results"


def fit_and_replay(name: str, where: str, states=None) -> dict:
    from herd_robosuite.bench.tasks import replay_demo
    from herd_robosuite.evolution.manager import make_env

    env = make_env("HerdDexYCB", "sawyer", 0.0, scene=where, **({} if states is None else {"states": states}))
    try:
        return replay_demo(env)
    finally:
        env.close()


def one(name: str, hand: str, work: Path) -> dict:
    from dataclasses import asdict

    from herd_robosuite.demos.dexycb.proportions import PROPORTIONS, write_rescaled_sequence
    from herd_robosuite.demos.state_trajectory import load_state_trajectory
    from herd_robosuite.tasks.scenes import get_scene

    scene = get_scene(name)
    folder = write_rescaled_sequence(scene.sequence_dir, work / f"{name}-{hand}", PROPORTIONS[hand], scene.dataset_root)
    original = scene.load_states().fit_quality()
    out = {"scene": name, "hand": hand, "proportions": asdict(PROPORTIONS[hand]),
           "original": {"fit_mm": original["keypoint_fit_mm"], "replay": fit_and_replay(name, name)}}
    for label, extra in (("fitted", []), ("calibrated", ["--calibrate-bones"])):
        states_path = folder / f"{label}_states.npz"
        run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", str(folder), "--out",
                              str(states_path), "--no-progress", "--json", *extra], capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"herd retarget {folder} failed: {run.stderr[-2000:]}")
        fitted = json.loads(run.stdout)
        states = load_state_trajectory(states_path)
        out[label] = {
            "command": "herd retarget SEQUENCE " + " ".join(extra), "fit_mm": fitted["ik_keypoint_fit_mm"],
            "penetration_cm3": {"mean": fitted["ik_penetration_cm3"], "worst_frame": fitted["ik_penetration_max_cm3"]},
            "quality": fitted["quality"], "bone_factors": fitted.get("bone_factors"),
            "replay": fit_and_replay(name, str(folder), states) if fitted["quality"] == "good" else None,
        }
    return out


def main() -> int:
    from herd_robosuite.demos.dexycb.proportions import PROPORTIONS
    from herd_robosuite.learning.serialization import write_json
    from herd_robosuite.tasks.scenes import scene_names

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="*", default=None, help="embedded scenes (default: all)")
    parser.add_argument("--hands", nargs="*", default=None, choices=sorted(PROPORTIONS), help="default: all")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes or scene_names():
            for hand in args.hands or sorted(PROPORTIONS):
                rows.append(one(name, hand, Path(tmp)))
                print(json.dumps(rows[-1]), flush=True)
    write_json(RESULTS / "proportions.json", {"command": "python benchmarks/bench_proportions.py", "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Left hands: the mirror image of every shipped demo, retargeted and replayed, against the original.

    python benchmarks/bench_mirror.py [--scenes 008_pudding_box_synthetic ...]

For each scene, ``write_mirrored_sequence`` writes its exact mirror image as a
left-hand DexYCB recording into a temporary folder; ``herd retarget`` fits it
(mirrored back into a right-hand scene), and the alpha = 0 Sawyer-target robot
replays the states open loop (``bench_tasks.replay_demo``), as it replays the
original's shipped states. Goal: the mirror's fit within 1.5x the original's +
1 mm, and the replay succeeding where the original's does.

Writes ``benchmarks/results/mirror.json``.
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


def one_scene(name: str, work: Path) -> dict:
    from herd_robosuite.bench.tasks import replay_demo
    from herd_robosuite.demos.dexycb.mirror import write_mirrored_sequence
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.demos.state_trajectory import load_state_trajectory
    from herd_robosuite.tasks.scenes import get_scene

    scene = get_scene(name)
    folder = write_mirrored_sequence(scene.sequence_dir, work / name, scene.dataset_root)
    run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", str(folder), "--no-progress", "--json"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"herd retarget {folder} failed: {run.stderr[-2000:]}")
    retargeted = json.loads(run.stdout)
    mirrored_states = load_state_trajectory(folder / "retargeted_states.npz")
    replays = {}
    for label, where in (("original", name), ("mirror", str(folder))):
        env = make_env("HerdDexYCB", "sawyer", 0.0, scene=where)
        replays[label] = replay_demo(env)
        env.close()
    original_fit = scene.load_states().fit_quality()["keypoint_fit_mm"]
    mirror_fit = mirrored_states.fit_quality()["keypoint_fit_mm"]
    return {
        "scene": name, "mano_side": retargeted["mano_side"], "mirrored": retargeted["mirrored"],
        "fit_mm": {"original": original_fit, "mirror": mirror_fit},
        "fit_goal_mm": round(1.5 * original_fit + 1.0, 3), "fit_ok": mirror_fit <= 1.5 * original_fit + 1.0,
        "replay": replays, "replay_ok": replays["mirror"]["success"] == replays["original"]["success"],
        "quality": retargeted["quality"],
    }


def main() -> int:
    from herd_robosuite.learning.serialization import write_json
    from herd_robosuite.tasks.scenes import scene_names

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="*", default=None, help="embedded scenes (default: all)")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes or scene_names():
            rows.append(one_scene(name, Path(tmp)))
            print(json.dumps(rows[-1]), flush=True)
    write_json(RESULTS / "mirror.json", {"command": "python benchmarks/bench_mirror.py", "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())

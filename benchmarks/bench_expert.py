"""The expert's figures: success of the shipped expert and of the from-scratch baseline, and their ratio.

    python benchmarks/bench_expert.py --scratch runs/expert/008_pudding_box_synthetic/scratch-seed0 \
        [--scene 008_pudding_box_synthetic] [--target sawyer] [--episodes 50]

Both policies are evaluated as ``herd evaluate`` does (deterministic, from the
demonstration's initial state, on the hand). The baseline is a run of
``herd train-expert --curriculum scratch`` with the expert's settings and
iterations. Writes ``benchmarks/results/expert_<scene>.json`` and
``benchmarks/results/expert_<scene>_curriculum_vs_scratch.png``: the success
rate of each iteration's episodes against environment steps for both runs, and
the reverse curriculum's start frame.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from herd_robosuite.learning.expert import evaluate, expert_dir
from herd_robosuite.learning.logging_utils import read_csv
from herd_robosuite.models.space import TARGETS

RESULTS = Path(__file__).resolve().parent / "results"


def plot(expert_rows: list[dict], scratch_rows: list[dict], out: Path, scene: str) -> Path:
    """Both runs' ``progress.csv`` rows (``read_csv``) as one figure at ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, rows, colour in (("reverse curriculum", expert_rows, "tab:blue"),
                                ("from scratch", scratch_rows, "tab:red")):
        ax.plot([float(r["total_steps"]) for r in rows], [float(r["success_rate"]) for r in rows], color=colour,
                label=f"{label}: success of the iteration's episodes")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    frames = ax.twinx()
    frames.plot([float(r["total_steps"]) for r in expert_rows], [float(r["curriculum_index"]) for r in expert_rows],
                color="tab:blue", linestyle=":", label="reverse curriculum: start frame")
    frames.set_ylabel("start frame of the demonstration")
    lines = ax.get_legend_handles_labels()
    more = frames.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="center right", fontsize=8)
    ax.set_title(f"{scene}: NPG on the hand, reverse curriculum vs from scratch")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="008_pudding_box_synthetic")
    parser.add_argument("--target", default="sawyer", choices=TARGETS)
    parser.add_argument("--scratch", required=True, help="run folder of `herd train-expert --curriculum scratch`")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)

    scratch = Path(args.scratch)
    expert = evaluate(args.scene, target=args.target, episodes=args.episodes, workers=args.workers)
    baseline = evaluate(args.scene, str(scratch / "policy.safetensors"), target=args.target, episodes=args.episodes,
                        workers=args.workers)
    logs = {"expert": expert_dir(args.scene, args.target) / "progress.csv", "scratch": scratch / "progress.csv"}
    rows = {name: read_csv(path) for name, path in logs.items()}
    steps = {name: int(log[-1]["total_steps"]) for name, log in rows.items()}
    iterations = {name: len(log) for name, log in rows.items()}
    # None when the baseline never succeeded: the ratio is then unbounded (and not valid JSON as inf).
    ratio = expert["success"] / baseline["success"] if baseline["success"] > 0 else None
    out = {"scene": args.scene, "episodes": args.episodes,
           "expert_success": expert["success"], "scratch_success": baseline["success"],
           "curriculum_vs_scratch": ratio, "scratch_never_succeeded": baseline["success"] == 0,
           "iterations": iterations, "env_steps": steps,
           "best_iteration_success": {name: max(float(r["success_rate"]) for r in log) for name, log in rows.items()},
           "expert": expert, "scratch": baseline}
    out["plot"] = str(plot(rows["expert"], rows["scratch"], RESULTS / f"expert_{args.scene}_curriculum_vs_scratch.png",
                           args.scene))
    (RESULTS / f"expert_{args.scene}.json").write_text(json.dumps(out, indent=2, default=str) + "\n")
    print(json.dumps(out, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

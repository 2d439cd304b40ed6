"""The sensitivity table: a shipped expert's success on robots near the hand, without retraining.

    python benchmarks/bench_sensitivity.py --target sawyer [--levels 0.02,0.05,0.1] [--label after]

Each cell is ``herd evaluate --scene SCENE --robot herd --target T --alpha GROUP=LEVEL
--episodes 50 --json``: one group of parameters (``ParameterSpace.parameter_groups``) at
LEVEL and every other parameter at 0, plus a ``uniform`` row with every parameter at
LEVEL. HERD's evolution rests on a small step of the robot costing the policy a
little success; this table says how far along each direction the expert survives.

Results go to ``benchmarks/results/sensitivity/<scene>_<target>_<label>.json``, cell by
cell as they finish (a rerun skips the cells already there), and a Markdown table
beside it.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from herd_robosuite.expert import evaluate, shipped_expert
from herd_robosuite.learning.serialization import write_json
from herd_robosuite.models.space import TARGETS, load_space
from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE

RESULTS = Path(__file__).resolve().parent / "results" / "sensitivity"
UNIFORM = "uniform"


def cell_alpha(target: str, group: str, level: float) -> tuple:
    space = load_space(target)
    text = str(level) if group == UNIFORM else f"{group}={level}"
    return tuple(float(v) for v in space.parse_alpha(text))


def markdown(data: dict) -> str:
    levels = data["levels"]
    lines = [f"Success of the shipped expert ({data['scene']}, target {data['target']}, {data['label']}), "
             f"{data['episodes']} deterministic episodes from frame 0 per cell; one group at the level, the rest at 0.",
             "", "| group | " + " | ".join(f"{level:g}" for level in levels) + " |",
             "|---|" + "---|" * len(levels)]
    for group in data["groups"]:
        cells = []
        for level in levels:
            cell = data["cells"].get(f"{group}@{level:g}")
            cells.append("" if cell is None else f"{cell['success']:.2f} ({cell['length_mean']:.0f} steps)")
        lines.append(f"| {group} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="sawyer", choices=TARGETS)
    parser.add_argument("--scene", default=DEFAULT_SCENE)
    parser.add_argument("--policy", help="policy to evaluate (default: the scene's shipped expert for --target)")
    parser.add_argument("--levels", default="0.02,0.05,0.1", help="comma-separated levels (default 0.02,0.05,0.1)")
    parser.add_argument("--groups", help="comma-separated groups (default: every group, then uniform)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--label", default="current", help="names the result file (e.g. before, after)")
    args = parser.parse_args(argv)

    space = load_space(args.target)
    groups = args.groups.split(",") if args.groups else list(space.parameter_groups()) + [UNIFORM]
    levels = [float(v) for v in args.levels.split(",")]
    policy = args.policy or str(shipped_expert(args.scene, args.target))
    repo = Path(__file__).resolve().parents[1]
    if Path(policy).resolve().is_relative_to(repo):
        policy = str(Path(policy).resolve().relative_to(repo))  # the same file in any checkout
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{args.scene}_{args.target}_{args.label}.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    settings = dict(scene=args.scene, target=args.target, label=args.label, policy=policy, episodes=args.episodes)
    if data and any(data.get(k) != v for k, v in settings.items()):
        raise SystemExit(f"{path} was written with other settings; choose another --label")
    data.update(settings)
    data["levels"] = sorted(set(data.get("levels", [])) | set(levels))
    data["groups"] = list(dict.fromkeys(data.get("groups", []) + groups))
    data.setdefault("cells", {})
    for group in groups:
        for level in levels:
            key = f"{group}@{level:g}"
            if key in data["cells"]:
                continue
            start = time.perf_counter()
            result = evaluate(args.scene, policy, robot="herd", target=args.target,
                              alpha=cell_alpha(args.target, group, level), episodes=args.episodes,
                              workers=args.workers)
            alpha_text = f"{level:g}" if group == UNIFORM else f"{group}={level:g}"
            data["cells"][key] = {
                "group": group, "level": level, "success": result["success"], "length_mean": result["length_mean"],
                "return_mean": result["return_mean"], "seconds": round(time.perf_counter() - start, 1),
                "command": (f"herd evaluate --scene {args.scene} --robot herd --target {args.target} --alpha "
                            f"{alpha_text} --episodes {args.episodes} --json"
                            + ("" if args.policy is None else f" --policy {args.policy}")),
            }
            write_json(path, data, indent=1)
            path.with_suffix(".md").write_text(markdown(data))
            print(f"{key}: success {result['success']:.2f}, {result['length_mean']:.0f} steps", flush=True)
    print(markdown(data))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

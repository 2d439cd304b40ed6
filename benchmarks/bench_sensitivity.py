"""The sensitivity table: a shipped expert's success on robots near the hand, without retraining.

    python benchmarks/bench_sensitivity.py --target sawyer [--levels 0.02,0.05,0.1] [--label after]
    python benchmarks/bench_sensitivity.py --policy RUN/policy.safetensors --base 0.63 --levels 0.66 --label wall

Each cell is ``herd evaluate --scene SCENE --robot herd --target T --alpha GROUP=LEVEL
--episodes 50 --json``: one group of parameters (``ParameterSpace.parameter_groups``) at
LEVEL and every other parameter at 0, plus a ``uniform`` row with every parameter at
LEVEL. HERD's evolution rests on a small step of the robot costing the policy a
little success; this table says how far along each direction the expert survives.

With ``--base B`` the other parameters sit at B instead of 0, and a ``base`` row
measures the policy there: where an evolution stalls at alpha = B, the table of an
evolved policy says which group's next step it cannot take.

Results go to ``benchmarks/results/sensitivity/<scene>_<target>_<label>.json``, cell by
cell as they finish (a rerun skips the cells already there), and a Markdown table
beside it.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from herd_robosuite.learning.expert import evaluate, shipped_expert
from herd_robosuite.learning.serialization import write_json
from herd_robosuite.models.space import TARGETS, load_space
from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE

RESULTS = Path(__file__).resolve().parent / "results" / "sensitivity"
UNIFORM = "uniform"


BASE = "base"


def cell_alpha(target: str, group: str, level: float, base: float = 0.0) -> tuple:
    """One group at ``level`` and the other parameters at ``base``; ``uniform``: all at ``level``."""
    space = load_space(target)
    alpha = np.full(space.dim, float(base))
    if group == UNIFORM:
        alpha[:] = level
    elif group != BASE:
        alpha[space.parameter_groups()[group]] = level
    return tuple(float(v) for v in space.validate(alpha))


def markdown(data: dict) -> str:
    levels = data["levels"]
    lines = [f"Success of {data['policy']} ({data['scene']}, target {data['target']}, {data['label']}), "
             f"{data['episodes']} {'deterministic' if data.get('deterministic', True) else 'sampled'} episodes "
             f"from frame 0 per cell; one group at the level, "
             f"the rest at {data.get('base', 0.0):g}.",
             "", "| group | " + " | ".join(f"{level:g}" for level in levels) + " |",
             "|---|" + "---|" * len(levels)]
    base = data["cells"].get(f"{BASE}@{data.get('base', 0.0):g}")
    if base is not None:
        lines[1:1] = ["", f"At the base alone: {base['success']:.2f} ({base['length_mean']:.0f} steps)."]
    for group in (g for g in data["groups"] if g != BASE):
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
    parser.add_argument("--stochastic", action="store_true",
                        help="sample actions from the policy's Gaussian, as an evolution's training batches do")
    parser.add_argument("--base", type=float, default=0.0,
                        help="where the other parameters sit (default 0, the hand); a nonzero base adds a 'base' row")
    parser.add_argument("--label", default="current", help="names the result file (e.g. before, after)")
    args = parser.parse_args(argv)
    if not 0.0 <= args.base <= 1.0:
        parser.error(f"--base must lie in [0, 1], got {args.base:g}")

    space = load_space(args.target)
    groups = args.groups.split(",") if args.groups else list(space.parameter_groups()) + [UNIFORM]
    if args.base and BASE not in groups:
        groups = [BASE] + groups
    levels = [float(v) for v in args.levels.split(",")]
    policy = args.policy or str(shipped_expert(args.scene, args.target))
    repo = Path(__file__).resolve().parents[1]
    if Path(policy).resolve().is_relative_to(repo):
        policy = str(Path(policy).resolve().relative_to(repo))  # the same file in any checkout
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{args.scene}_{args.target}_{args.label}.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    settings = dict(scene=args.scene, target=args.target, label=args.label, policy=policy, episodes=args.episodes,
                    base=args.base, deterministic=not args.stochastic)
    if data and any(data.get(k, {"base": 0.0, "deterministic": True}.get(k)) != v for k, v in settings.items()):
        raise SystemExit(f"{path} was written with other settings; choose another --label")
    data.update(settings)
    data["levels"] = sorted(set(data.get("levels", [])) | set(levels))
    data["groups"] = list(dict.fromkeys(data.get("groups", []) + groups))
    data.setdefault("cells", {})
    for group in groups:
        for level in [args.base] if group == BASE else levels:
            key = f"{group}@{level:g}"
            if key in data["cells"]:
                continue
            start = time.perf_counter()
            alpha = cell_alpha(args.target, group, level, args.base)
            result = evaluate(args.scene, policy, robot="herd", target=args.target, alpha=alpha,
                              episodes=args.episodes, deterministic=not args.stochastic, workers=args.workers)
            if not args.base:
                alpha_text = f"{level:g}" if group == UNIFORM else f"{group}={level:g}"
            else:
                alpha_text = ",".join(f"{v:g}" for v in alpha)
            data["cells"][key] = {
                "group": group, "level": level, "success": result["success"], "length_mean": result["length_mean"],
                "return_mean": result["return_mean"], "seconds": round(time.perf_counter() - start, 1),
                "command": (f"herd evaluate --scene {args.scene} --robot herd --target {args.target} --alpha "
                            f"{alpha_text} --episodes {args.episodes} --json"
                            + (" --stochastic" if args.stochastic else "")
                            + ("" if args.policy is None else f" --policy {args.policy}")),
            }
            write_json(path, data, indent=1)
            path.with_suffix(".md").write_text(markdown(data))
            print(f"{key}: success {result['success']:.2f}, {result['length_mean']:.0f} steps", flush=True)
    print(markdown(data))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

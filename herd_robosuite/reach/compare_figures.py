"""Figures and tables of the reach comparisons, drawn from their committed results only.

Everything here reads ``<results>/<comparison>.json`` and ``curves/``, never a
run folder, so the pictures can be redrawn on any machine from what is
committed: learning curves against steps and against wall time (mean, and the
spread over seeds), the experience-copy bars (Fig. 3b), the fingertip-distance
traces of PPO and TD3 on the same goals (Fig. 4), the reward-constant sweep
as Fig. 7 draws it, and a markdown summary.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from herd_robosuite.reach.compare import COMPARISONS, SWEPT_CONSTANTS, read_curve, read_results


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path) -> Path:
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    _plt().close(fig)
    return out


def curve_rows(data: dict) -> dict[str, list[dict]]:
    """The comparison's curves (stages of experience copy left out): label -> its rows, one per seed."""
    groups: dict[str, list[dict]] = {}
    for row in data["rows"]:
        if not row.get("stage"):
            groups.setdefault(row["label"], []).append(row)
    return groups


def mean_std(values) -> tuple[float, float]:
    values = np.asarray([v for v in values if v is not None], dtype=float)
    if values.size == 0:
        return float("nan"), float("nan")
    return float(values.mean()), float(values.std(ddof=1)) if values.size > 1 else 0.0


def plot_curves(data: dict, curves_dir: Path, out: Path) -> Path:
    """Mean training return against steps (left) and wall time (right, log scale); shading: min to max over seeds."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for label, rows in curve_rows(data).items():
        curves = [read_curve(curves_dir / f"{row['name']}.csv") for row in rows]
        curves = [c for c in curves if len(c)]
        if not curves:
            continue
        for ax, column in zip(axes, (0, 1)):
            end = min(c[-1, column] for c in curves)
            start = max(c[0, column] for c in curves) if column == 1 else 0.0  # a log axis starts above 0
            grid = np.linspace(start, end, 100)
            ys = np.array([np.interp(grid, c[:, column], c[:, 2]) for c in curves])
            line, = ax.plot(grid if column == 1 else grid / 1e6, ys.mean(axis=0), label=f"{label} ({len(curves)})")
            if len(curves) > 1:
                ax.fill_between(grid if column == 1 else grid / 1e6, ys.min(axis=0), ys.max(axis=0),
                                color=line.get_color(), alpha=0.15)
    axes[0].set_xlabel("environment steps (millions)")
    axes[1].set_xlabel("wall time (s, log scale: the off-policy runs take 30-60x longer)")
    axes[1].set_xscale("log")
    for ax in axes:
        ax.set_ylabel("mean training episode return")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, title="label (seeds)", title_fontsize=8)
    budget = data["budget"]
    fig.suptitle(f"{data['comparison']}: {data['robot']}, {budget['steps']:,} steps per run", fontsize=10)
    return _save(fig, out)


def copy_bars(data: dict, out: Path) -> Path:
    """Fig. 3b: reward and tracking error on arcs, experience copy against direct training, PPO and TD3."""
    plt = _plt()
    groups = curve_rows(data)
    algos = [a for a in ("ppo", "td3") if f"{a} experience copy" in groups or f"{a} direct" in groups]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    width = 0.38
    for ax, key, title in zip(axes, ("reward", "mean_tracking_error_cm"), ("reward on arcs (higher is better)",
                                                                       "tracking error on arcs, cm (lower is better)")):
        for k, (kind, colour) in enumerate((("direct", "tab:gray"), ("experience copy", "tab:blue"))):
            stats = [mean_std(r[key] for r in groups.get(f"{a} {kind}", [])) for a in algos]
            ax.bar(np.arange(len(algos)) + (k - 0.5) * width, [s[0] for s in stats], width,
                   yerr=[s[1] for s in stats], color=colour, label=kind, capsize=3)
        ax.set_xticks(np.arange(len(algos)), [a.upper() for a in algos])
        ax.set_title(title, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, out)


def plot_traces(curves_dir: Path, out: Path, algos=("ppo", "td3")) -> Path | None:
    """Fig. 4: each algorithm's seed-0 policy on the same goals, the fingertip's distance at every step."""
    import csv

    traces = {}
    for algo in algos:
        path = curves_dir / f"{algo}_seed0_traces.csv"
        if path.is_file():
            with path.open() as handle:
                traces[algo] = list(csv.DictReader(handle))
    if not traces:
        return None
    plt = _plt()
    goals = sorted({int(r["goal"]) for rows in traces.values() for r in rows})
    fig, axes = plt.subplots(1, len(goals), figsize=(3.2 * len(goals), 3.2), sharey=True, squeeze=False)
    for ax, goal in zip(axes[0], goals):
        for algo, rows in traces.items():
            picked = [r for r in rows if int(r["goal"]) == goal]
            ax.plot([int(r["step"]) for r in picked], [float(r["target_distance_cm"]) for r in picked],
                    label=algo.upper())
        ax.set_title(f"goal {goal}", fontsize=9)
        ax.set_xlabel("control step")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("fingertip to target (cm)")
    axes[0][0].legend(fontsize=8)
    return _save(fig, out)


SWEEP_MEASURES = (("mean_target_error_cm", "target error (cm, lower is better)"),
                  ("mean_min_clearance_cm", "obstacle clearance (cm, higher is better)"))


def sweep_points(data: dict) -> dict[str, dict[float, list[dict]]]:
    """The one-at-a-time sweep: constant -> {its value: the rows, one per seed}, the optimal value included."""
    from herd_robosuite.tasks.reach.reward import RewardConfig

    paper = RewardConfig()
    points: dict[str, dict[float, list[dict]]] = {name: {} for name in SWEPT_CONSTANTS}
    for row in data["rows"]:
        changed = row.get("reward_constants") or {}
        for name in SWEPT_CONSTANTS:
            if not changed or set(changed) == {name}:  # the estimated setting changes several: not on a panel
                points[name].setdefault(float(changed.get(name, getattr(paper, name))), []).append(row)
    return points


def sweep_panels(data: dict, out: Path) -> Path:
    """Fig. 7: the paper's two measures against each swept constant (mean, seeds as dots), the optimal value dashed."""
    from herd_robosuite.tasks.reach.reward import RewardConfig

    plt = _plt()
    paper = RewardConfig()
    points = sweep_points(data)
    fig, axes = plt.subplots(len(SWEEP_MEASURES), len(points), figsize=(2.7 * len(points), 5.6), sharey="row",
                             squeeze=False)
    for column, (name, by_value) in enumerate(points.items()):
        values = sorted(by_value)
        for line, (key, what) in enumerate(SWEEP_MEASURES):
            ax = axes[line][column]
            seeds = {v: [row[key] for row in by_value[v]] for v in values}
            ax.plot(values, [np.mean(seeds[v]) for v in values], "o-", color="tab:blue")
            for v in values:
                ax.plot([v] * len(seeds[v]), seeds[v], ".", color="tab:blue", alpha=0.4)
            ax.axvline(getattr(paper, name), color="black", linestyle="--", linewidth=1)
            ax.set_xscale("log")
            ax.set_xticks(values, [f"{v:g}" for v in values])
            ax.minorticks_off()
            ax.grid(alpha=0.3)
            if column == 0:
                ax.set_ylabel(what, fontsize=8)
        axes[-1][column].set_xlabel(name)
    fig.suptitle(f"reward constants, one at a time (dashed: Table II's optimal): {data['robot']}, PPO, "
                 f"{data['budget']['steps']:,} steps per run", fontsize=10)
    return _save(fig, out)


def summary_table(data: dict) -> list[str]:
    """Markdown rows: per label, the seeds, Table I error, clearance and reward (mean ± std), steps/s and wall time."""
    lines = ["| label | seeds | Table I error (cm) | tracking error (cm) | clearance (cm) | reward | steps/s | wall (min) |",
             "|---|---|---|---|---|---|---|---|"]
    for label, rows in curve_rows(data).items():
        error, tracking, clearance, reward = (mean_std(r[k] for r in rows) for k in (
            "mean_target_error_cm", "mean_tracking_error_cm", "mean_min_clearance_cm", "reward"))
        rate, wall = mean_std(r["training_steps_per_s"] for r in rows), mean_std(r["wall_s"] for r in rows)
        lines.append(f"| {label} | {len(rows)} | {error[0]:.2f} ± {error[1]:.2f} | {tracking[0]:.2f} ± {tracking[1]:.2f}"
                     f" | {clearance[0]:.2f} ± {clearance[1]:.2f} | {reward[0]:.1f} ± {reward[1]:.1f} | {rate[0]:.0f}"
                     f" | {wall[0] / 60:.1f} |")
    return lines


def copy_ratios(data: dict) -> dict:
    """Experience copy over direct training on arcs, per algorithm: reward ratio and tracking-error ratio."""
    groups, ratios = curve_rows(data), {}
    for algo in ("ppo", "td3"):
        copy, direct = groups.get(f"{algo} experience copy"), groups.get(f"{algo} direct")
        if not copy or not direct:
            continue
        (rc, _), (rd, _) = mean_std(r["reward"] for r in copy), mean_std(r["reward"] for r in direct)
        (tc, _), (td, _) = (mean_std(r["mean_tracking_error_cm"] for r in g) for g in (copy, direct))
        # Rewards are negative (costs): copy's gain is how much less it pays.
        ratios[algo] = {"reward_gain": round((rc - rd) / abs(rd), 3) if rd else None,
                        "tracking_error_ratio": round(tc / td, 3) if td else None,
                        "seeds": min(len(copy), len(direct))}
    return ratios


def copy_ratio_table(data: dict) -> list[str]:
    """Markdown rows of :func:`copy_ratios`."""
    lines = ["| algorithm | seeds | reward gain | tracking error, copy / direct |", "|---|---|---|---|"]
    for algo, r in copy_ratios(data).items():
        gain = "n/a" if r["reward_gain"] is None else f"{r['reward_gain']:+.1%}"
        ratio = "n/a" if r["tracking_error_ratio"] is None else f"{r['tracking_error_ratio']:.3f}"
        lines.append(f"| {algo} | {r['seeds']} | {gain} | {ratio} |")
    return lines


def machine_text(machine: dict) -> str:
    """The machine a comparison ran on, in words (``cpus``: the cores its process could use)."""
    cores = machine["cpus"]
    return (f"machine: {cores} core{'s' if cores != 1 else ''} per process, {machine['processor']}, "
            f"Python {machine['python']}")


def report(results_dir: str | Path = "benchmarks/results/reach_compare") -> dict:
    """Draw every figure of the comparisons that have results, and write ``summary.md``; returns what was written."""
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise FileNotFoundError(f"no comparison results folder at {results_dir}: run `herd reach compare "
                                f"{'|'.join(COMPARISONS)}` first, or give its --results")
    written, lines = {}, ["# Reach comparisons", "",
                          "Generated by `herd reach compare report` from the JSON files beside it.", ""]
    speed = results_dir / "speed.json"
    if speed.is_file():
        d = json.loads(speed.read_text())
        lines += ["## Training speed", "", f"{d['robot']}, {d['steps']:,} steps per algorithm, one process.", "",
                  "| algorithm | training steps/s | hours per 1 M steps |", "|---|---|---|"]
        lines += [f"| {a} | {r['training_steps_per_s']:.0f} | {1e6 / r['training_steps_per_s'] / 3600:.2f} |"
                  for a, r in d["algorithms"].items()] + [""]
    for comparison in COMPARISONS:
        data = read_results(results_dir, comparison)
        if data is None or not data["rows"]:
            continue
        curves_dir = results_dir / "curves" / comparison
        budget = data["budget"]
        lines += [f"## {comparison}", "",
                  f"Robot {data['robot']}; {budget['steps']:,} steps per run; seeds {budget['seeds']} (on-policy), "
                  f"{budget['off_policy_seeds']} (off-policy); {machine_text(data['machine'])}.", "",
                  *summary_table(data), ""]
        if comparison == "sweep":  # training returns of different reward constants do not compare: no curves
            written["sweep_panels"] = str(sweep_panels(data, results_dir / "sweep_panels.png"))
            lines += ["![sweep](sweep_panels.png)", ""]
            continue
        written[f"{comparison}_curves"] = str(plot_curves(data, curves_dir, results_dir / f"{comparison}_curves.png"))
        lines += [f"![{comparison}]({comparison}_curves.png)", ""]
        if comparison == "copy":
            written["copy_bars"] = str(copy_bars(data, results_dir / "copy_bars.png"))
            lines += ["Experience copy against direct training on arcs:", "", *copy_ratio_table(data), "",
                      "![copy](copy_bars.png)", ""]
        if comparison == "algorithms":
            traces = plot_traces(curves_dir, results_dir / "traces.png")
            if traces:
                written["traces"] = str(traces)
                lines += ["![traces](traces.png)", ""]
    (results_dir / "summary.md").write_text("\n".join(lines))
    written["summary"] = str(results_dir / "summary.md")
    return written

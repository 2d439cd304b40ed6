"""Pictures of an evolution run: the path per parameter group, and the robots it visited."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_path(rows: list, space, out, title: str = "") -> Path:
    """Mean alpha of each parameter group against the round (the straight line moves all of them together)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    alphas = np.array([row["alpha"] for row in rows])
    rounds = np.array([row["round"] for row in rows])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for name, idx in space.parameter_groups().items():
        ax.plot(rounds, alphas[:, idx].mean(axis=1), label=name, lw=1.4)
    ax.plot(rounds, alphas.mean(axis=1), "k--", lw=1, label="mean of all")
    ax.set_xlabel("round")
    ax.set_ylabel("alpha (group mean)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("path per parameter group")
    steps = np.array([row["steps"] for row in rows])
    bx.plot(steps, np.linalg.norm(1.0 - alphas, axis=1), lw=1.4)
    failed = np.array([bool(row["failed_probe"]) for row in rows])
    bx.plot(steps[failed], np.linalg.norm(1.0 - alphas[failed], axis=1), "rx", label="probe failed: trained")
    bx.set_xlabel("simulation steps")
    bx.set_ylabel("|goal - alpha|")
    bx.legend(fontsize=8)
    bx.set_title("distance to the target robot")
    fig.suptitle(title)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def render_path(rows: list, target: str, out, count: int = 5, title: str = "") -> Path:
    """``count`` robots of the path, evenly spaced in rounds from first to last, close up on the hand."""
    from herd_robosuite.evolution.render import render_visited

    picks = sorted(set(np.linspace(0, len(rows) - 1, num=min(count, len(rows))).round().astype(int)))
    chosen = [rows[i] for i in picks]
    titles = [f"round {row['round']}\n|1-α| = {np.linalg.norm(1 - np.asarray(row['alpha'])):.2f}" for row in chosen]
    return Path(render_visited(target, [row["alpha"] for row in chosen], titles, str(out), title))


def plot_progress(csv_path, out, title: str = "") -> Path:
    """Batch success and the distance to the target robot against simulation steps (the run's learning curve)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from herd_robosuite.learning.logging_utils import read_csv

    rows = read_csv(csv_path)
    steps = np.array([float(r["steps_total"]) for r in rows])
    success = np.array([float(r["success_rate"]) for r in rows])
    distance = np.array([float(r["distance"]) for r in rows])
    trained = np.array([r["kind"] in ("train", "goal") or r["kl"] != "" for r in rows])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(steps, success, color="tab:green", lw=1, label="batch success")
    ax.plot(steps[trained], success[trained], ".", color="tab:red", ms=3, label="batch trained on (below q)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("simulation steps (everything counted)")
    ax.set_ylabel("success rate")
    bx = ax.twinx()
    bx.plot(steps, distance, color="tab:blue", lw=1.2, label="|goal - alpha|")
    bx.set_ylabel("|goal - alpha|", color="tab:blue")
    handles = ax.get_legend_handles_labels()
    more = bx.get_legend_handles_labels()
    ax.legend(handles[0] + more[0], handles[1] + more[1], loc="center right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_runs(paths: dict, out, title: str = "", ends: dict | None = None) -> Path:
    """Mean alpha against simulation steps for several runs, one line each: how far each got for what it paid.

    :param paths: label -> a run's ``path.csv`` (one row per round, written when the round starts: its
        steps, then alpha's D values).
    :param ends: label -> (steps, mean alpha) where the run stands now, drawn dotted from its last round,
        so a run that stalled shows the steps it spent without moving.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from herd_robosuite.evolution.path_file import PATH_COLUMNS
    from herd_robosuite.learning.logging_utils import read_csv

    fig, ax = plt.subplots(figsize=(9, 4.5))
    for label, csv_path in paths.items():
        rows = read_csv(csv_path)
        names = [name for name in rows[0] if name not in PATH_COLUMNS]
        steps = np.array([float(r["steps"]) for r in rows])
        alpha = np.array([[float(r[name]) for name in names] for r in rows]).mean(axis=1)
        line, = ax.plot(steps, alpha, lw=1.4, label=label)
        if ends and label in ends:
            end_steps, end_alpha = ends[label]
            ax.plot([steps[-1], end_steps], [alpha[-1], end_alpha], ":", color=line.get_color(), lw=1.4)
            ax.plot([end_steps], [end_alpha], "x", color=line.get_color())
    ax.set_xlabel("simulation steps (everything counted)")
    ax.set_ylabel("alpha (mean of the D parameters)")
    ax.set_ylim(-0.02, 1.02)
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.legend(fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out

"""Training logs: a CSV row and TensorBoard scalars per iteration, and the learning-curve PNG.

The CSV is the record a resumed run continues: on resume, rows of iterations
the checkpoint does not contain are dropped, so the log and the weights never
disagree.
"""
from __future__ import annotations

import csv
import math
import os
from pathlib import Path


class CsvLog:
    """Append-only CSV of one dict per iteration; the columns are fixed by the first row."""

    def __init__(self, path: str | os.PathLike, keep_iterations_below: int | None = None):
        self.path = Path(path)
        self.fields: list[str] | None = None
        if self.path.exists():
            with open(self.path, newline="") as handle:
                reader = csv.DictReader(handle)
                rows = list(reader)
                self.fields = reader.fieldnames
            if keep_iterations_below is not None:
                rows = [r for r in rows if int(r["iteration"]) < keep_iterations_below]
                tmp = self.path.with_suffix(".csv.tmp")
                with open(tmp, "w", newline="") as handle:
                    writer = csv.DictWriter(handle, fieldnames=self.fields or [])
                    if self.fields:
                        writer.writeheader()
                        writer.writerows(rows)
                os.replace(tmp, self.path)

    def write(self, row: dict) -> None:
        new = self.fields is None
        if new:
            self.fields = list(row)
        with open(self.path, "a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=self.fields, extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow(row)
            handle.flush()


class ScalarLog:
    """TensorBoard scalars of one dict per iteration under ``prefix/``: its finite numbers (flags as 0/1), flushed each time.

    ``purge_step`` is the first iteration a resumed run writes again: TensorBoard
    drops the events a killed run logged past its checkpoint.
    """

    def __init__(self, log_dir: str | os.PathLike, prefix: str, purge_step: int = 0):
        from torch.utils.tensorboard import SummaryWriter

        self.prefix = prefix
        self.writer = SummaryWriter(str(log_dir), purge_step=purge_step or None)

    def write(self, row: dict, step: int, skip: tuple[str, ...] = ("iteration",)) -> None:
        for key, value in row.items():
            if key not in skip and isinstance(value, (int, float)) and math.isfinite(value):
                self.writer.add_scalar(f"{self.prefix}/{key}", value, step)
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def read_csv(path: str | os.PathLike) -> list[dict]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def plot_learning_curve(csv_path: str | os.PathLike, png_path: str | os.PathLike, title: str | None = None) -> Path:
    """Return (and success rate, and the curriculum's start index when present) per iteration, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_csv(csv_path)
    if not rows:
        raise ValueError(f"{csv_path} has no iterations to plot")

    def column(name):
        values = [float(r[name]) if r.get(name) not in (None, "") else math.nan for r in rows]
        return values if any(not math.isnan(v) for v in values) else None

    iterations = [int(r["iteration"]) for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.plot(iterations, column("return_mean"), color="tab:blue", label="mean return")
    ax.set_xlabel("NPG iteration")
    ax.set_ylabel("episode return", color="tab:blue")
    handles, labels = ax.get_legend_handles_labels()
    success = column("success_rate")
    if success is not None:
        ax2 = ax.twinx()
        ax2.plot(iterations, success, color="tab:green", label="success rate")
        start = column("curriculum_progress")
        if start is not None:
            ax2.plot(iterations, start, color="tab:orange", linestyle="--", label="curriculum progress")
        ax2.set_ylim(-0.02, 1.02)
        ax2.set_ylabel("rate")
        h2, l2 = ax2.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
    ax.legend(handles, labels, loc="lower right")
    ax.set_title(title or Path(csv_path).parent.name)
    fig.tight_layout()
    png_path = Path(png_path)
    tmp = png_path.with_name(f".{png_path.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, png_path)
    return png_path

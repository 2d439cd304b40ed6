"""The ``path.csv`` of an evolution run: the robots (α) it passed, one row per round.

Its own module because both the run that writes it and the figures that read it
need its columns, and neither should import the other for that.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

PATH_COLUMNS = ("round", "success", "steps", "wall_s", "failed_probe", "step")  # then one column per parameter


def write_path(path: Path, rows: list, names: list[str], step: float) -> None:
    """The alpha path, one row per round (alpha, the success that passed it, the steps spent so far, the
    step taken from it: ``step`` for rounds of a checkpoint that predates the column, empty at the goal); atomic."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(list(PATH_COLUMNS) + list(names))
        for row in rows:
            taken = row.get("step", step if row["alpha"] != [1.0] * len(names) else None)
            writer.writerow([row["round"], row["success"], row["steps"], round(row["wall_s"], 2),
                             int(row["failed_probe"]), "" if taken is None else f"{taken:.6g}"]
                            + [f"{a:.6f}" for a in row["alpha"]])
    os.replace(tmp, path)

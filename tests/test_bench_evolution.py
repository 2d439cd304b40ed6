"""The evolution table's bookkeeping: which batches the path's success counts, and where each row's run lives."""
import csv
import importlib.util
import json
from pathlib import Path

import pytest

from herd_robosuite.learning.evolve import PROGRESS_FIELDS

_SPEC = importlib.util.spec_from_file_location(
    "bench_evolution", Path(__file__).resolve().parents[1] / "benchmarks" / "bench_evolution.py")
bench_evolution = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench_evolution)


def _write_progress(folder: Path, rows: list[dict]) -> None:
    with open(folder / "progress.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS)
        writer.writeheader()
        for row in rows:
            writer.writerow({field: row.get(field, "") for field in PROGRESS_FIELDS})


def test_path_success_averages_the_path_batches_only(tmp_path):
    _write_progress(tmp_path, [
        {"kind": "probe", "phase": "path", "success_rate": 0.25},
        {"kind": "train", "phase": "path", "success_rate": 0.75},
        {"kind": "train+jacobian", "phase": "path", "success_rate": 0.5},
        {"kind": "goal", "phase": "goal", "success_rate": 0.0},
        {"kind": "goal", "phase": "goal", "evaluation": 1.0, "success_rate": 1.0},
    ])
    mean, count = bench_evolution.path_success(tmp_path)
    assert count == 3 and mean == pytest.approx(0.5)


def test_a_run_without_a_path_has_no_path_success(tmp_path):
    assert bench_evolution.path_success(tmp_path) is None  # no progress.csv yet
    _write_progress(tmp_path, [{"kind": "goal", "phase": "goal", "success_rate": 0.25}])
    assert bench_evolution.path_success(tmp_path) is None  # finetune and scratch start at the goal


def test_every_committed_row_names_its_committed_run_folder():
    rows = json.loads((bench_evolution.RESULTS / "evolution.json").read_text())
    assert rows, "evolution.json holds no rows"
    for row in rows:
        folder = bench_evolution.row_folder(row)
        assert (folder / "evolution.safetensors").exists(), f"row {row['command']!r}: no run in {folder}"

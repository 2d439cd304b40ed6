"""The evolution table's bookkeeping: which batches the path's success counts, and where each row's run lives."""
import csv
import importlib.util
import json
from pathlib import Path

import pytest

from herd_robosuite.evolution.evolve import PROGRESS_FIELDS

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


def test_every_committed_run_folder_is_named_by_its_own_settings():
    """A checkpoint's settings name its folder, so the bench resumes each cell where it was left."""
    from herd_robosuite.evolution.evolve import EvolveConfig
    from herd_robosuite.learning.serialization import read_tensors

    checkpoints = sorted(bench_evolution.RUNS.glob("*/evolution.safetensors"))
    assert checkpoints, "no committed runs"
    for checkpoint in checkpoints:
        meta = read_tensors(checkpoint, kind="evolution-checkpoint")[1]
        settings = {**EvolveConfig.PREDATES, **meta["config"], "morph_versions": meta["state"].get("morph_versions"),
                    "min_steps": meta["state"].get("min_steps"),
                    "jacobian_designs": meta["state"].get("jacobian_designs")}
        assert bench_evolution.row_folder(settings) == checkpoint.parent  # a row holds the same settings


def test_a_sample_range_other_than_the_default_names_the_folder():
    name = lambda method, r: bench_evolution.cell_name("sawyer", method, None, "fast", 0, "linf",  # noqa: E731
                                                      held=True, gate_robots="alpha", sample_range=r)
    assert name("linear", 0.1) == "sawyer-linear-fast-linf-on-alpha-held-seed0"
    assert name("linear", 0.03) == "sawyer-linear-fast-linf-on-alpha-held-r0.03-seed0"
    assert name("finetune", 0.03) == "sawyer-finetune-fast-linf-held-seed0"  # starts at the goal: no range


def test_the_path_figure_draws_each_cells_latest_folder_once():
    runs = bench_evolution.path_runs()
    drawn = {folder.name for by_label in runs.values() for folder in by_label.values()}
    for folder in bench_evolution.RUNS.iterdir():
        if (folder / bench_evolution.CONTINUED).exists():
            continues = json.loads((folder / bench_evolution.CONTINUED).read_text())["continues"]
            assert continues not in drawn  # its rounds are the first rounds of ``folder``
    assert "sawyer-linear-default-l2-on-alpha-held-r0.03-seed0" not in drawn  # continued under 1,200,000
    assert "sawyer-finetune-fast-linf-seed0" not in drawn  # starts at the goal: no path to draw
    assert "sawyer-linear-fast-linf-on-alpha-held-r0.03-seed0" in drawn


def test_a_run_without_the_restore_is_continued_only_where_the_restore_would_not_have_acted(tmp_path):
    _write_progress(tmp_path, [
        {"kind": "probe", "phase": "path", "round": 0, "success_rate": 0.25, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 0, "success_rate": 0.0, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 0, "success_rate": 0.0, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 0, "success_rate": 0.75},
        # a new robot the policy never succeeded on: nothing better to put back
        {"kind": "probe", "phase": "path", "round": 1, "success_rate": 0.0, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 1, "success_rate": 0.0, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 1, "success_rate": 0.0, "train_success": 0.0},
        {"kind": "train", "phase": "path", "round": 1, "success_rate": 0.0, "train_success": 0.08},
    ])
    assert bench_evolution.would_have_restored(tmp_path, patience=2)
    assert not bench_evolution.would_have_restored(tmp_path, patience=3)


def test_the_restore_names_the_folders_of_the_path_methods():
    name = lambda method, patience: bench_evolution.cell_name("sawyer", method, None, "default", 0, "l2",  # noqa: E731
                                                             held=True, gate_robots="alpha", sample_range=0.03,
                                                             collapse_patience=patience)
    assert name("linear", 0) == "sawyer-linear-default-l2-on-alpha-held-r0.03-seed0"
    assert name("linear", 3) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-seed0"
    assert name("finetune", 3) == "sawyer-finetune-default-l2-held-seed0"  # starts at the goal: it never acts


def test_the_robots_version_names_the_folders_after_the_first():
    name = lambda version: bench_evolution.cell_name("sawyer", "linear", None, "default", 0, "l2",  # noqa: E731
                                                     held=True, gate_robots="alpha", sample_range=0.03,
                                                     collapse_patience=3, max_steps=2_400_000, morph_version=version)
    assert name(1) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-cap2400k-seed0"
    assert name(2) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-cap2400k-seed0"
    assert name(3) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-noair-cap2400k-seed0"
    assert name(4) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-noair-softlim-cap2400k-seed0"


def test_the_exploration_scale_names_the_folders_of_carried_policies():
    name = lambda method, scale: bench_evolution.cell_name("sawyer", method, None, "default", 0, "l2",  # noqa: E731
                                                           held=method != "scratch", gate_robots="alpha", sample_range=0.03,
                                                           collapse_patience=3, morph_version=2, exploration_scale=scale)
    assert name("linear", 1.0) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-seed0"
    assert name("linear", 0.5) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-std0.5-seed0"
    assert name("finetune", 0.5) == "sawyer-finetune-default-l2-held-fade-std0.5-seed0"
    assert name("scratch", 0.5) == "sawyer-scratch-default-l2-fade-seed0"  # a fresh policy: nothing carried


def test_a_mean_action_jacobian_names_the_folders_of_deps_under_the_sampled_gate():
    name = lambda gate, actions: bench_evolution.cell_name("sawyer", "deps", "on-failure", "default", 0, "l2",  # noqa: E731
                                                           gate=gate, held=True, gate_robots="alpha", sample_range=0.03,
                                                           collapse_patience=3, morph_version=2, exploration_scale=0.5,
                                                           max_steps=1_200_000, jacobian_actions=actions)
    stem = "sawyer-deps-on-failure-{}default-l2-{}on-alpha-held-r0.03-restore3-fade-std0.5-cap1200k-seed0"
    assert name("sampled", "sampled") == stem.format("", "")
    assert name("sampled", "mean") == stem.format("jac-mean-", "")
    assert name("mean", "mean") == stem.format("", "gate-mean-")  # the mean gate's Jacobian is the mean action's
    row = {"method": "deps", "gate": "mean"}  # a row from before the setting took the gate's actions
    assert bench_evolution._jacobian_actions(row) == "mean"
    assert bench_evolution._jacobian_actions({"method": "linear", "gate": "mean"}) is None


def test_a_coordinate_jacobian_names_the_folders_of_deps_and_the_table_says_from_which_round():
    name = lambda method, design: bench_evolution.cell_name("sawyer", method, "on-failure" if method == "deps" else None,  # noqa: E731
                                                            "default", 0, "l2", held=True, gate_robots="alpha",
                                                            sample_range=0.03, collapse_patience=3, morph_version=2,
                                                            exploration_scale=0.5, jacobian_actions="mean",
                                                            min_step=0.00375, jacobian_design=design)
    assert name("deps", "coordinate") == \
        "sawyer-deps-on-failure-jac-mean-jac-coord-default-l2-on-alpha-held-r0.03-restore3-fade-std0.5-minstep0.00375-seed0"
    assert name("deps", "random") == name("deps", "coordinate").replace("jac-coord-", "")
    assert "jac-coord" not in name("linear", "coordinate")  # no Jacobian
    row = {"method": "deps", "jacobian_designs": [["random", 0], ["coordinate", 175]]}
    assert bench_evolution._jacobian_designs(row)[-1] == ["coordinate", 175]
    assert bench_evolution._jacobian_designs({"method": "deps"}) == [["random", 0]]  # rows before the setting


def test_a_continuation_under_another_exploration_scale_finds_the_named_runs_and_says_when_it_changed():
    assert bench_evolution.named_exploration_scale("sawyer-deps-on-failure-default-l2-fade-std0.5-cap1200k-seed0") == 0.5
    assert bench_evolution.named_exploration_scale("sawyer-linear-default-l2-on-alpha-held-seed0") == 1.0
    row = {"method": "deps", "exploration_scale": 0.25, "exploration_scales": [[0.5, 0], [0.25, 192]]}
    assert bench_evolution._std_cell(row) == "0.5, 0.25 from round 192"
    assert bench_evolution._std_cell({"method": "linear", "exploration_scale": 0.5}) == "0.5"  # rows before
    assert bench_evolution._std_cell({"method": "scratch"}) == "n/a"


def test_steps_within_a_distance_are_those_spent_to_the_first_robot_that_close():
    path = [{"alpha": [0.0, 0.0], "steps": 10}, {"alpha": [0.5, 0.5], "steps": 30}, {"alpha": [0.8, 0.8], "steps": 70}]
    assert bench_evolution.steps_within(path, 0.5 ** 0.5) == 30  # |(0.5, 0.5)| to the goal, exactly
    assert bench_evolution.steps_within(path, 2.0) == 10
    assert bench_evolution.steps_within(path, 0.2) is None  # the run never came that close


def test_a_deps_run_and_its_linear_twin_differ_in_the_path_search_only():
    from herd_robosuite.evolution.evolve import config_from_preset

    def key(method="deps", versions=((2, 0),), **overrides):
        settings = dict(jacobian="on-failure", jacobian_actions="mean") if method == "deps" else {}
        config = config_from_preset("default", method=method, **{"exploration_scale": 0.5, **settings, **overrides})
        return bench_evolution.linear_twin_key(config.summary(), [list(v) for v in versions])

    assert key() == key("linear") == key(jacobian="every-round", jacobian_actions="sampled")
    assert key() != key("linear", exploration_scale=1.0)
    assert key() != key("linear", collapse_patience=0)  # the restore changes the path once it acts
    assert key() != key("linear", versions=((1, 0), (2, 138)))  # robots changed along the way
    assert key() != key("linear", seed=1)
    started = lambda min_step: bench_evolution.linear_twin_key(  # noqa: E731
        config_from_preset("default").summary(), [[2, 0]], min_step)
    assert started(None) != started(0.005)  # the step control changes the path from the first round


def test_the_step_control_names_the_folders_of_the_path_methods():
    name = lambda method, min_step: bench_evolution.cell_name("sawyer", method, None, "default", 0, "l2",  # noqa: E731
                                                              held=True, gate_robots="alpha", sample_range=0.03,
                                                              collapse_patience=3, morph_version=2, min_step=min_step)
    assert name("linear", None) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-seed0"
    assert name("linear", 0.00375) == "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-minstep0.00375-seed0"
    assert name("finetune", 0.00375) == "sawyer-finetune-default-l2-held-fade-seed0"  # no path: no steps
    assert bench_evolution._step_cell({"method": "deps", "min_steps": [[None, 0], [0.00375, 168]]}) == \
        "fixed, min 0.00375 from round 168"
    assert bench_evolution._step_cell({"method": "linear"}) == "fixed"  # rows before the control


def _checkpoint(folder: Path, phase: str) -> None:
    import torch

    from herd_robosuite.learning.serialization import write_tensors

    folder.mkdir(parents=True)
    write_tensors(folder / "evolution.safetensors", {"w": torch.zeros(1)},
                  {"kind": "evolution-checkpoint", "state": {"phase": phase}})


def test_a_run_under_the_step_control_goes_on_from_where_a_fixed_step_run_stands_only_when_named(tmp_path, monkeypatch):
    monkeypatch.setattr(bench_evolution, "RUNS", tmp_path)
    fixed, controlled = "sawyer-linear-default-l2-seed0", "sawyer-linear-default-l2-minstep0.005-seed0"
    _checkpoint(tmp_path / "sawyer-linear-default-l2-cap2400k-seed0", "path")  # stopped, not capped
    _checkpoint(tmp_path / "sawyer-linear-default-l2-minstep0.005-cap1200k-seed0", "path")
    target = tmp_path / "sawyer-linear-default-l2-minstep0.005-cap3600k-seed0"
    bench_evolution.continue_capped(target, controlled, 3_600_000, [(fixed, None)])
    assert not target.exists()  # nothing capped to continue, and none named
    with pytest.raises(SystemExit, match="nothing to continue"):  # its own cell's stopped run resumes itself
        bench_evolution.continue_capped(target, controlled, 3_600_000, [(fixed, None)],
                                        source="sawyer-linear-default-l2-minstep0.005-cap1200k-seed0")
    bench_evolution.continue_capped(target, controlled, 3_600_000, [(fixed, None)],
                                    source="sawyer-linear-default-l2-cap2400k-seed0")
    assert (target / "evolution.safetensors").exists()
    assert json.loads((target / bench_evolution.CONTINUED).read_text())["continues"] == \
        "sawyer-linear-default-l2-cap2400k-seed0"


def test_a_cell_stands_for_its_cheapest_success_else_its_longest_run_on_the_newest_robots():
    row = lambda steps, success, version=3, method="deps", seed=0: {  # noqa: E731
        "target": "sawyer", "method": method, "seed": seed, "steps": steps, "success_target": success,
        "morph_versions": [[version, 0]]}
    old_and_long, newer, newest = row(2_000_000, 0.0, version=1), row(600_000, 0.0, version=2), row(900_000, 0.0)
    rows = [old_and_long, newer, newest, row(5_000_000, 0.0, seed=1), row(100, 1.0, method="linear")]
    assert bench_evolution.cell_row(rows, "sawyer", "deps") is newest
    assert bench_evolution.cell_row(rows + [row(700_000, 0.0)], "sawyer", "deps") is newest
    cheap, dear = row(1_500_000, 0.9, version=2), row(1_800_000, 1.0)
    assert bench_evolution.cell_row(rows + [dear, cheap], "sawyer", "deps") is cheap
    assert bench_evolution.cell_row(rows, "jaco", "deps") is None


def test_the_committed_table_lists_all_eight_cells():
    table = (bench_evolution.RESULTS / "evolution.md").read_text()
    section = table.split("## The eight cells, seed 0", 1)[1].split("## Finished runs", 1)[0]
    cells = {tuple(line.split(" | ")[:2]) for line in section.splitlines() if line.startswith("| sawyer") or line.startswith("| jaco")}
    assert cells == {(f"| {t}", m) for t in bench_evolution.TARGETS for m in bench_evolution.METHODS}


def test_each_row_on_the_newest_robots_is_reproduced_by_its_bench_command():
    """A row's ``bench`` field, parsed again, gives its ``herd evolve`` command and its run folder (rows of
    older scripts spelled their commands otherwise)."""
    import shlex

    from herd_robosuite.models.morph import MORPH_VERSION

    rows = json.loads((bench_evolution.RESULTS / "evolution.json").read_text())
    newest = max(map(bench_evolution._morph_version, rows))
    assert newest in (MORPH_VERSION, MORPH_VERSION - 1)  # today's robots, or the last before them
    rows = [r for r in rows if bench_evolution._morph_version(r) == newest]
    for row in rows:
        args = bench_evolution.build_parser().parse_args(shlex.split(row["bench"])[2:])
        cell = next(c for c in map(bench_evolution.parse_cell, args.cell) if c[:2] == (row["target"], row["method"]))
        config = bench_evolution.cell_config(args, *cell, row["seed"])
        assert bench_evolution.row_command(args, config, row["continues"]) == row["command"]
        assert (bench_evolution.run_folder_name(config, args.max_steps, morph_version=newest)
                == bench_evolution.row_folder(row).name)
        assert bench_evolution.same_cell(row, dict(row, steps=1, wall_s=1.0))  # results differ, settings do not
        assert not bench_evolution.same_cell(row, dict(row, min_steps=[[0.001, 0]]))

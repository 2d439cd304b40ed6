"""The reach comparisons: their plans, and a real (tiny) comparison that resumes and draws its figures."""
import json

import pytest

from herd_robosuite.reach.compare import Budget, plan, read_results, run_comparison
from herd_robosuite.reach.compare_figures import copy_ratios, report
from herd_robosuite.reach.evaluation import mean_return
from herd_robosuite.reach.policy_io import ReachPolicy, read_policy_file
from herd_robosuite.tasks.reach.reward import ESTIMATED_CONSTANTS, RewardConfig

TINY = Budget(steps=2048, seeds=(0,), off_policy_seeds=(0,), learning_starts=500)


def test_algorithms_plan_runs_seed_zero_of_every_algorithm_first():
    runs = plan("algorithms", Budget(seeds=(0, 1, 2), off_policy_seeds=(0,)))
    names = [r.name for r in runs]
    assert len(names) == len(set(names))
    assert {r.algo for r in runs[:6]} == {"ppo", "td3", "sac", "ddpg", "a2c", "trpo"}
    assert all(r.seed == 0 for r in runs[:6])
    assert sorted(r.seed for r in runs if r.algo == "ppo") == [0, 1, 2]
    assert [r.seed for r in runs if r.algo == "td3"] == [0]
    assert all(r.task == "stationary" and r.steps == 1_000_000 for r in runs)
    assert {r.name for r in runs if r.traces} == {f"{a}_seed0" for a in ("ppo", "td3", "sac", "ddpg", "a2c", "trpo")}


def test_copy_plan_continues_sub_task_one_on_arcs_and_trains_the_direct_run_alone():
    runs = {r.name: r for r in plan("copy", Budget(steps=10_000, seeds=(0,), off_policy_seeds=(0,)))}
    for algo in ("ppo", "td3"):
        copy, direct = runs[f"{algo}_seed0_arc_copy"], runs[f"{algo}_seed0_arc_direct"]
        stationary = runs[copy.continues]
        plane = runs[stationary.continues]
        assert (plane.task, stationary.task, copy.task, direct.task) == ("plane", "stationary", "arc", "arc")
        assert plane.stage and stationary.stage and not copy.stage and not direct.stage
        assert plane.continues is None and direct.continues is None
        assert copy.steps == direct.steps == 10_000 and plane.steps == stationary.steps == 5_000


def test_observation_plan_is_the_three_variants_of_ppo():
    runs = plan("observation", Budget(seeds=(0, 1), off_policy_seeds=(0,)))
    assert len(runs) == 6 and {r.algo for r in runs} == {"ppo"}
    assert [r.observation for r in runs[:3]] == [{}, {"distances": False}, {"cos_sin": False}]
    assert not any(r.traces for r in runs)


def test_sweep_plan_is_both_columns_of_table_two_then_each_constant_at_half_and_twice():
    runs = plan("sweep", Budget(seeds=(0, 1), off_policy_seeds=(0,)))
    assert len(runs) == 24 and {r.algo for r in runs} == {"ppo"} and [r.seed for r in runs[:12]] == [0] * 12
    assert runs[0].reward == {} and runs[1].reward == ESTIMATED_CONSTANTS
    singles = [r.reward for r in runs[2:12]]
    assert all(len(changed) == 1 for changed in singles)
    optimal = RewardConfig()
    for name in ("c1", "c2", "c3", "delta", "p"):
        assert sorted(c[name] for c in singles if name in c) == [getattr(optimal, name) / 2, getattr(optimal, name) * 2]
    for run in runs:
        RewardConfig(**run.reward)  # every setting is a valid reward


def test_a_budget_below_a_run_or_without_seeds_is_refused():
    with pytest.raises(ValueError, match="at least 1000"):
        Budget(steps=10)
    with pytest.raises(ValueError, match="seed"):
        Budget(seeds=())


def test_a_comparison_trains_measures_resumes_and_draws(tmp_path):
    runs, results = tmp_path / "runs", tmp_path / "results"
    data = run_comparison("observation", "arm5", TINY, runs_dir=runs, results_dir=results, only="obs1",
                          progress=False)
    (row,) = data["rows"]
    assert row["name"] == "ppo_seed0_obs1" and row["observation"] == {"distances": False}
    assert row["steps"] >= 2048 and row["wall_s"] > 0 and row["training_steps_per_s"] > 0
    assert 0 < row["mean_target_error_cm"] < 200 and row["reward"] < 0
    assert (results / "curves" / "observation" / "ppo_seed0_obs1.csv").is_file()
    meta, _ = read_policy_file(runs / "observation" / "ppo_seed0_obs1" / "policy.safetensors")
    assert meta["env"]["observation"]["distances"] is False

    policy = runs / "observation" / "ppo_seed0_obs1" / "policy.safetensors"
    trained_at = policy.stat().st_mtime_ns
    again = run_comparison("observation", "arm5", TINY, runs_dir=runs, results_dir=results, only="obs1",
                           progress=False)
    assert again["rows"] == data["rows"] and policy.stat().st_mtime_ns == trained_at  # nothing retrained
    assert read_results(results, "observation")["budget"] == TINY.as_dict()

    with pytest.raises(ValueError, match="do not compare"):
        run_comparison("observation", "arm5", Budget(steps=4096, seeds=(0,), off_policy_seeds=(0,)),
                       runs_dir=runs, results_dir=results, progress=False)

    written = report(results)
    assert (results / "observation_curves.png").stat().st_size > 1000
    summary = (results / "summary.md").read_text()
    assert "without d_T, d_O" in summary and f"{row['mean_target_error_cm']:.2f}" in summary
    assert set(written) == {"observation_curves", "summary"}


def test_a_damaged_results_file_is_reported_not_half_read(tmp_path):
    (tmp_path / "copy.json").write_text('{"rows": [')
    with pytest.raises(ValueError, match="not a comparison results file"):
        read_results(tmp_path, "copy")
    (tmp_path / "copy.json").write_text(json.dumps({"rows": []}))
    with pytest.raises(ValueError, match="no rows and budget"):
        read_results(tmp_path, "copy")


def test_experience_copy_continues_a_stage_kept_with_the_results_on_another_machine(tmp_path):
    results = tmp_path / "results"
    with pytest.raises(FileNotFoundError, match="ppo_seed0_plane"):
        run_comparison("copy", "arm5", TINY, runs_dir=tmp_path / "runs", results_dir=results,
                       only="ppo_seed0_stationary", progress=False)
    run_comparison("copy", "arm5", TINY, runs_dir=tmp_path / "runs", results_dir=results, only="ppo_seed0_plane",
                   progress=False)
    assert (results / "curves" / "copy" / "ppo_seed0_plane.safetensors").is_file()
    data = run_comparison("copy", "arm5", TINY, runs_dir=tmp_path / "elsewhere", results_dir=results,
                          only="ppo_seed0_stationary", progress=False)  # the plane run's folder is not there
    assert [r["name"] for r in data["rows"]] == ["ppo_seed0_plane", "ppo_seed0_stationary"]


def test_experience_copy_continues_the_stage_policies(tmp_path):
    runs, results = tmp_path / "runs", tmp_path / "results"
    data = run_comparison("copy", "arm5", TINY, runs_dir=runs, results_dir=results, only="ppo", progress=False)
    assert [r["name"] for r in data["rows"]] == ["ppo_seed0_plane", "ppo_seed0_stationary", "ppo_seed0_arc_copy",
                                                 "ppo_seed0_arc_direct"]
    meta, _ = read_policy_file(runs / "copy" / "ppo_seed0_arc_copy" / "policy.safetensors")
    assert [stage["task"] for stage in meta["lineage"]] == ["plane", "stationary"]
    ratios = copy_ratios(data)
    assert set(ratios) == {"ppo"} and ratios["ppo"]["seeds"] == 1
    assert "copy_bars" in report(results)
    summary = (results / "summary.md").read_text()
    assert f"| ppo | 1 | {ratios['ppo']['reward_gain']:+.1%} |" in summary and "per process" in summary


def test_a_sweep_run_trains_on_its_constants_and_is_scored_on_the_optimal_ones(tmp_path):
    runs, results = tmp_path / "runs", tmp_path / "results"
    data = run_comparison("sweep", "arm5", TINY, runs_dir=runs, results_dir=results, only="c2x2", progress=False)
    (row,) = data["rows"]
    assert row["name"] == "ppo_seed0_c2x2" and row["reward_constants"] == {"c2": 20.0}
    policy_file = runs / "sweep" / "ppo_seed0_c2x2" / "policy.safetensors"
    meta, _ = read_policy_file(policy_file)
    assert meta["env"]["reward"]["c2"] == 20.0
    policy = ReachPolicy(policy_file)
    optimal = mean_return(policy, n_episodes=10, reward=RewardConfig())
    assert row["reward"] == pytest.approx(optimal, abs=0.01)
    assert mean_return(policy, n_episodes=10) < optimal  # its own constants punish actions twice as hard
    assert "sweep_panels" in report(results)


def test_background_starts_the_command_as_given_detached_and_logs_it(tmp_path, capsys):
    """main(argv) from Python, not the shell: the detached process runs these arguments, not sys.argv's."""
    import time

    from herd_robosuite.cli import main

    results, runs = tmp_path / "results", tmp_path / "runs"
    with pytest.raises(FileNotFoundError, match="no comparison results folder"):
        report(results)
    results.mkdir()
    assert main(["reach", "compare", "report", "--results", str(results), "--runs", str(runs), "--background",
                 "--json"]) == 0
    started = json.loads(capsys.readouterr().out)
    assert started["log"] == str(runs / "report.log")
    deadline = time.monotonic() + 120
    while not (results / "summary.md").is_file() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert (results / "summary.md").read_text().startswith("# Reach comparisons")

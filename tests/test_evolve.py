"""The evolution loop (herd evolve): real robots, real NPG, short runs.

One uninterrupted quick run is shared: it is the reference the killed-and-resumed
run and the Ray run must reproduce exactly (same seed: the same episodes, the same
updates, the same path).
"""
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from herd_robosuite.evolution.evolve import CHECKPOINT, PROGRESS, config_from_preset, evolve, next_step, passes
from herd_robosuite.evolution.path_file import PATH_COLUMNS
from herd_robosuite.learning.hand_task import HERD, HandTaskFactory

CAP = 2500  # steps: a passed probe (one step of alpha) and one failed probe (one NPG update)


def _quick(run_dir, **overrides):
    options = dict(run_dir=str(run_dir), max_steps=CAP, workers=2, stock_episodes=0, progress=False)
    options.update(overrides)
    return config_from_preset("quick", **options)


def _path(run_dir):
    with open(Path(run_dir) / "path.csv", newline="") as handle:
        return [[float(v) for k, v in row.items() if k not in PATH_COLUMNS] for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("evolve") / "reference"
    return run_dir, evolve(_quick(run_dir))


def test_in_place_robot_switch_equals_a_fresh_env():
    """The sampler moves one env between robots: the episode must be the one a fresh env at that alpha runs."""
    rng = np.random.default_rng(4)
    alpha = tuple(rng.uniform(0, 0.3, 40))
    moved = HandTaskFactory(robot=HERD, target="sawyer", alpha=tuple([0.0] * 40))()
    fresh = HandTaskFactory(robot=HERD, target="sawyer", alpha=alpha)()
    moved.set_alpha(np.full(40, 0.7))  # somewhere else first
    moved.set_alpha(alpha)
    runs = []
    for env in (moved, fresh):
        env.reset(seed=0)
        obs, _ = env.reset_to_state(0)
        actions = np.random.default_rng(5).uniform(-1, 1, (30, env.action_space.shape[0]))
        trace = [obs] + [env.step(a)[0] for a in actions]
        runs.append(np.array(trace))
        env.close()
    assert np.abs(runs[0] - runs[1]).max() <= 1e-8


def test_a_short_evolution_moves_alpha_and_passes_each_robot_at_q(reference):
    run_dir, result = reference
    assert result["status"] == "capped" and result["rounds"] >= 1
    path = np.array(_path(run_dir))
    assert np.all(np.diff(path, axis=0) >= 0)  # only toward the goal
    final = np.array(result["alpha_final"])
    assert np.all(final >= path[-1]) and final.sum() > 0
    with open(run_dir / "path.csv", newline="") as handle:
        successes = [float(row["success"]) for row in csv.DictReader(handle)]
    assert all(passes(s, 0.667) for s in successes)
    with open(run_dir / PROGRESS, newline="") as handle:
        kinds = [row["kind"] for row in csv.DictReader(handle)]
    assert kinds[0].startswith("probe") and "probe" in kinds[1:]  # the new robot was probed, failed and trained
    assert result["npg_updates"] >= 1
    assert result["success_target"] is not None  # evaluated on the target robot at the cap
    for name in ("path.png", "learning_curve.png", "policy.safetensors", "evolution.json"):
        assert (run_dir / name).is_file()


def test_the_final_robot_is_always_trained_and_evaluated(tmp_path):
    """One step lands on the goal; what follows happens on the target robot, and its success is measured there."""
    result = evolve(_quick(tmp_path, step=100.0, max_steps=1800))
    assert result["alpha_final"] == [1.0] * 40
    with open(tmp_path / PROGRESS, newline="") as handle:
        rows = list(csv.DictReader(handle))
    goal_rows = [r for r in rows if r["kind"] == "goal"]
    assert goal_rows and all(float(r["distance"]) == 0.0 for r in goal_rows)
    assert result["success_target"] is not None
    assert result["status"] == ("done" if result["success_target"] >= 0.8 else "capped")


def test_resume_after_kill_follows_the_same_path(reference, tmp_path):
    ref_dir, ref = reference
    run_dir = tmp_path / "killed"
    command = [sys.executable, "-m", "herd_robosuite.cli", "evolve", "--preset", "quick", "--max-steps", str(CAP),
               "--workers", "2", "--stock-episodes", "0", "--no-render", "--json", "--run-dir", str(run_dir)]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        if (run_dir / CHECKPOINT).exists():
            break  # one batch checkpointed (its progress row is written just before), the next one running
        time.sleep(0.2)
    assert process.poll() is None, process.stderr.read().decode()[-2000:]
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert (run_dir / CHECKPOINT).exists()
    resumed = subprocess.run(command + ["--resume"], capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    out = json.loads(resumed.stdout.strip().splitlines()[-1])
    assert out["alpha_final"] == ref["alpha_final"]
    assert out["steps"] == ref["steps"]
    assert _path(run_dir) == _path(ref_dir)


def test_ray_backend_gives_the_same_evolution(reference, tmp_path):
    pytest.importorskip("ray", reason="the ray extra is part of the test install (scripts/setup.sh)")
    _, ref = reference
    result = evolve(_quick(tmp_path, backend="ray"))
    assert result["alpha_final"] == ref["alpha_final"]
    assert result["steps"] == ref["steps"]


def test_q_is_two_thirds_to_three_decimals():
    assert passes(8 / 12, 0.667) and not passes(7 / 12, 0.667)
    assert passes(0.8, 0.8) and not passes(0.79, 0.8)


def test_bad_settings_are_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="step_metric"):
        config_from_preset("quick", run_dir=str(tmp_path), step_metric="l1")
    with pytest.raises(ValueError, match="preset"):
        config_from_preset("fastest", run_dir=str(tmp_path))
    with pytest.raises(ValueError, match="fresh policy"):
        config_from_preset("quick", run_dir=str(tmp_path), method="scratch", exploration_scale=0.5)
    with pytest.raises(ValueError, match="jacobian_actions"):
        config_from_preset("quick", run_dir=str(tmp_path), jacobian_actions="noisy")
    from herd_robosuite.cli import main

    assert main(["evolve", "--preset", "quick", "--run-dir", str(tmp_path), "--step", "-1"]) == 2


def test_inputs_the_hand_never_moved_are_adopted_without_changing_the_policy():
    """A reading constant on the hand (the arm's) starts to vary on an evolved robot: fresh statistics, zero weight."""
    import torch

    from herd_robosuite.learning.policies import GaussianMLPPolicy

    rng = np.random.default_rng(0)
    policy = GaussianMLPPolicy(5, 2, seed=0)
    hand = rng.normal(size=(200, 5))
    hand[:, 3] = 0.25  # never moves on the hand
    policy.update_normalizer(hand)
    policy.update_normalizer(hand)
    robot = rng.normal(size=(200, 5))
    robot[:, 3] = 0.25 + 0.1 * rng.normal(size=200)
    held = robot.copy()
    held[:, 3] = 0.25
    with torch.no_grad():
        before = policy(torch.as_tensor(held))
    assert policy.adopt_new_inputs(robot) == [3]
    assert float(policy.obs_var[3]) == pytest.approx(robot[:, 3].var())
    with torch.no_grad():
        after = policy(torch.as_tensor(robot))
    np.testing.assert_allclose(after.numpy(), before.numpy(), atol=1e-6)  # the new input has no say yet
    assert policy.adopt_new_inputs(robot) == []  # once


def test_only_a_finished_evolution_is_shipped(reference):
    from herd_robosuite.evolution.evolve import ship_evolved

    run_dir, result = reference
    assert result["status"] == "capped"
    with pytest.raises(ValueError, match="did not finish"):
        ship_evolved(run_dir, command="herd evolve --preset quick")


def test_the_mean_gate_passes_a_robot_whose_mean_succeeds_where_sampled_actions_fail(tmp_path):
    """--gate mean judges the policy as deployed: noise that ruins every sampled grasp does not hold it back."""
    import torch

    from herd_robosuite.learning.expert import shipped_expert
    from herd_robosuite.learning.policies import load_policy, save_policy

    noisy = load_policy(shipped_expert("008_pudding_box_synthetic", "sawyer"))
    with torch.no_grad():
        noisy.log_std.fill_(0.5)  # a standard deviation of 1.6 in every action: no sampled episode grasps
    save_policy(noisy, tmp_path / "noisy.safetensors")
    results = {}
    for gate in ("sampled", "mean"):
        run_dir = tmp_path / gate
        results[gate] = evolve(_quick(run_dir, gate=gate, max_steps=1, initial_policy=str(tmp_path / "noisy.safetensors")))
        with open(run_dir / PROGRESS, newline="") as handle:
            results[gate]["rows"] = list(csv.DictReader(handle))
    sampled, mean = results["sampled"], results["mean"]
    assert sampled["rounds"] == 0 and float(sampled["rows"][0]["success_rate"]) < 0.667
    assert sampled["npg_updates"] == 1
    assert mean["rounds"] == 1 and float(mean["rows"][0]["success_rate"]) == 1.0
    assert mean["npg_updates"] == 0 and mean["gate"] == "mean"


def test_the_jacobians_episodes_take_the_actions_asked_for(reference, tmp_path):
    """--jacobian-actions: the mean action's Jacobian under the sampled gate, and a sampled one under the mean gate,
    each on episodes of its own (the measurement's took the other actions)."""
    import torch

    from herd_robosuite.learning.expert import shipped_expert
    from herd_robosuite.learning.policies import load_policy, save_policy

    def first_row(run_dir):
        with open(run_dir / PROGRESS, newline="") as handle:
            return next(csv.DictReader(handle))

    # The expert passes the hand's probe on sampled actions (the reference run's first batch), and its mean
    # action grasps on every robot near the hand: the mean Jacobian's 12 new episodes all succeed.
    first_row_of_reference = first_row(reference[0])
    assert first_row_of_reference["kind"] == "probe+jacobian"
    evolve(_quick(tmp_path / "mean", max_steps=1, jacobian_actions="mean"))
    mean_jacobian = first_row(tmp_path / "mean")
    assert mean_jacobian["kind"] == "probe+jacobian" and mean_jacobian["success_rate"] == first_row_of_reference["success_rate"]
    assert float(mean_jacobian["jacobian_success"]) == 1.0
    assert int(mean_jacobian["steps_total"]) > int(first_row_of_reference["steps_total"])  # 12 episodes more
    # Noise that ruins every sampled grasp: the mean gate passes, and a sampled Jacobian finds no success.
    noisy = load_policy(shipped_expert("008_pudding_box_synthetic", "sawyer"))
    with torch.no_grad():
        noisy.log_std.fill_(0.5)  # std 1.6 (see the mean gate's test)
    save_policy(noisy, tmp_path / "noisy.safetensors")
    evolve(_quick(tmp_path / "sampled", max_steps=1, gate="mean", jacobian_actions="sampled",
                  initial_policy=str(tmp_path / "noisy.safetensors")))
    sampled_jacobian = first_row(tmp_path / "sampled")
    assert sampled_jacobian["kind"] == "probe+jacobian" and float(sampled_jacobian["success_rate"]) == 1.0
    assert float(sampled_jacobian["jacobian_success"]) == 0.0


def test_exploration_scale_narrows_the_carried_policys_noise_at_the_start_and_on_a_resume(tmp_path):
    """The noise that ruins every sampled grasp (the mean gate's test), narrowed by --exploration-scale: the
    sampled gate passes the probe on the policy itself, and the run keeps the narrowed std. A resume with
    another scale multiplies the std by the new scale over the last, and says from which round."""
    import torch

    from herd_robosuite.learning.expert import shipped_expert
    from herd_robosuite.learning.policies import load_policy, save_policy

    noisy = load_policy(shipped_expert("008_pudding_box_synthetic", "sawyer"))
    with torch.no_grad():
        noisy.log_std.fill_(0.5)  # std 1.6: no sampled episode grasps (see the mean gate's test)
    save_policy(noisy, tmp_path / "noisy.safetensors")
    run_dir = tmp_path / "narrowed"
    result = evolve(_quick(run_dir, max_steps=1, exploration_scale=0.06, initial_policy=str(tmp_path / "noisy.safetensors")))
    with open(run_dir / PROGRESS, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert result["rounds"] == 1 and result["npg_updates"] == 0 and float(rows[0]["success_rate"]) >= 0.667
    carried = load_policy(run_dir / "policy.safetensors")
    np.testing.assert_allclose(carried.log_std.detach().numpy(), 0.5 + np.log(0.06))
    assert result["exploration_scales"] == [[0.06, 0]]
    from herd_robosuite.evolution.evolve import Evolution

    resumed = Evolution(_quick(run_dir, max_steps=2, resume=True, exploration_scale=0.03,
                               initial_policy=str(tmp_path / "noisy.safetensors")))
    resumed._build()
    try:
        resumed.load_checkpoint()
        np.testing.assert_allclose(resumed.policy.log_std.detach().numpy(), 0.5 + np.log(0.03), rtol=1e-6)
        assert resumed.state.exploration_scales == [[0.06, 0], [0.03, 1]]
        resumed._keep(0.5)  # the kept policy narrows with it: a restore does not bring the old noise back
        resumed._rescale_exploration(0.5)
        kept_log_std = resumed._kept[0]["policy.log_std"].numpy()
        np.testing.assert_allclose(kept_log_std, resumed.policy.log_std.detach().numpy())
        np.testing.assert_allclose(kept_log_std, 0.5 + np.log(0.015), rtol=1e-6)
    finally:
        resumed.sampler.close()
        resumed.layout_env.close()


def test_a_capped_run_resumed_under_a_larger_cap_goes_on_from_where_it_stopped(reference, tmp_path):
    import shutil

    ref_dir, ref = reference
    run_dir = tmp_path / "continued"
    shutil.copytree(ref_dir, run_dir)
    result = evolve(_quick(run_dir, max_steps=2 * CAP, resume=True))
    assert result["steps"] > ref["steps"] and result["status"] in ("capped", "done")
    assert result["success_target"] is not None  # evaluated again at the new end
    path, before = _path(run_dir), _path(ref_dir)
    assert len(path) >= len(before) and path[:len(before)] == before
    assert np.all(np.array(result["alpha_final"]) >= np.array(ref["alpha_final"]))
    rows = {}
    for name, folder in (("before", ref_dir), ("after", run_dir)):
        with open(folder / PROGRESS, newline="") as handle:
            rows[name] = list(csv.DictReader(handle))
    assert len(rows["after"]) > len(rows["before"]) and rows["after"][:len(rows["before"])] == rows["before"]


def test_a_checkpoint_of_older_robots_resumes_only_when_told_and_says_where_they_changed(reference, tmp_path):
    """A change to the evolving robots (MORPH_VERSION) never continues a run silently on other robots."""
    import shutil

    from herd_robosuite.evolution.evolve import Evolution
    from herd_robosuite.learning.serialization import read_tensors, write_tensors
    from herd_robosuite.models.morph import MORPH_VERSION

    ref_dir, ref = reference
    assert ref["morph_versions"] == [[MORPH_VERSION, 0]]
    run_dir = tmp_path / "older"
    shutil.copytree(ref_dir, run_dir)
    tensors, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    del meta["state"]["morph_versions"]  # as a checkpoint from before versions were kept
    write_tensors(run_dir / CHECKPOINT, tensors, meta)
    with pytest.raises(ValueError, match="--accept-morph-change"):
        evolve(_quick(run_dir, resume=True))
    # The kept policy's measurement was on the other robots: the next measured is kept, none restored before.
    assert read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")[1]["state"]["best_success"] is not None
    continued = Evolution(_quick(run_dir, resume=True, accept_morph_change=True))
    continued._build()
    try:
        continued.load_checkpoint()
        assert continued.state.best_success is None
    finally:
        continued.sampler.close()
        continued.layout_env.close()
    result = evolve(_quick(run_dir, resume=True, accept_morph_change=True))
    assert result["morph_versions"] == [[1, 0], [MORPH_VERSION, ref["rounds"]]]


def test_a_checkpoint_from_before_the_jacobian_actions_resumes_with_the_gates(reference, tmp_path):
    import shutil

    from herd_robosuite.learning.serialization import read_tensors, write_tensors

    run_dir = tmp_path / "older"
    shutil.copytree(reference[0], run_dir)
    tensors, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    assert meta["config"].pop("jacobian_actions") == "sampled"  # the gate's
    write_tensors(run_dir / CHECKPOINT, tensors, meta)
    with pytest.raises(ValueError, match="jacobian_actions 'sampled' -> 'mean'"):
        evolve(_quick(run_dir, resume=True, jacobian_actions="mean"))
    assert evolve(_quick(run_dir, resume=True))["steps"] == reference[1]["steps"]  # capped: nothing more to run


def test_the_inputs_idle_on_the_hand_keep_zero_weight_while_the_carried_policy_trains(reference):
    """The reference run's NPG step is on robots whose arm moves: the arm's readings stay unread."""
    import torch

    from herd_robosuite.learning.policies import load_policy

    run_dir, result = reference
    assert result["npg_updates"] >= 1
    env = HandTaskFactory(scene=None, robot="hand", target="sawyer")()
    try:
        on_hand = list(env.idle_parts().observations)
    finally:
        env.close()
    assert on_hand
    policy = load_policy(Path(run_dir) / "policy.safetensors")
    first = [m for m in policy.mean_net if isinstance(m, torch.nn.Linear)][0]
    assert torch.count_nonzero(first.weight[:, on_hand]) == 0
    assert torch.count_nonzero(first.weight) > 0


def test_a_round_judges_the_policy_on_alpha_itself_and_trains_on_robots_ahead(tmp_path, monkeypatch):
    """Step 1 (HERD: "until the success rate on alpha reaches q"): the measurement runs on alpha; a failed
    one adds episodes on robots drawn ahead, and NPG learns from both."""
    from herd_robosuite.evolution.evolve import Evolution

    events = []
    sample, update = Evolution._sample, Evolution._update

    def recording_sample(self, robots, seed, deterministic=False, curriculum=False):
        if not deterministic:  # not the evaluation on the target robot at the cap
            events.append(("sample", np.asarray(self.state.alpha).copy(), np.array(robots), self.state.sample_range))
        return sample(self, robots, seed, deterministic, curriculum)

    def recording_update(self, episodes, seed):
        events.append(("update", len(episodes)))
        return update(self, episodes, seed)

    monkeypatch.setattr(Evolution, "_sample", recording_sample)
    monkeypatch.setattr(Evolution, "_update", recording_update)
    config = _quick(tmp_path / "run", method="linear")
    assert config.gate_robots == "alpha"  # the default
    result = Evolution(config).run()
    assert result["npg_updates"] >= 1
    samples = [e for e in events if e[0] == "sample"]
    judged = [s for s in samples if np.all(s[2] == s[1])]
    ahead = [s for s in samples if not np.all(s[2] == s[1])]
    assert judged and ahead
    for _, alpha, robots, sample_range in ahead:  # toward the goal, within the sample range
        assert np.all(robots >= alpha - 1e-12) and np.all(robots <= alpha + sample_range + 1e-12)
    for i, event in enumerate(events):
        if event[0] == "update":  # the measurement on alpha, then the robots ahead, then one step on both
            assert events[i - 1][0] == events[i - 2][0] == "sample"
            assert np.all(events[i - 2][2] == events[i - 2][1]) and not np.all(events[i - 1][2] == events[i - 1][1])
            assert event[1] == len(events[i - 2][2]) + len(events[i - 1][2]) == 2 * config.episodes


def _undoing_update(self, episodes, seed):
    """An NPG step that undoes the policy: every action's mean pushed to its limit."""
    import torch

    with torch.no_grad():
        [m for m in self.policy.mean_net if isinstance(m, torch.nn.Linear)][-1].bias.fill_(5.0)
    self.state.updates += 1
    return {}


def test_a_policy_that_collapses_is_put_back(tmp_path, monkeypatch):
    """A step that undoes the policy leaves batches with no success; after ``collapse_patience`` of them
    the round's best-measured policy is put back."""
    from herd_robosuite.evolution import evolve as evolve_module
    from herd_robosuite.evolution.evolve import Evolution
    from herd_robosuite.learning.serialization import read_tensors

    monkeypatch.setattr(Evolution, "_update", _undoing_update)
    monkeypatch.setattr(evolve_module, "passes", lambda success, threshold: False)  # every round keeps training
    config = _quick(tmp_path / "run", method="linear", episodes=4, collapse_patience=2, max_steps=9000)
    result = Evolution(config).run()
    with open(tmp_path / "run" / PROGRESS, newline="") as handle:
        rows = list(csv.DictReader(handle))
    kinds = [row["kind"] for row in rows]
    assert kinds[:3] == ["probe", "train", "restore"], kinds
    success = [float(row["success_rate"]) for row in rows]
    assert success[0] > 0 and success[1] == success[2] == 0.0  # the expert, then the undone policy twice
    assert success[3] > 0  # the expert again
    assert result["restores"] >= 1 and result["npg_updates"] == kinds.count("probe") + kinds.count("train")
    _, meta = read_tensors(tmp_path / "run" / CHECKPOINT, kind="evolution-checkpoint")
    assert "kept" in meta and meta["state"]["best_success"] == success[0]


def test_a_policy_that_collapses_at_the_goal_is_put_back(tmp_path, monkeypatch):
    """The same at the goal. The goal here is the hand itself (alpha = 0), where the expert succeeds."""
    from herd_robosuite.evolution import evolve as evolve_module
    from herd_robosuite.evolution.evolve import Evolution

    monkeypatch.setattr(Evolution, "_update", _undoing_update)
    monkeypatch.setattr(evolve_module, "passes", lambda success, threshold: False)  # never done
    evolution = Evolution(_quick(tmp_path / "run", method="finetune", episodes=4, collapse_patience=2, max_steps=4000))
    evolution.goal = np.zeros(evolution.space.dim)
    result = evolution.run()
    with open(tmp_path / "run" / PROGRESS, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [row["kind"] for row in rows][:3] == ["goal", "goal", "restore"]
    success = [float(row["success_rate"]) for row in rows]
    assert success[0] > 0 and success[1] == success[2] == 0.0 and success[3] > 0
    assert result["restores"] >= 1


def test_the_step_control_halves_after_a_failed_probe_and_doubles_after_a_passed_one():
    assert next_step(0.03, True, 0.03, 0.005) == 0.015
    assert next_step(0.008, True, 0.03, 0.005) == 0.005  # never below min_step
    assert next_step(0.005, False, 0.03, 0.005) == 0.01
    assert next_step(0.02, False, 0.03, 0.005) == 0.03  # never above the step
    with pytest.raises(ValueError, match="min_step"):
        config_from_preset("quick", run_dir="unused", min_step=0.3)  # above quick's step of 0.2


def test_the_step_control_takes_back_a_step_that_fails_and_trains_only_at_min_step(tmp_path, monkeypatch):
    """A new robot that fails is replaced by one half the step from the last robot passed, the policy untouched,
    down to min_step, where the round trains; a passed probe doubles the next step, up to xi. The path records
    the steps taken, robots ahead are drawn no farther than the last step, and a resume without the control
    goes back to xi and says from which round."""
    from herd_robosuite.evolution import evolve as evolve_module

    script = iter([True, False, False, False, True, True, True])  # each batch's measurement, then all pass
    monkeypatch.setattr(evolve_module, "passes", lambda success, threshold: next(script, True))

    def rounds(run_dir):
        with open(run_dir / "path.csv", newline="") as handle:
            rows = list(csv.DictReader(handle))
        return [float(r["step"]) for r in rows], [r["failed_probe"] == "1" for r in rows], np.array(_path(run_dir))

    run_dir = tmp_path / "run"
    options = dict(method="linear", episodes=4, horizon=40, min_step=0.05, sample_range=0.08)
    result = evolve(_quick(run_dir, max_steps=1500, **options))
    with open(run_dir / PROGRESS, newline="") as handle:
        rows = list(csv.DictReader(handle))
    kinds = [row["kind"] for row in rows]
    assert kinds[:6] == ["probe", "reject", "reject", "probe", "train", "probe"], kinds
    drawn = [float(row["sample_range"]) for row in rows]  # robots ahead within r, or the last step if smaller
    assert drawn[2] == drawn[3] == 0.05 and drawn[5] == pytest.approx(0.08 * 0.995 ** 3, rel=1e-6)  # three passes
    assert result["npg_updates"] == 1  # the robot min_step away; a step taken back trains nothing
    steps, failed, path = rounds(run_dir)
    assert steps[:4] == [0.05, 0.05, 0.1, 0.2] and failed[:3] == [False, True, False]
    assert np.allclose(np.linalg.norm(np.diff(path, axis=0), axis=1), steps[:-1], atol=1e-4)  # path.csv: 6 decimals
    assert result["min_steps"] == [[0.05, 0]]
    result = evolve(_quick(run_dir, max_steps=2100, resume=True, **dict(options, min_step=None)))
    switched = len(steps)
    assert result["min_steps"] == [[0.05, 0], [None, switched]]
    steps, _, _ = rounds(run_dir)
    assert len(steps) > switched and all(s == 0.2 for s in steps[switched:])


def test_the_coordinate_jacobian_advances_each_parameter_alone_and_a_resume_may_switch_it(tmp_path, monkeypatch):
    """--jacobian-design coordinate: the Jacobian's robots are alpha and one robot per parameter, that parameter
    alone advanced by the draw range (the least squares then is each one's finite difference); a resumed run
    may switch back to random draws, and the run says from which round."""
    from herd_robosuite.evolution import evolve as evolve_module

    calls = []
    sample = evolve_module.Evolution._sample

    def recording(self, robots, seed, deterministic=False, curriculum=False):
        calls.append((np.array(robots), deterministic))
        return sample(self, robots, seed, deterministic=deterministic, curriculum=curriculum)

    monkeypatch.setattr(evolve_module.Evolution, "_sample", recording)
    run_dir = tmp_path / "run"
    options = dict(jacobian_actions="mean")
    result = evolve(_quick(run_dir, max_steps=1, jacobian_design="coordinate", **options))
    with open(run_dir / PROGRESS, newline="") as handle:
        first = next(csv.DictReader(handle))
    assert first["kind"] == "probe+jacobian"  # the expert passes the hand; the Jacobian follows
    (probe, _), (robots, deterministic) = calls[:2]
    offsets = robots - probe[0]
    assert deterministic and not np.any(offsets[0])  # the mean action, first on alpha itself
    moved = np.flatnonzero(offsets[1:].any(axis=0))
    assert len(robots) == probe.shape[1] + 1 and moved.size == probe.shape[1]  # every parameter, one each
    assert np.all(np.count_nonzero(offsets[1:], axis=1) == 1)
    assert np.allclose(offsets[1:].sum(axis=1), 0.03 * 0.995)  # the draw range, shrunk by the passed probe
    assert result["jacobian_designs"] == [["coordinate", 0]]
    result = evolve(_quick(run_dir, max_steps=2, resume=True, **options))
    assert result["jacobian_designs"] == [["coordinate", 0], ["random", 1]]

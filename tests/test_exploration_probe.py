"""benchmarks/exploration_probe.py reads the policy a run's checkpoint holds, current or kept, and fits DEPS's Jacobian there."""
import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch

from herd_robosuite.evolution.evolve import POLICY
from herd_robosuite.evolution.path_file import PATH_COLUMNS
from herd_robosuite.learning.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
_SPEC = importlib.util.spec_from_file_location("exploration_probe", ROOT / "benchmarks" / "exploration_probe.py")
exploration_probe = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(exploration_probe)
RUN = ROOT / "benchmarks" / "results" / "evolution_runs" / "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-cap2400k-seed0"


committed_run = pytest.mark.skipif(not (RUN / "evolution.safetensors").exists(),
                                   reason="the committed run folder is not in this checkout")


@committed_run
def test_the_checkpoints_current_policy_is_the_runs_policy_and_the_kept_one_another():
    current, alpha, target, scene, sample_range = exploration_probe.checkpoint_policy(RUN, kept=False)
    saved = load_policy(RUN / POLICY)
    assert target == "sawyer" and alpha.shape == (40,) and 0 < sample_range <= 0.03
    for name, value in saved.state_dict().items():
        assert torch.equal(current.state_dict()[name], value), name
    kept, alpha_kept, *_ = exploration_probe.checkpoint_policy(RUN, kept=True)  # the run stands mid-round
    assert np.array_equal(alpha, alpha_kept)
    assert any(not torch.equal(kept.state_dict()[n], v) for n, v in current.state_dict().items())


@committed_run
def test_a_checkpoint_without_a_kept_policy_says_so(tmp_path):
    from herd_robosuite.learning.serialization import read_tensors, write_tensors

    tensors, meta = read_tensors(RUN / "evolution.safetensors", kind="evolution-checkpoint")
    write_tensors(tmp_path / "evolution.safetensors", {k: v for k, v in tensors.items() if not k.startswith("kept.")}, meta)
    with pytest.raises(SystemExit, match="keeps no policy"):
        exploration_probe.checkpoint_policy(tmp_path, kept=True)


def test_the_summary_names_the_steepest_fall_and_holds_it_back():
    names = [f"p{i}" for i in range(40)]
    alpha = np.full(40, 0.75)
    jacobian = np.full(40, 0.5)
    jacobian[31] = -50.0  # one parameter whose advance costs the success
    summary = exploration_probe.summarise_jacobian(jacobian, alpha, names)
    assert summary["steepest_falls"] == [["p31", -50.0]]  # no other slope is negative
    assert summary["held_back"] == ["p31"]
    alpha[31] = 1.0  # at its goal: nothing to hold back
    assert exploration_probe.summarise_jacobian(jacobian, alpha, names)["held_back"] == []


@committed_run
def test_the_jacobian_is_fitted_on_episodes_at_alpha_and_ahead_of_it():
    from herd_robosuite.learning.hand_task import HERD, HandTaskFactory

    policy, alpha, target, scene, sample_range = exploration_probe.checkpoint_policy(RUN, kept=True)
    factory = HandTaskFactory(scene=scene, robot=HERD, target=target, alpha=tuple(float(a) for a in alpha))
    fit = exploration_probe.fit_jacobian_at(policy, factory, alpha, sample_range, n_episodes=3, seed=0, workers=1,
                                            on_alpha=1)
    assert fit["jacobian"].shape == (40,) and np.all(np.isfinite(fit["jacobian"]))
    assert fit["success_on_alpha"] in (0.0, 1.0) and 0.0 <= fit["success_ahead"] <= 1.0
    # The mean action on the robot the kept policy passed (path.csv's last row): one deterministic
    # outcome, whatever the seed. (The run trained on robots v2, with robosuite's air; on today's
    # robots, without it, that mean action no longer succeeds there: README, the herd robot's world.)
    with open(RUN / "path.csv") as f:
        last = list(csv.DictReader(f))[-1]
    passed = np.array([float(v) for k, v in last.items() if k not in PATH_COLUMNS])
    factory = HandTaskFactory(scene=scene, robot=HERD, target=target, alpha=tuple(float(a) for a in passed))
    means = [exploration_probe.fit_jacobian_at(policy, factory, passed, sample_range, n_episodes=1, seed=seed, workers=1,
                                               on_alpha=1, deterministic=True)["success_on_alpha"] for seed in (0, 1)]
    assert means[0] == means[1] and means[0] in (0.0, 1.0)


def test_each_robot_advances_one_parameter_toward_its_goal_and_stops_there():
    alpha = np.array([0.2, 1.0, 0.995, 0.5])
    robots, moved = exploration_probe.advanced_alone(alpha, 0.01)
    assert moved.tolist() == [0, 2, 3]  # a parameter at its goal has nowhere to go
    assert np.allclose(robots, [[0.21, 1.0, 0.995, 0.5], [0.2, 1.0, 1.0, 0.5], [0.2, 1.0, 0.995, 0.51]])


@committed_run
def test_the_parameters_whose_advance_alone_fails_are_named_from_real_episodes():
    from herd_robosuite.learning.hand_task import HERD, HandTaskFactory

    policy, alpha, target, scene, _ = exploration_probe.checkpoint_policy(RUN, kept=True)
    names = [f"p{i}" for i in range(alpha.size)]
    alpha = np.where(np.arange(alpha.size) < 2, alpha, 1.0)  # two parameters left to advance: 3 episodes a delta
    factory = HandTaskFactory(scene=scene, robot=HERD, target=target, alpha=tuple(float(a) for a in alpha))
    found = exploration_probe.advance_alone(policy, factory, alpha, names, [0.05], workers=1)
    assert found["mean_action_success_on_alpha"] in (0.0, 1.0)
    assert found["parameters_advanced"] == {0.05: 2}
    assert set(found["fails_when_advanced_alone"][0.05]) <= {"p0", "p1"}

"""The hand task as a learning env, ``herd train-expert`` and ``herd evaluate``: real physics, real files."""
import json
import subprocess
import sys

import numpy as np
import pytest

from herd_robosuite.expert import curriculum_settings, evaluate, shipped_expert
from herd_robosuite.learning.hand_task import HandTaskFactory

SCENE = "008_pudding_box_synthetic"


@pytest.fixture(scope="module")
def hand_env():
    env = HandTaskFactory(scene=SCENE)()
    yield env
    env.close()


def test_hand_task_reports_the_episode_success_not_the_step_test(hand_env):
    obs, info = hand_env.reset_to_state(hand_env.num_demo_frames - 1)  # the demo's goal frame
    assert obs.shape == hand_env.observation_space.shape and info == {"success": False, "at_goal": True}
    obs, reward, terminated, truncated, info = hand_env.step(np.zeros(hand_env.action_space.shape))
    assert info["at_goal"] == (reward > 0) and info["success"] is False  # one step at the goal is not 30
    assert [name for name, _ in hand_env.observation_layout] == ["object-state", "robot0_proprio-state"]


def test_hand_task_factory_rejects_unknown_robots_and_stray_alpha():
    with pytest.raises(ValueError, match="unknown robot 'UR5e'"):
        HandTaskFactory(robot="UR5e")
    with pytest.raises(ValueError, match="alpha is only used with robot='herd'"):
        HandTaskFactory(robot="hand", alpha=0.5)


def test_scratch_curriculum_starts_every_episode_at_the_first_frame():
    from herd_robosuite.learning.curriculum import ReverseCurriculum

    scratch = ReverseCurriculum(n_states=75, **curriculum_settings("scratch", 75))
    reverse = ReverseCurriculum(n_states=75, **curriculum_settings("reverse", 75))
    assert scratch.start_index == 0 and set(scratch.start_indices(8, call_seed=1)) == {0}
    assert reverse.start_index == 73
    with pytest.raises(ValueError, match="unknown curriculum"):
        curriculum_settings("forward", 75)


def test_evaluate_without_a_policy_needs_a_shipped_expert(monkeypatch, tmp_path):
    import herd_robosuite.expert as expert

    monkeypatch.setattr(expert, "EXPERT_ROOT", tmp_path)
    assert shipped_expert(SCENE) is None
    with pytest.raises(FileNotFoundError, match="has no shipped expert"):
        evaluate(SCENE)


def test_train_expert_then_evaluate_from_the_command_line(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "herd_robosuite.cli", "train-expert", "--scene", SCENE, "--iterations", "1",
           "--episodes", "2", "--workers", "1", "--run-dir", str(run), "--json"]
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1])
    assert out["iterations"] == 1 and (run / "policy.safetensors").is_file() and (run / "progress.csv").is_file()
    cmd = [sys.executable, "-m", "herd_robosuite.cli", "evaluate", "--policy", str(run / "policy.safetensors"),
           "--scene", SCENE, "--robot", "hand", "--episodes", "2", "--workers", "1", "--json"]
    result = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1])
    assert result["episodes"] == 2 and 0.0 <= result["success"] <= 1.0 and result["robot"] == "hand"


def test_npg_on_the_hand_task_raises_the_return_within_a_few_iterations(tmp_path):
    """Reverse curriculum from the goal end, 6 NPG iterations: steps at the goal per episode go up."""
    from herd_robosuite.learning.logging_utils import read_csv
    from herd_robosuite.learning.train import TrainConfig, train

    factory = HandTaskFactory(scene=SCENE, horizon=20)
    probe = factory()
    frames = probe.num_demo_frames
    probe.close()
    train(TrainConfig(env_factory=factory, run_dir=str(tmp_path), n_iterations=6, episodes_per_iteration=6,
                      horizon=20, seed=0, step_size=0.05, init_log_std=-1.0, demonstration=list(range(frames)),
                      curriculum=dict(threshold=0.667, step=3, window=0, initial_offset=1), n_workers=1,
                      progress=False, tensorboard=False, plot_every=0))
    returns = [float(row["return_mean"]) for row in read_csv(tmp_path / "progress.csv")]
    assert len(returns) == 6
    assert sum(returns[1:]) / 5 > returns[0] + 0.15, returns

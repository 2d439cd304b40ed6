"""The hand task as a learning env, ``herd train-expert`` and ``herd evaluate``: real physics, real files."""
import json
import subprocess
import sys

import numpy as np
import pytest

from herd_robosuite.learning.expert import curriculum_settings, evaluate, shipped_expert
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
    assert [name for name, _ in hand_env.observation_layout] == ["object-state", "robot0_proprio-state",
                                                                  "hand_servo_targets"]


def test_incremental_servo_targets_hold_at_zero_and_move_by_the_rate(hand_env):
    """Zero action keeps the reset's targets (the hand's pose); an action moves them by servo_rate * a, clipped."""
    env = hand_env.env
    obs, _ = hand_env.reset_to_state(50)
    model, data = env.sim.model._model, env.sim.data._data
    low, high = model.actuator_ctrlrange[env._hand_actuators].T
    pose = 2 * (data.qpos[env._hand_qpos] - low) / (high - low) - 1
    start = obs[-30:].copy()
    np.testing.assert_allclose(start, np.clip(pose, -1, 1), atol=1e-12)  # reset_to_state's targets are the pose
    obs, *_ = hand_env.step(np.zeros(hand_env.action_space.shape))
    np.testing.assert_array_equal(obs[-30:], start)
    np.testing.assert_allclose(data.ctrl[env._hand_actuators], low + (start + 1) * (high - low) / 2, atol=1e-12)
    action = np.zeros(hand_env.action_space.shape)
    fingers = hand_env.action_groups()["fingers"]
    action[fingers] = 1.0
    obs, *_ = hand_env.step(action)
    moved = obs[-30:] - start
    np.testing.assert_allclose(moved[8:], np.minimum(hand_env.servo_rate, 1 - start[8:]), atol=1e-12)
    np.testing.assert_array_equal(moved[:8], 0.0)


def test_a_squeeze_holds_the_demo_object_and_the_episode_ends_on_success(hand_env):
    """From near the demo's end, one push of the fingers holds the object for the 30 steps success needs."""
    hand_env.reset_to_state(hand_env.num_demo_frames - 2)
    squeeze = np.zeros(hand_env.action_space.shape)
    squeeze[hand_env.action_groups()["fingers"]] = 0.3
    for step in range(60):
        _, _, terminated, truncated, info = hand_env.step(squeeze if step < 2 else 0 * squeeze)
        if terminated:
            break
    assert info["success"] and terminated and not truncated and step == 29
    hand_env.reset_to_state(hand_env.num_demo_frames - 2)  # without the squeeze the object slips out
    at_goal = sum(hand_env.step(0 * squeeze)[4]["at_goal"] for _ in range(30))
    assert at_goal < 10


def test_absolute_servo_targets_are_robosuites_action_and_stock_robots_get_them():
    env = HandTaskFactory(scene=SCENE, servo_targets="absolute")()
    try:
        assert env.observation_space.shape == (144,) and "hand_servo_targets" not in dict(env.observation_layout)
    finally:
        env.close()
    assert HandTaskFactory(scene=SCENE, robot="Sawyer").servo_mode == "absolute"
    with pytest.raises(ValueError, match="stock robot 'Sawyer' has none"):
        HandTaskFactory(robot="Sawyer", servo_targets="incremental")
    with pytest.raises(ValueError, match="unknown servo_targets 'relative'"):
        HandTaskFactory(servo_targets="relative")


def test_exploration_is_set_per_action_group():
    from herd_robosuite.learning.expert import EXPLORATION_STD, exploration_log_std

    factory = HandTaskFactory(scene=SCENE)
    log_std = exploration_log_std(factory)
    assert log_std.shape == (37,)
    np.testing.assert_allclose(np.exp(log_std[6:12]), EXPLORATION_STD["elbow"])
    np.testing.assert_allclose(np.exp(log_std[14:36]), EXPLORATION_STD["fingers"])
    with pytest.raises(ValueError, match="a std for each action group"):
        exploration_log_std(factory, {"arm": 0.1})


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
    import herd_robosuite.learning.expert as expert

    monkeypatch.setattr(expert, "EXPERT_ROOT", tmp_path)
    assert shipped_expert(SCENE) is None
    with pytest.raises(FileNotFoundError, match="has no shipped expert for target 'sawyer'"):
        evaluate(SCENE)


SHIPPED = [(SCENE, "sawyer"), (SCENE, "jaco"), ("009_gelatin_box_synthetic", "sawyer"),
           ("009_gelatin_box_synthetic", "jaco")]


@pytest.mark.parametrize("scene, target", SHIPPED)
def test_the_shipped_expert_succeeds_from_the_demonstrations_initial_state(scene, target):
    """The policy in the package, on the target's hand, deterministic, from frame 0
    (``herd evaluate --scene S --target T`` without --policy)."""
    path = shipped_expert(scene, target)
    assert path is not None and path.parent.name == target
    assert (path.parent / "expert.json").is_file() and (path.parent / "progress.csv").is_file()
    meta = json.loads((path.parent / "expert.json").read_text())
    assert meta["command"].startswith("herd train-expert --scene " + scene) and meta["evaluation"]["episodes"] == 50
    assert meta["target"] == target and meta["evaluation"]["success"] >= 0.8
    result = evaluate(scene, target=target, episodes=2, workers=1)
    assert result["success"] == 1.0 and result["robot"] == "hand" and result["target"] == target, result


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
    """The expert's settings, from the goal end, 8 NPG iterations: steps at the goal per episode go up.

    At the first stage the object starts in the hand at the goal and slips out
    within two steps unless the fingers squeeze; NPG has to find that squeeze.
    """
    from herd_robosuite.learning.expert import MIN_LOG_STD, exploration_log_std
    from herd_robosuite.learning.logging_utils import read_csv
    from herd_robosuite.learning.train import TrainConfig, train

    factory = HandTaskFactory(scene=SCENE, horizon=20)
    probe = factory()
    frames = probe.num_demo_frames
    probe.close()
    train(TrainConfig(env_factory=factory, run_dir=str(tmp_path), n_iterations=8, episodes_per_iteration=12,
                      horizon=20, seed=0, step_size=0.1, init_log_std=exploration_log_std(factory),
                      min_log_std=MIN_LOG_STD, demonstration=list(range(frames)),
                      curriculum=dict(threshold=0.667, step=3, window=0, initial_offset=1), n_workers=1,
                      progress=False, tensorboard=False, plot_every=0))
    returns = [float(row["return_mean"]) for row in read_csv(tmp_path / "progress.csv")]
    assert len(returns) == 8
    assert sum(returns[-3:]) / 3 > returns[0] + 1.0, returns

"""Human-like target motion and the residual action mode: paths, and a policy that adds to the reference."""
import herd_robosuite  # noqa: F401  (first: it picks MuJoCo's offscreen GL before mujoco is imported)
import numpy as np
import pytest
import torch

from herd_robosuite.reach.policy_io import ReachPolicy
from herd_robosuite.reach.training import TrainConfig, train
from herd_robosuite.tasks.reach import goals
from herd_robosuite.tasks.reach.env import ObservationConfig, ReachEnv
from herd_robosuite.tasks.reach.robots import arm_spec


@pytest.mark.parametrize("robot", ["arm5", "kinova"])
def test_motion_paths_move_like_a_hand_and_stay_in_the_workspace(robot):
    arm = arm_spec(robot)
    peaks, still = [], 0
    for seed in range(30):
        path = goals.sample_motion(np.random.default_rng(seed), arm.workspace, 200, arm.control_dt)
        assert path.shape == (200, 3) and all(arm.workspace.contains(p) for p in path)
        speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / arm.control_dt
        peaks.append(speed.max())
        still += int((speed < 1e-9).sum())
    peaks = np.array(peaks)
    assert peaks.max() <= goals.MOTION_SPEEDS[1] + 1e-6  # minimum-jerk peaks never pass the drawn speed
    assert peaks.min() >= 0.15 and np.ptp(peaks) > 0.3  # fast and slow movements both occur
    assert still > 0  # and pauses


def test_the_residual_mode_adds_the_action_to_the_reference():
    config = ObservationConfig(reference_action=True)
    residual = ReachEnv(robot="arm5", task="motion", action_mode="residual", observation=config, start_noise=0.0)
    velocity = ReachEnv(robot="arm5", task="motion", action_mode="velocity", observation=config, start_noise=0.0)
    obs_r, _ = residual.reset(seed=3)
    obs_v, _ = velocity.reset(seed=3)
    np.testing.assert_array_equal(obs_r, obs_v)
    reference = slice(len(obs_r) - residual.model.nv, len(obs_r))  # the reference's action is the last block
    for _ in range(10):
        nudge = np.full(residual.model.nu, 0.1)
        obs_r, *_ = residual.step(nudge)
        obs_v, *_ = velocity.step(np.clip(obs_v[reference] + nudge, -1, 1))
        np.testing.assert_allclose(residual.data.qpos, velocity.data.qpos, atol=1e-12)
    with pytest.raises(ValueError, match="reference's action observed"):
        ReachEnv(robot="arm5", action_mode="residual")


def test_a_residual_policy_runs_as_a_velocity_policy_on_reference_plus_residual(tmp_path):
    cfg = TrainConfig(robot="arm5", task="motion", action_mode="residual", total_steps=512, n_steps=64,
                      observation=ObservationConfig(reference_action=True), out_dir=str(tmp_path / "res"),
                      progress=False)
    train(cfg)
    policy = ReachPolicy(tmp_path / "res" / "policy.safetensors")
    assert policy.residual
    env = policy.make_env()
    assert env.action_mode == "velocity"  # deployed: the summed action drives the joints (shield, bridge)
    obs, _ = env.reset(seed=0)
    own, _ = policy.policy.predict(policy.normalize(obs), deterministic=True)
    np.testing.assert_allclose(policy.act(obs), np.clip(env.reference() + own, -1, 1), atol=1e-6)
    env.close()


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_a_residual_policy_starts_as_the_reference(algo):
    """Every algorithm's residual policy starts with zero mean action: the physical reference itself."""
    from herd_robosuite.reach.algorithms import ALGORITHMS
    from herd_robosuite.reach.training import start_at_the_reference

    env = ReachEnv(robot="arm5", task="motion", action_mode="residual",
                   observation=ObservationConfig(reference_action=True))
    model = ALGORITHMS[algo]("MlpPolicy", env, seed=0, device="cpu")
    observations = np.random.default_rng(0).normal(size=(16,) + env.observation_space.shape).astype(np.float32)
    assert np.abs(model.predict(observations, deterministic=True)[0]).max() > 1e-4  # the library's start is not zero
    start_at_the_reference(model)
    np.testing.assert_array_equal(model.predict(observations, deterministic=True)[0], 0.0)
    if algo == "td3":  # its target actor, which the critic's targets read, starts there too
        np.testing.assert_array_equal(model.actor_target(torch.as_tensor(observations)).detach().numpy(), 0.0)
    env.close()


def test_a_residual_run_keeps_its_start_for_selection(tmp_path):
    cfg = TrainConfig(robot="arm5", task="motion", action_mode="residual", total_steps=256, n_steps=64,
                      observation=ObservationConfig(reference_action=True), out_dir=str(tmp_path / "res"),
                      checkpoint_every=10_000, progress=False)
    train(cfg)
    start = ReachPolicy(tmp_path / "res" / "checkpoints" / "step_000000000.safetensors")
    env = start.make_env()
    obs, _ = env.reset(seed=1)
    for _ in range(20):  # the step-0 policy is the reference: the arm moves exactly as the reference drives it
        action = start.act(obs)
        np.testing.assert_allclose(action, np.clip(env.reference(), -1, 1), atol=1e-6)  # float32 sums
        obs, *_ = env.step(action)
    env.close()

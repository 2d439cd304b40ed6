"""The physical reference of following: straight at the target, as fast as the joints allow (real physics)."""
import herd_robosuite  # noqa: F401  (first: it picks MuJoCo's offscreen GL before mujoco is imported)
import numpy as np
import pytest

from herd_robosuite.tasks.reach.reference import JacobianReference
from herd_robosuite.tasks.reach.env import ReachEnv


def _run(robot: str, path: np.ndarray, settle: int = 40):
    env = ReachEnv(robot=robot, start_noise=0.0, episode_steps=settle + len(path), action_mode="velocity")
    full = np.concatenate([np.repeat(path[:1], settle, axis=0), path])
    env.reset(seed=0, options={"target_path": full, "obstacle": np.array([0.0, 0.0, -1.0])})
    reference = JacobianReference(env)
    errors, actions = [], []
    for _ in range(len(full)):
        target = env.target
        actions.append(reference.act())
        env.step(actions[-1])
        errors.append(np.linalg.norm(env.fingertip - target))
    env.close()
    return np.array(errors[settle:]), np.array(actions)


def _line(env_robot: str, speed: float, seconds: float = 2.0) -> np.ndarray:
    env = ReachEnv(robot=env_robot, start_noise=0.0)
    centre = np.asarray(env.arm.workspace.follow_centre, float)
    steps = int(seconds / env.arm.control_dt)
    direction = np.array([0.0, 1.0, 0.0])
    t = (np.arange(steps) - steps / 2) * env.arm.control_dt
    env.close()
    return centre + np.outer(t * speed, direction)


@pytest.mark.parametrize("robot", ["arm5", "kinova"])
def test_a_slow_path_is_followed_closely_and_a_fast_one_is_not(robot):
    slow, slow_actions = _run(robot, _line(robot, speed=0.05))
    assert slow.mean() < 0.01  # cm-level on a 5 cm/s line
    assert np.abs(slow_actions).max() <= 1.0 + 1e-9  # never past the joint-speed limit
    fast, fast_actions = _run(robot, _line(robot, speed=3.0))
    assert fast.mean() > 5 * slow.mean()  # 3 m/s is more than the joints can do: the error is physics
    assert np.isclose(np.abs(fast_actions).max(), 1.0)  # and the reference goes as fast as they allow


def test_the_reference_needs_velocity_actions():
    env = ReachEnv(robot="arm5", action_mode="target")
    with pytest.raises(ValueError, match="action_mode='velocity'"):
        JacobianReference(env)
    env.close()

"""The parallel sampler: deterministic per seed, workers reused and always
joined, a killed worker replaced with nothing lost, env errors raised."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from herd_robosuite.learning.backends import WorkerDiedWarning, WorkerError
from herd_robosuite.learning.envs import GymEnvFactory
from herd_robosuite.learning.policies import GaussianMLPPolicy
from herd_robosuite.learning.sampler import Sampler

from learning_envs import PointFactory, broken_factory

PENDULUM = GymEnvFactory("InvertedPendulum-v5")


def _same(a, b) -> bool:
    return (len(a) == len(b) and all(
        np.array_equal(x.obs, y.obs) and np.array_equal(x.actions, y.actions) and np.array_equal(x.rewards, y.rewards)
        and x.terminated == y.terminated and x.truncated == y.truncated and x.seed == y.seed for x, y in zip(a, b)))


def _alive(pid: int) -> bool:
    """True if ``pid`` is a running (not zombie) process."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in status


@pytest.fixture(scope="module")
def pendulum_pool():
    with Sampler(PENDULUM, n_workers=2) as sampler:
        yield sampler


@pytest.fixture(scope="module")
def policy():
    return GaussianMLPPolicy(4, 1, seed=0)


def test_same_seed_same_episodes_at_any_worker_count(pendulum_pool, policy):
    with Sampler(PENDULUM, backend="serial") as serial:
        reference = serial.sample(policy, n_episodes=6, seed=11, horizon=100)
        other = serial.sample(policy, n_episodes=6, seed=12, horizon=100)
    parallel = pendulum_pool.sample(policy, n_episodes=6, seed=11, horizon=100)
    assert _same(reference, parallel)
    assert not _same(reference, other)
    assert [ep.index for ep in parallel] == list(range(6))
    # workers are reused: the same processes serve the next call
    pids = pendulum_pool.worker_pids
    again = pendulum_pool.sample(policy, n_episodes=6, seed=11, horizon=100)
    assert _same(reference, again) and pendulum_pool.worker_pids == pids


def test_min_steps_prefix_is_deterministic(pendulum_pool, policy):
    a = pendulum_pool.sample(policy, n_episodes=2, min_steps=150, seed=3, horizon=100)
    with Sampler(PENDULUM, backend="serial") as serial:
        b = serial.sample(policy, n_episodes=2, min_steps=150, seed=3, horizon=100)
    assert _same(a, b)
    lengths = [ep.length for ep in a]
    assert sum(lengths) >= 150  # enough steps ...
    assert len(a) == 2 or sum(lengths[:-1]) < 150  # ... from the shortest prefix of at least 2 episodes


def test_episode_arrays(pendulum_pool, policy):
    ep = pendulum_pool.sample(policy, n_episodes=1, seed=0, horizon=3)[0]
    assert ep.obs.shape == (ep.length, 4) and ep.actions.shape == (ep.length, 1) and ep.final_obs.shape == (4,)
    assert ep.terminated != ep.truncated  # falls (terminal) or hits the 3-step horizon (truncation)
    assert "reward_survive" in ep.extras and ep.successes is None
    with Sampler(PointFactory(time_limit=5), backend="serial") as point:
        ep = point.sample(GaussianMLPPolicy(2, 1), n_episodes=1, seed=0, horizon=50)[0]
    assert ep.length == 5 and ep.truncated and not ep.terminated  # the env's own time limit
    assert ep.successes.shape == (5,) and "distance" in ep.extras and "note" not in ep.extras


def test_killed_worker_is_replaced_and_nothing_is_lost():
    factory = PointFactory(step_sleep=0.01, time_limit=30)  # ~0.3 s per episode
    policy = GaussianMLPPolicy(2, 1, seed=1)
    with Sampler(factory, backend="serial") as serial:
        reference = serial.sample(policy, n_episodes=8, seed=5, horizon=30)
    with Sampler(factory, n_workers=2) as sampler:
        sampler.sample(policy, n_episodes=1, seed=0, horizon=2)  # warm up
        victim = sampler.worker_pids[0]
        timer = threading.Timer(0.5, os.kill, (victim, signal.SIGKILL))
        timer.start()
        with pytest.warns(WorkerDiedWarning, match=r"SIGKILL.*re-run"):
            episodes = sampler.sample(policy, n_episodes=8, seed=5, horizon=30)
        timer.join()
        assert _same(reference, episodes)
        assert sampler.deaths == 1 and victim not in sampler.worker_pids and len(sampler.worker_pids) == 2
        assert not _alive(victim)
        assert _same(reference, sampler.sample(policy, n_episodes=8, seed=5, horizon=30))  # still serving
        pids = sampler.worker_pids
    assert not any(_alive(pid) for pid in pids)


def test_env_error_is_raised_with_the_workers_traceback():
    with Sampler(PointFactory(fail_at_step=3), n_workers=1) as sampler:
        with pytest.raises(WorkerError, match=r"(?s)episode 0.*FloatingPointError: simulated blow-up"):
            sampler.sample(GaussianMLPPolicy(2, 1), n_episodes=2, seed=0, horizon=10)
        pids = sampler.worker_pids
        with pytest.raises(RuntimeError, match="closed"):
            sampler.sample(GaussianMLPPolicy(2, 1), n_episodes=1)
    assert pids == [] or not any(_alive(p) for p in pids)


def test_factory_failure_is_reported():
    with pytest.raises(WorkerError, match="cannot build its env"):
        Sampler(broken_factory, n_workers=1)


def test_bad_arguments_are_rejected(pendulum_pool, policy):
    with pytest.raises(ValueError, match="backend"):
        Sampler(PENDULUM, backend="threads")
    with pytest.raises(ValueError, match="random_actions"):
        pendulum_pool.sample(None, n_episodes=1)
    with pytest.raises(ValueError, match="n_episodes"):
        pendulum_pool.sample(policy, n_episodes=0)


def test_workers_are_joined_on_close_and_at_exit():
    with Sampler(PointFactory(), n_workers=2) as sampler:
        pids = sampler.worker_pids
        assert all(_alive(pid) for pid in pids)
    assert not any(_alive(pid) for pid in pids)
    # a script that never closes its sampler: the finalizer joins the workers at exit
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from learning_envs import PointFactory
        from herd_robosuite.learning.sampler import Sampler
        if __name__ == "__main__":
            sampler = Sampler(PointFactory(), n_workers=2)
            print(" ".join(map(str, sampler.worker_pids)), flush=True)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    child_pids = [int(p) for p in out.stdout.split()]
    assert len(child_pids) == 2 and not any(_alive(pid) for pid in child_pids)


def test_ray_backend_matches_process_backend(policy):
    pytest.importorskip("ray", reason="the optional dependency ray is not installed")
    with Sampler(PENDULUM, backend="serial") as serial:
        reference = serial.sample(policy, n_episodes=4, seed=2, horizon=50)
    with Sampler(PENDULUM, n_workers=2, backend="ray") as sampler:
        assert _same(reference, sampler.sample(policy, n_episodes=4, seed=2, horizon=50))


def test_ray_actor_death_is_replaced_and_nothing_is_lost():
    pytest.importorskip("ray", reason="the optional dependency ray is not installed")
    factory = PointFactory(step_sleep=0.01, time_limit=30)
    policy = GaussianMLPPolicy(2, 1, seed=1)
    with Sampler(factory, backend="serial") as serial:
        reference = serial.sample(policy, n_episodes=8, seed=5, horizon=30)
    with Sampler(factory, n_workers=2, backend="ray") as sampler:
        sampler.sample(policy, n_episodes=1, seed=0, horizon=2)
        pool = sampler._ray
        victim = pool.ray.get(pool.actors[0].pid.remote())
        timer = threading.Timer(0.5, os.kill, (victim, signal.SIGKILL))
        timer.start()
        with pytest.warns(WorkerDiedWarning, match="re-run on a replacement actor"):
            episodes = sampler.sample(policy, n_episodes=8, seed=5, horizon=30)
        timer.join()
        assert _same(reference, episodes)

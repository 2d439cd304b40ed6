"""`herd bench sampler`: the bench group, its env parsing and a tiny real measurement."""
import pytest

from herd_robosuite.cli import build_parser
from herd_robosuite.commands.learning import parse_env
from herd_robosuite.bench.learning import bench_sampler
from herd_robosuite.learning.envs import GymEnvFactory, RobosuiteEnvFactory

from learning_envs import PointFactory


def test_bench_sampler_is_a_target_of_the_bench_group():
    args = build_parser().parse_args(["bench", "sampler", "--json", "--env", "gym:Pendulum-v1", "--workers", "2"])
    assert args.bench_target == "sampler" and args.json and args.workers == 2 and callable(args.func)


def test_parse_env():
    assert parse_env("lift") == RobosuiteEnvFactory("Lift", "Panda")
    assert parse_env("gym:Pendulum-v1") == GymEnvFactory("Pendulum-v1")
    assert parse_env("robosuite:Stack:Sawyer") == RobosuiteEnvFactory("Stack", "Sawyer")
    assert parse_env("factory:learning_envs:PointFactory") is PointFactory
    with pytest.raises(ValueError, match="cannot load env factory"):
        parse_env("factory:learning_envs:NoSuchFactory")
    with pytest.raises(ValueError, match="expected 'lift'"):
        parse_env("mujoco:Ant")


def test_bench_sampler_measures_both_ratios():
    result = bench_sampler(GymEnvFactory("Pendulum-v1"), n_workers=2, n_episodes=2, horizon=50, repeats=1)
    assert result["policy_vs_random"] > 0 and result["two_workers_speedup"] > 0
    assert result["steps_per_s_policy"] > 0 and result["cores"] >= 1
    with pytest.raises(ValueError, match="at least 2 workers"):
        bench_sampler(GymEnvFactory("Pendulum-v1"), n_workers=1)

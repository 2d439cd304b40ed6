"""The interleaved throughput measurement: real envs, a real ratio, clear errors."""
import pytest
import robosuite

import herd_robosuite  # noqa: F401
from herd_robosuite.bench.throughput import step_ratio


def _lift():
    return robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                          use_camera_obs=False, horizon=30)


def test_step_ratio_of_an_env_with_itself_is_near_one_and_crosses_resets():
    env, baseline = _lift(), _lift()
    rates = step_ratio(env, baseline, steps=80, chunks=4)  # 20 steps a chunk, horizon 30: resets inside
    assert rates["steps_per_s"] > 0 and rates["baseline_steps_per_s"] > 0
    assert 0.3 < rates["ratio"] < 3.0


def test_step_ratio_rejects_fewer_steps_than_chunks():
    env = _lift()
    with pytest.raises(ValueError, match="steps >= chunks"):
        step_ratio(env, env, steps=2, chunks=4)

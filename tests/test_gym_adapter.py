"""The gymnasium adapter passes gymnasium's checker on stock robosuite Lift."""
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from herd_robosuite.learning.gym_adapter import make_gym_env


@pytest.fixture(scope="module")
def lift():
    env = make_gym_env("Lift", robots="Panda", horizon=12, control_freq=20, reward_shaping=True, hard_reset=False)
    yield env
    env.close()


def test_check_env_passes_without_warnings(lift):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(lift, skip_render_check=True)
    # Observations are physically unbounded (velocities, positions): the Box is +-inf, the only warning allowed.
    unbounded = ("minimum value is -infinity", "maximum value is infinity")
    from_gym = [
        w for w in caught
        if "gymnasium" in (w.filename or "") and not issubclass(w.category, DeprecationWarning)
        and not any(u in str(w.message) for u in unbounded)
    ]
    assert not from_gym, [str(w.message) for w in from_gym]
    assert lift.metadata["render_fps"] == 20 and lift.observation_space.dtype == np.float32


def test_seed_drives_robosuites_generator(lift):
    a, _ = lift.reset(seed=3)
    b, _ = lift.reset(seed=3)
    c, _ = lift.reset(seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)  # Lift places the cube with env.rng
    cube = lift.observation_slices()["object-state"]
    assert not np.allclose(a[cube][:3], c[cube][:3])


def test_horizon_is_truncation_and_success_is_reported(lift):
    lift.reset(seed=0)
    for t in range(12):
        obs, reward, terminated, truncated, info = lift.step(np.zeros(lift.action_space.shape, np.float32))
        assert obs.dtype == np.float32 and obs in lift.observation_space
        assert "success" in info and info["success"] is False and terminated is False
        assert truncated is (t == 11)


def test_bad_keys_are_named():
    with pytest.raises(ValueError, match="not_an_observable"):
        make_gym_env("Lift", robots="Panda", horizon=5, gym_kwargs={"keys": ["not_an_observable"]})


def test_seeding_survives_robosuites_hard_reset():
    """A hard reset rebuilds the model and the placement sampler; the seed must still hold."""
    env = make_gym_env("Lift", robots="Panda", horizon=5, hard_reset=True)
    a, _ = env.reset(seed=11)
    env.step(env.action_space.sample())
    b, _ = env.reset(seed=11)
    c, _ = env.reset()
    env.close()
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_rgb_array_render():
    env = make_gym_env("Lift", robots="Panda", horizon=5, hard_reset=False,
                       gym_kwargs={"render_mode": "rgb_array", "width": 64, "height": 48})
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_check_env_on_an_evolving_robot():
    """The same adapter on a herd environment (the evolving Sawyer at alpha = 0.5)."""
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.learning.gym_adapter import RobosuiteGymEnv

    env = RobosuiteGymEnv(make_env("Lift", target="sawyer", alpha=0.5, horizon=6))
    check_env(env, skip_render_check=True)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    assert np.array_equal(a, b) and env.action_space.shape == (37,)
    for t in range(6):
        *_, terminated, truncated, info = env.step(np.zeros(37, np.float32))
    assert truncated and not terminated and info["success"] in (True, False)
    env.close()

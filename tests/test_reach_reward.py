"""The reward terms of section II-B against values computed by hand."""
import math

import numpy as np
import pytest

from herd_robosuite.tasks.reach.reward import (
    RewardConfig, action_term, joint_term, obstacle_term, reward_terms, target_term,
)


def test_table_ii_defaults():
    cfg = RewardConfig()
    assert (cfg.c1, cfg.c2, cfg.c3, cfg.c4, cfg.delta, cfg.p, cfg.d_ref) == (1500, 10, 200, 0.01, 0.005, 6, 0.03)


def test_huber_target_term_quadratic_and_linear_regions():
    # inside δ: −d²/2 ; outside: −δ(|d| − δ/2)
    assert target_term(0.003, 0.005) == pytest.approx(-0.5 * 0.003**2)
    assert target_term(0.2, 0.005) == pytest.approx(-0.005 * (0.2 - 0.0025))
    # continuous at |d| = δ
    assert target_term(0.005 - 1e-12, 0.005) == pytest.approx(target_term(0.005, 0.005), abs=1e-12)


def test_action_term_is_negative_squared_norm():
    assert action_term(np.array([0.1, -0.2, 0.02])) == pytest.approx(-(0.01 + 0.04 + 0.0004))


def test_obstacle_term():
    # d_O = d_ref gives −(1/2)^p
    assert obstacle_term(0.03, 0.03, 6) == pytest.approx(-(0.5**6))
    # at the centre the penalty is −1, and negative distances are clipped to the centre
    assert obstacle_term(0.0, 0.03, 6) == pytest.approx(-1.0)
    assert obstacle_term(-0.01, 0.03, 6) == pytest.approx(-1.0)
    assert obstacle_term(0.09, 0.03, 6) == pytest.approx(-(0.25**6))


def test_joint_term_penalises_hinges_past_ninety_degrees():
    angles = np.array([0.3, 2.0, -2.5])
    expected = (math.pi / 2 - 2.0) + (math.pi / 2 - 2.5)
    assert joint_term(angles) == pytest.approx(expected)
    assert joint_term(np.array([1.0, -1.5])) == 0.0


def test_weighted_sum_with_custom_constants():
    cfg = RewardConfig(c1=2.0, c2=3.0, c3=4.0, c4=5.0, delta=0.01, p=2.0, d_ref=0.1)
    terms = reward_terms(0.5, np.array([0.1, 0.1]), 0.1, np.array([2.0]), cfg)
    r_t = -0.01 * (0.5 - 0.005)
    r_a = -0.02
    r_o = -((0.1 / 0.2) ** 2)
    r_x = math.pi / 2 - 2.0
    assert terms["R_T"] == pytest.approx(r_t) and terms["R_O"] == pytest.approx(r_o)
    assert terms["reward"] == pytest.approx(2 * r_t + 3 * r_a + 4 * r_o + 5 * r_x)


def test_bad_constants_are_rejected():
    with pytest.raises(ValueError, match="delta"):
        RewardConfig(delta=0.0)


def test_training_reward_floor_only_touches_deep_penetration():
    from herd_robosuite.reach.training import RewardFloor
    from herd_robosuite.tasks.reach.env import ReachEnv
    from herd_robosuite.tasks.reach.reward import RewardConfig, reward_terms

    config = RewardConfig()
    zeros = np.zeros(5)
    # touching the obstacle's surface (d_O = radius) and a far target stay above the floor
    touching = reward_terms(0.7, np.full(5, 0.075), 0.03, zeros, config)["reward"]
    assert touching > -20.0
    # a link 1 cm from the centre (2 cm deep) is below it
    deep = reward_terms(0.0, zeros, 0.01, zeros, config)["reward"]
    assert deep < -20.0
    wrapped = RewardFloor(ReachEnv(robot="arm5"), -20.0)
    assert wrapped.reward(touching) == touching and wrapped.reward(deep) == -20.0

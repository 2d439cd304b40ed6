"""DEPS's path-search geometry (herd_robosuite.evolution.deps): neighbours, least squares, direction, step."""
import numpy as np
import pytest

from herd_robosuite.evolution import deps


def test_neighbours_lie_ahead_within_the_range_and_never_pass_the_goal():
    rng = np.random.default_rng(0)
    alpha = np.array([0.0, 0.5, 0.95, 1.0])
    goal = np.ones(4)
    robots = deps.neighbours(alpha, goal, 0.1, 500, rng)
    offsets = robots - alpha
    assert np.all(offsets >= 0) and np.all(offsets <= 0.1 + 1e-12)
    assert np.all(robots <= 1.0) and np.all(robots[:, 3] == 1.0)  # at its goal: stays
    assert offsets[:, 0].max() > 0.09  # the whole range is used
    # toward a goal below alpha, offsets are negative
    down = deps.neighbours(np.full(3, 0.5), np.zeros(3), 0.2, 100, rng)
    assert np.all(down <= 0.5) and np.all(down >= 0.3 - 1e-12)


def test_coordinate_neighbours_advance_one_parameter_each_and_give_finite_differences():
    alpha = np.array([0.2, 1.0, 0.99, 0.5])
    robots = deps.coordinate_neighbours(alpha, np.ones(4), 0.03)
    np.testing.assert_allclose(robots, [[0.23, 1.0, 0.99, 0.5], [0.2, 1.0, 1.0, 0.5], [0.2, 1.0, 0.99, 0.53]])
    # With alpha's own measurement the least squares is each parameter's finite difference, however the
    # step was clipped, and zero for the parameter at its goal: the cliff of parameter 3 is held back.
    signal = np.array([1.0, 1.0, 1.0, 0.0])  # on alpha, then one robot each
    jacobian, intercept = deps.fit_jacobian(np.vstack([alpha, robots]) - alpha, signal)
    np.testing.assert_allclose(jacobian, [0.0, 0.0, 0.0, -1 / 0.03], atol=1e-9)
    assert intercept == pytest.approx(1.0)
    heading = deps.direction(alpha, np.ones(4), jacobian)
    assert heading[3] == 0.0 and heading[0] > 0 and heading[2] > 0
    assert deps.coordinate_neighbours(np.ones(4), np.ones(4), 0.03).shape == (0, 4)  # at the goal: none
    with pytest.raises(ValueError, match="> 0"):
        deps.coordinate_neighbours(alpha, np.ones(4), 0.0)


def test_least_squares_recovers_a_known_linear_function():
    rng = np.random.default_rng(1)
    true_j, true_c = rng.normal(size=40), 0.7
    offsets = rng.uniform(0, 0.1, size=(72, 40))
    signal = true_c + offsets @ true_j
    jacobian, intercept = deps.fit_jacobian(offsets, signal)
    np.testing.assert_allclose(jacobian, true_j, atol=1e-8)
    assert intercept == pytest.approx(true_c, abs=1e-10)
    # with noise the estimate is close and points the same way
    noisy, _ = deps.fit_jacobian(offsets, signal + rng.normal(scale=0.01, size=72))
    assert np.dot(noisy, true_j) / (np.linalg.norm(noisy) * np.linalg.norm(true_j)) > 0.9


def test_a_signal_the_same_on_every_robot_has_no_slope_at_any_sample_range():
    """Every episode succeeded: the fit is exactly flat, however close the robots, and the direction is the
    straight line (least squares left 1.4e-12 of rounding at offsets of 1e-4, which the direction would have
    normalised to a unit vector)."""
    rng = np.random.default_rng(3)
    alpha = np.full(40, 0.75)
    for sample_range in (0.03, 1e-4):
        jacobian, intercept = deps.fit_jacobian(rng.uniform(0, sample_range, size=(72, 40)), np.ones(72))
        assert not np.any(jacobian) and intercept == 1.0
        np.testing.assert_array_equal(deps.direction(alpha, np.ones(40), jacobian), deps.direction(alpha, np.ones(40)))


def test_gradient_sign_on_a_synthetic_success_function():
    """Success falls with parameter 0 and rises with parameter 1: the fit says so from 0/1 outcomes."""
    rng = np.random.default_rng(2)
    offsets = rng.uniform(0, 0.2, size=(300, 5))
    p_success = np.clip(0.8 - 3 * offsets[:, 0] + 2 * offsets[:, 1], 0, 1)
    signal = (rng.uniform(size=300) < p_success).astype(float)
    jacobian, _ = deps.fit_jacobian(offsets, signal)
    assert jacobian[0] < -1 and jacobian[1] > 1
    heading = deps.direction(np.zeros(5), np.ones(5), jacobian)
    assert heading[0] == 0.0  # the gradient pulls it back: it waits
    assert heading[1] > heading[2] > 0  # the gradient pushes it on: it leads


def test_direction_is_monotone_and_zero_at_the_goal():
    alpha, goal = np.array([0.2, 1.0, 0.5]), np.ones(3)
    heading = deps.direction(alpha, goal, jacobian=np.array([-10.0, 3.0, 1.0]))
    assert heading[0] == 0.0 and heading[1] == 0.0 and heading[2] > 0
    assert not np.any(deps.direction(goal, goal))
    # a gradient exactly against the goal still advances, along the line
    line = deps.direction(np.zeros(2), np.ones(2), jacobian=-np.ones(2))
    np.testing.assert_allclose(line, np.ones(2) / np.sqrt(2))
    # without a Jacobian: the straight line
    np.testing.assert_allclose(deps.direction(np.zeros(4), np.ones(4)), np.full(4, 0.5))


@pytest.mark.parametrize("metric", deps.STEP_METRICS)
def test_step_length_clipping_and_snapping(metric):
    alpha, goal = np.zeros(40), np.ones(40)
    heading = deps.direction(alpha, goal)
    nxt = deps.step(alpha, goal, heading, 0.03, metric)
    moved = np.linalg.norm(nxt) if metric == "l2" else np.abs(nxt).max()
    assert moved == pytest.approx(0.03)
    # a coordinate near its goal stops there
    almost = np.full(3, 0.5)
    almost[0] = 0.999
    out = deps.step(almost, np.ones(3), np.array([1.0, 0.0, 0.0]), 0.03, metric)
    assert out[0] == 1.0 and np.all(out[1:] == 0.5)
    # within one step of the goal: onto it
    near = np.full(40, 1.0 - 0.001)
    np.testing.assert_array_equal(deps.step(near, goal, heading, 0.03, metric), goal)


def test_straight_line_round_counts():
    """The issue's counts: 211 L2 rounds and 34 per-parameter rounds for D = 40, xi = 0.03."""
    assert deps.rounds_along_line(40, 0.03, "l2") == 211
    assert deps.rounds_along_line(40, 0.03, "linf") == 34


def test_walking_the_line_reaches_the_goal_in_those_rounds():
    alpha, goal = np.zeros(40), np.ones(40)
    rounds = 0
    while not np.array_equal(alpha, goal):
        alpha = deps.step(alpha, goal, deps.direction(alpha, goal), 0.03, "linf")
        rounds += 1
    assert rounds == 34

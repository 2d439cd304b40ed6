"""The simulated palm-down grasp of the α = 0 hand (``herd_robosuite.demos.scripted_grasp``)."""
import numpy as np
import pytest

import herd_robosuite  # noqa: F401
from herd_robosuite.demos.handscene import QPOS_NAMES
from herd_robosuite.demos.scripted_grasp import CLOSED, DESCENT, HEIGHT, LIFT, PALM_DOWN, PHASES, grasp_plan, open_hand


def test_grasp_plan_descends_closes_and_lifts():
    start = open_hand([0.01, 0.0, 0.2])
    assert all(start[QPOS_NAMES.index(n)] == v for n, v in PALM_DOWN.items())
    plan = grasp_plan(start)
    assert plan.shape == (sum(PHASES.values()), len(QPOS_NAMES))
    assert np.array_equal(plan[0], start)
    closed_at = PHASES["settle"] + PHASES["descend"] + PHASES["close"] - 1
    assert plan[closed_at, HEIGHT] == pytest.approx(start[HEIGHT] + DESCENT)
    assert all(plan[closed_at, QPOS_NAMES.index(n)] == pytest.approx(v) for n, v in CLOSED.items())
    assert plan[-1, HEIGHT] == pytest.approx(start[HEIGHT] + DESCENT - LIFT)  # ARTz + is down
    assert np.array_equal(plan[-1, :2], start[:2]) and np.array_equal(plan[-1, 3:6], start[3:6])


@pytest.mark.slow
def test_scripted_grasp_lifts_the_gelatin_box_to_the_goal():
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.demos.scripted_grasp import scripted_grasp

    env = make_env("HerdDexYCB", "sawyer", 0.0, scene="009_gelatin_box_synthetic")
    result = scripted_grasp(env)
    env.close()
    assert result["max_lift_m"] > 0.08 and result["success"], result

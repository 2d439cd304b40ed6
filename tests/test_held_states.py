"""Demonstration frames where the hand holds the object, on the gripper: its jaws closed on it, and it stays held."""
import numpy as np
import pytest

from herd_robosuite.evolution.manager import make_env
from herd_robosuite.tasks import demo_states

SCENE = "008_pudding_box_synthetic"


def test_closing_in_runs_from_the_first_frame_to_the_lift_and_never_back():
    depth = np.array([0.08, 0.06, 0.04, 0.02, 0.0, -0.01, 0.005, -0.02, 0.03])
    lifted = np.array([False] * 6 + [True] * 3)
    closing = demo_states.closing_in(depth, object_top=0.04, lifted=lifted)
    assert closing[0] == 0.0 and closing[2] == 0.0  # above the object's top
    np.testing.assert_allclose(closing[3:6], [0.4, 0.8, 1.0])  # deepest before the lift: -0.01
    assert np.all(closing[6:] == 1.0)  # lifted: held, whatever the tips do
    assert np.all(np.diff(closing) >= 0.0)
    assert not demo_states.closing_in(depth, 0.04, np.zeros(len(depth), dtype=bool)).any()  # never lifted


def test_the_throat_is_what_sits_above_the_footprint():
    wide, narrow = demo_states.gripper_throat("sawyer", [0.02, 0.02]), demo_states.gripper_throat("sawyer", [1e-3, 1e-3])
    assert 0.0 < wide <= narrow
    assert 0.03 < wide < 0.06  # the fingers' cross bars, 4.1 cm behind the pads' centres


@pytest.fixture(scope="module")
def gripper():
    env = make_env("HerdDexYCB", "sawyer", 1.0, scene=SCENE)
    yield env
    env.close()


def test_the_first_frame_is_not_held_and_the_carry_is(gripper):
    n = gripper.num_demo_frames
    closing = np.array([gripper.grasp_closing(t) for t in range(n)])
    assert closing[0] == 0.0 and closing[-1] == 1.0 and np.all(np.diff(closing) >= 0.0)
    np.testing.assert_array_equal(gripper.grasp_correspondence, gripper.grasp_correspondence_at(0))


@pytest.mark.parametrize("frame", [-1, -30])
def test_a_held_frame_starts_with_the_jaws_on_the_object_not_in_it(gripper, frame):
    env = gripper
    model, data = env.sim.model._model, env.sim.data._data
    env.reset_to_state(frame)
    jaw_bodies = set().union(*(bodies for _, _, bodies in env._grip_closing))
    on_object = [c for c in data.contact[:data.ncon]
                 if env.object_body_id in (model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2])]
    assert {int(model.geom_bodyid[g]) for c in on_object for g in (c.geom1, c.geom2)} & jaw_bodies
    assert max(-c.dist for c in on_object) < 0.003


@pytest.mark.parametrize("alpha", [0.3, 0.6, 0.8])
def test_between_hand_and_gripper_a_held_frame_starts_on_the_object_not_in_it(alpha):
    """The blend of two grips, backed off the object: at most 3 mm in it (8-16 mm before)."""
    env = make_env("HerdDexYCB", "sawyer", alpha, scene=SCENE)
    try:
        data = env.sim.data._data
        for frame in (-1, -30):
            env.reset_to_state(frame)
            depth = [-c.dist for c in data.contact[:data.ncon] if env._touches_object(c, env._robot_bodies)]
            assert max(depth, default=0.0) < 0.0035, (alpha, frame)
    finally:
        env.close()


def test_the_object_stays_in_the_closing_grip_at_the_goal(gripper):
    """The last frame, at the goal: with the arm held and the grip closing, the object stays off the table."""
    env = gripper
    data = env.sim.data._data
    env.reset_to_state(-1)
    start = data.qpos[env._object_qpos][:3].copy()
    action = np.zeros(env.action_dim)
    action[-1] = 1.0
    for _ in range(40):
        env.step(action)
    end = data.qpos[env._object_qpos][:3]
    assert np.linalg.norm(end - start) < 0.04  # it slips a little (2 cm in 40 steps here) ...
    assert end[2] > env.demo_state(0).object_pos[2] + 0.05  # ... but a dropped object lies at its first-frame height

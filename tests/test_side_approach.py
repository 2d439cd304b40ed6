"""A hand that comes from the side: the side-grasp fixture, its fit, and HerdDexYCB placing it on a level table."""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.dexycb.synthetic import make_demo
from herd_robosuite.evolution.manager import make_env
from herd_robosuite.demos.state_trajectory import load_state_trajectory
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.dexycb_env import level_about, nearest_yaw, tilt_of

FRAMES = "0:4"


@pytest.fixture(scope="module")
def side(tmp_path_factory):
    """(the side-grasp sequence folder, its states fitted with the robots' fixed mount, and with a free one)."""
    root = tmp_path_factory.mktemp("side")
    info = make_demo(root, "008_pudding_box", seed=0, approach="side", min_lift=None)
    fits = {}
    for label, extra in (("fixed", []), ("free", ["--fit-mount"])):
        out = root / f"{label}.npz"
        run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", info["sequence_dir"], "--frames",
                              FRAMES, "--out", str(out), "--no-progress", "--json", *extra], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr[-2000:]
        fits[label] = (json.loads(run.stdout), load_state_trajectory(out))
    return info["sequence_dir"], fits


def test_levelling_keeps_a_level_frame_and_the_pivot():
    rng = np.random.default_rng(0)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("zyx", [0.7, 1.2, -0.4]).as_matrix()
    T[:3, 3] = rng.normal(size=3)
    pivot = rng.normal(size=3)
    out = level_about(T, pivot, yaw=0.3)
    assert tilt_of(out) < 1e-12
    np.testing.assert_allclose(out[:3, :3], Rotation.from_euler("z", 0.3).as_matrix(), atol=1e-12)
    local = np.linalg.inv(T) @ np.r_[pivot, 1.0]  # the frame's point at the pivot stays there
    np.testing.assert_allclose((out @ local)[:3], pivot, atol=1e-12)
    level = np.eye(4)
    level[:3, :3] = Rotation.from_euler("z", -2.0).as_matrix()
    assert np.isclose(nearest_yaw(level[:3, :3]), -2.0)
    np.testing.assert_allclose(level_about(level, pivot, nearest_yaw(level[:3, :3])), level, atol=1e-12)


def test_the_side_grasp_fits_with_a_free_mount_only(side):
    _, fits = side
    fixed, free = fits["fixed"][0], fits["free"][0]
    assert free["quality"] == "good" and free["ik_keypoint_fit_mm"] < 5.0
    assert fixed["quality"] == "poor" and fixed["ik_keypoint_fit_mm"] > 4 * free["ik_keypoint_fit_mm"]
    forearm = Rotation.from_quat(np.roll(fits["free"][1].mount_quat_wxyz, -1)).apply(demo_states.forearm_axis("sawyer"))
    assert abs(forearm[2]) < np.sin(np.deg2rad(20))  # the fitted forearm is near horizontal


@pytest.mark.parametrize("alpha", [0.0, 0.5, pytest.param(1.0, marks=pytest.mark.xfail(
    raises=ValueError, reason="the side grasp is simulated on the alpha = 0 robot; since its world has no air "
    "(robots v3) the simulated grasp ends where the alpha = 1 Sawyer's IK reaches no arm pose for the start "
    "(ValueError: no arm pose reaches the hand's start pose); with the air it did"))])
def test_herd_dexycb_accepts_the_side_grasp_on_a_level_table(side, alpha):
    folder, fits = side
    states = fits["free"][1]
    env = make_env("HerdDexYCB", "sawyer", alpha, scene=folder, states=states)
    try:
        assert tilt_of(env.table_to_world) < 1e-9
        # the mount keeps the demonstration's orientation relative to the table
        mount_in_table = np.linalg.inv(env.table_to_world) @ env.mount0_to_world
        want = Rotation.from_quat(np.roll(states.mount_quat_wxyz, -1))
        assert (Rotation.from_matrix(mount_in_table[:3, :3]).inv() * want).magnitude() < 1e-9
        for frame in (0, states.num_frames - 1):
            env.reset_to_state(frame)
            pos, quat = env._palm_pose()
            palm = (env.mount0_to_world @ demo_states.palm_in_mount("sawyer", env.demo_state(frame).hand_qpos, end=0)
                    @ demo_states.correspondence_at(env.grasp_correspondence_at(frame), alpha))
            assert np.linalg.norm(pos - palm[:3, 3]) < 1e-3
            turn = Rotation.from_matrix(palm[:3, :3]).inv() * Rotation.from_quat(np.roll(quat, -1))
            assert np.rad2deg(turn.magnitude()) < 1.0
        for _ in range(5):
            env.step(np.zeros(env.action_dim))
        assert np.all(np.isfinite(env.sim.data.qpos))
    finally:
        env.close()


def test_an_arm_that_cannot_hold_the_turned_forearm_says_so(side):
    """Jaco's arm cannot hold the Adroit hand's 0.4 m forearm level there: a clear error, not a bad start."""
    folder, fits = side
    env = make_env("HerdDexYCB", "jaco", 0.0, scene=folder, states=fits["free"][1])
    try:
        with pytest.raises(ValueError, match="no arm pose reaches the hand's start pose"):
            env.reset_to_state(0)
    finally:
        env.close()

"""The reach environments: physics, observation layout and switches, clearance, registration."""
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import herd_robosuite  # noqa: F401  (registers the robosuite environment)
from herd_robosuite.tasks.reach.env import ObservationConfig, ReachEnv
from herd_robosuite.tasks.reach.robots import ARM5


def _sizes(env):
    return dict(env.layout)


def test_arm5_layout_has_ball_quaternion_and_hinge_pairs():
    env = ReachEnv(robot="arm5")
    sizes = _sizes(env)
    assert sizes["q:shoulder:quat"] == 4
    assert sizes["q:elbow:cos_sin"] == 2 and sizes["q:wrist:cos_sin"] == 2
    assert sizes["qdot"] == 5 and sizes["target_pos"] == 3 and sizes["obstacle_pos"] == 3
    assert sizes["d_T"] == 1 and sizes["d_O"] == 1
    assert env.observation_space.shape == (21,) and env.action_space.shape == (5,)


def test_ablation_switches_change_the_layout():
    raw = ReachEnv(robot="arm5", observation=ObservationConfig(cos_sin=False))
    assert _sizes(raw)["q:elbow:angle"] == 1 and raw.observation_space.shape == (19,)
    nodist = ReachEnv(robot="arm5", observation=ObservationConfig(distances=False))
    assert "d_T" not in _sizes(nodist) and nodist.observation_space.shape == (19,)
    offset = ReachEnv(robot="arm5", observation=ObservationConfig(target_offset=True))
    assert offset.observation_space.shape == (24,)


def test_obstacle_offset_points_from_the_nearest_arm_point_to_the_centre():
    env = ReachEnv(robot="arm5", observation=ObservationConfig(target_offset=True, obstacle_offset=True))
    assert _sizes(env)["obstacle_offset"] == 3 and env.observation_space.shape == (27,)
    obs, info = env.reset(seed=5)
    for _ in range(3):
        obs, _, _, _, info = env.step(np.array([0.3, -0.2, 0.4, 0.1, -0.3]))
    offset = obs[-3:]
    # the nearest surface point lies d_O from the centre, and the offset ends at the centre
    assert np.linalg.norm(offset) == pytest.approx(info["obstacle_distance"], abs=1e-4)
    assert np.allclose(env.obstacle - offset, env._nearest_arm_point, atol=1e-5)


def test_training_collisions_switch_reaches_the_environment():
    from herd_robosuite.reach.training import TrainConfig
    from herd_robosuite.reach.policy_io import env_from_meta

    on = env_from_meta(TrainConfig(collisions=True).env_kwargs())
    off = env_from_meta(TrainConfig().env_kwargs())
    assert on.collisions and not off.collisions


def test_observation_values_match_the_simulation():
    env = ReachEnv(robot="arm5")
    obs, info = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(np.array([0.5, -0.3, 0.8, 0.4, -0.6]))
    quat = env.data.qpos[:4]
    assert np.allclose(obs[:4], quat, atol=1e-6)
    assert np.linalg.norm(obs[:4]) == pytest.approx(1.0, abs=1e-5)
    elbow = env.data.qpos[4]
    assert np.allclose(obs[4:6], [np.cos(elbow), np.sin(elbow)], atol=1e-6)
    assert np.allclose(obs[8:13], env.data.qvel, atol=1e-5)
    assert np.allclose(obs[13:16], env.target) and np.allclose(obs[16:19], env.obstacle)
    assert obs[19] == pytest.approx(np.linalg.norm(env.fingertip - env.target), abs=1e-6)


def test_ball_joint_rotation_shows_in_the_quaternion():
    """Commanding the shoulder's local z velocity rotates the arm about z: quaternion (cos θ/2, 0, 0, sin θ/2)."""
    env = ReachEnv(robot="arm5", start_noise=0.0, action_mode="velocity")
    env.reset(seed=0)
    for _ in range(10):
        obs, *_ = env.step(np.array([0.0, 0.0, 1.0, 0.0, 0.0]))
    quat = obs[:4]
    theta = 2 * np.arctan2(quat[3], quat[0])
    assert abs(quat[1]) < 1e-3 and abs(quat[2]) < 1e-3
    assert theta == pytest.approx(10 * ARM5.max_joint_speed * ARM5.control_dt, rel=0.1)


def test_velocity_servos_track_the_commanded_speed():
    env = ReachEnv(robot="kinova", action_mode="velocity")
    env.reset(seed=1)
    command = np.array([0.5, -0.5, 0.3, 0.4, -0.2, 0.6, 0.1])
    for _ in range(4):
        env.step(command)
    assert np.allclose(env.data.qvel, command * env.arm.max_joint_speed, atol=0.1)


def test_target_actions_drive_the_joints_to_the_asked_configuration():
    env = ReachEnv(robot="arm5", action_mode="target")
    env.reset(seed=4)
    action = np.array([0.2, -0.3, 0.4, 0.25, -0.5])
    wanted = env.joint_targets(action)
    assert np.allclose(env.joint_targets(np.zeros(5)), env.arm.home_qpos)
    for _ in range(40):
        env.step(action)
    assert np.abs(env.joint_layout.error(wanted, env.data.qpos)).max() < 1e-3
    # unit actions stay within the joint limits
    extreme = env.joint_targets(np.ones(5))
    assert -2.6 <= extreme[4] <= 2.6 and -1.6 <= extreme[5] <= 1.6


def test_obstacle_distance_matches_geometry():
    """d_O for the arm5 capsules equals the point-to-segment distance minus the link radius."""
    env = ReachEnv(robot="arm5", start_noise=0.0)
    env.reset(seed=0)
    centre = np.array([0.14, 0.1, 0.02])  # beside the upper arm, which lies along +x at the home pose
    env.place_obstacle(centre)
    # upper arm: segment (0,0,0)-(0.28,0,0), radius 0.028
    expected = np.linalg.norm(centre - np.array([0.14, 0.0, 0.0])) - 0.028
    assert env.obstacle_distance() == pytest.approx(expected, abs=2e-3)


def test_collisions_switch():
    env = ReachEnv(robot="arm5")
    assert env.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    env.set_collisions(True)
    assert not env.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


def test_goals_inside_the_obstacle_occur():
    env = ReachEnv(robot="arm5", inside_fraction=0.5)
    inside = [env.reset(seed=s)[1]["goal_inside_obstacle"] for s in range(40)]
    assert 5 < sum(inside) < 35


def test_plane_task_keeps_goals_at_shoulder_height():
    env = ReachEnv(robot="kinova", task="plane")
    for seed in range(5):
        env.reset(seed=seed)
        assert env.target[2] == pytest.approx(env.arm.workspace.plane_z)
        assert env.obstacle[2] == pytest.approx(env.arm.workspace.plane_z)


def test_arc_target_moves_along_a_circle():
    env = ReachEnv(robot="arm5", task="arc")
    env.reset(seed=2)
    points = [env.target]
    for _ in range(30):
        env.step(np.zeros(5))
        points.append(env.target)
    points = np.array(points)
    assert np.linalg.norm(points[-1] - points[0]) > 0.02
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert np.allclose(steps, steps[0], rtol=1e-6)  # constant speed along the arc


def test_passes_gymnasium_env_checker():
    check_env(ReachEnv(robot="arm5"), skip_render_check=True)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="unknown robot"):
        ReachEnv(robot="ur5")
    with pytest.raises(ValueError, match="unknown reach task"):
        ReachEnv(task="spiral")
    with pytest.raises(ValueError, match="target_path"):
        ReachEnv().reset(options={"target_path": np.zeros((3, 2))})


def test_robosuite_environment_is_registered_and_shares_the_task():
    import robosuite
    from robosuite.environments.base import REGISTERED_ENVS

    assert "HerdReachKinova" in REGISTERED_ENVS
    env = robosuite.make("HerdReachKinova", robots="Kinova3")
    obs = env.reset()
    state = obs["reach-state"]
    assert state.shape == ReachEnv(robot="kinova").observation_space.shape
    assert np.allclose(state[21:24], env.target) and np.allclose(state[24:27], env.obstacle)
    _, reward, _, info = env.step(np.zeros(7))
    assert reward < 0 and {"R_T", "R_A", "R_O", "R_X", "target_distance"} <= set(info)
    env.close()


def test_minimum_jerk_arcs_move_in_one_bounded_burst():
    from herd_robosuite.tasks.reach import goals

    assert goals.minimum_jerk(np.array([0.0, 0.5, 1.0, 2.0])) == pytest.approx([0.0, 0.5, 1.0, 1.0])
    env = ReachEnv(robot="arm5", task="arc", episode_steps=60, arc_profile="minimum_jerk", max_target_speed=0.6)
    cap = 0.6 * env.arm.control_dt
    peaks = []
    for seed in range(20):
        env.reset(seed=seed)
        steps = np.linalg.norm(np.diff(env._path, axis=0), axis=1)
        moving = np.flatnonzero(steps > 1e-9)
        assert moving.size and np.all(np.diff(moving) == 1)  # one burst: starts, moves, stops
        assert moving[0] <= 60 // 5  # at most a short pause first
        assert steps.max() <= cap * 1.01
        peaks.append(steps.max())
    assert np.median(peaks) > 0.4 * cap  # the fast movements are common, not rare
    with pytest.raises(ValueError, match="arc profile"):
        ReachEnv(task="arc", arc_profile="jerky")
    with pytest.raises(ValueError, match="max_target_speed"):
        ReachEnv(task="arc", max_target_speed=0.0)


def test_target_velocity_is_the_last_steps_motion():
    env = ReachEnv(robot="arm5", observation=ObservationConfig(target_velocity=True), episode_steps=5)
    path = np.array([[0.3, 0.0, 0.0], [0.31, 0.0, 0.0], [0.31, 0.02, 0.0], [0.31, 0.02, 0.0]])
    obs, _ = env.reset(seed=0, options={"target_path": path, "obstacle": np.array([0.0, 0.5, 0.0])})
    assert _sizes(env)["target_velocity"] == 3 and np.allclose(obs[-3:], 0.0)
    for step in range(3):
        obs, *_ = env.step(np.zeros(5))
        assert np.allclose(obs[-3:], (path[step + 1] - path[step]) / env.arm.control_dt, atol=1e-6)

"""HerdDexYCB: robots it runs with, placement, demo-state resets, observations, success logic, gymnasium."""
import numpy as np
import pytest
import robosuite

import herd_robosuite  # noqa: F401
from herd_robosuite.evolution.manager import controller_config, make_env, set_alpha
from herd_robosuite.demos.handscene import QPOS_NAMES, pose_matrix
from herd_robosuite.tasks.dexycb_env import DemoState, quat_angle

SCENE = "008_pudding_box_synthetic"
OBJECT_OBS = {"object_pos": 3, "object_quat": 4, "object_linvel": 3, "object_angvel": 3, "goal_pos": 3, "goal_quat": 4,
              "object_to_goal_pos": 3, "object_to_goal_angle": 1, "palm_pos": 3, "palm_quat": 4, "object_to_palm_pos": 3}


@pytest.fixture(scope="module")
def hand_env():
    env = make_env("HerdDexYCB", "sawyer", 0.0, scene=SCENE)
    yield env
    env.close()


def _xyzw(q):
    return np.array([q[1], q[2], q[3], q[0]])


def test_hand_env_layout_and_start(hand_env):
    env = hand_env
    obs = env.reset()
    assert env.horizon == 200 and env.control_freq == 20
    for key, size in OBJECT_OBS.items():
        assert np.size(obs[key]) == size, key  # robosuite hands a 1-value observable back as a scalar
    assert obs["object-state"].shape == (sum(OBJECT_OBS.values()),)
    start, goal = env.demo_state(0), env.demo_state(-1)
    np.testing.assert_allclose(obs["object_pos"], start.object_pos, atol=1e-9)
    np.testing.assert_allclose(obs["goal_pos"], goal.object_pos, atol=1e-9)
    # The object rests on the table: its lowest point is at the table top.
    model = env.sim.model._model
    geom = [g for g in range(model.ngeom) if model.geom_bodyid[g] == env.object_body_id][0]
    up = env.sim.data._data.geom_xmat[geom].reshape(3, 3)[2]  # world z in the geom's frame
    size = model.geom_size[geom]
    if model.geom_type[geom] == 6:  # box, in whatever orientation it rests
        half_height = float(np.abs(up) @ size)
    else:  # cylinder
        half_height = size[0] * np.sqrt(max(0.0, 1 - up[2] ** 2)) + size[1] * abs(up[2])
    assert abs(obs["object_pos"][2] - half_height - env.table_offset[2]) < 2e-3
    # The goal is a ghost: no geom of its body collides.
    goal_body = env.sim.model.body_name2id(env.goal.root_body)
    goal_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == goal_body]
    assert goal_geoms and all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in goal_geoms)


def test_reset_to_demo_state_puts_the_simulator_there(hand_env):
    env = hand_env
    t = env.num_demo_frames // 2
    state = env.demo_state(t)
    obs = env.reset_to_state(state)
    model, data = env.sim.model._model, env.sim.data._data
    q = np.array([data.qpos[model.joint(f"gripper0_right_{n}").qposadr[0]] for n in QPOS_NAMES])
    np.testing.assert_allclose(q, env.states.hand_qpos[t], atol=1e-12)
    np.testing.assert_allclose(data.xpos[env.object_body_id], state.object_pos, atol=1e-9)
    assert quat_angle(data.xquat[env.object_body_id], state.object_quat_wxyz) < 1e-6
    np.testing.assert_allclose(obs["object_pos"], state.object_pos, atol=1e-9)
    assert env.timestep == 0 and env.success_steps == 0
    # The hand is where the demonstration's hand is, relative to the object: keypoints in the table frame.
    R, p = env.table_to_world[:3, :3], env.table_to_world[:3, 3]
    tips = np.array([data.site_xpos[model.site(f"gripper0_right_{s}").id] for s in ("S_thtip", "S_fftip", "S_mftip", "S_rftip", "S_lftip")])
    np.testing.assert_allclose((tips - p) @ R, env.states.keypoints[t, :5], atol=2e-3)
    with pytest.raises(ValueError, match="hand_qpos"):
        env.reset_to_state(DemoState(np.zeros(5), state.object_pos, state.object_quat_wxyz))


@pytest.mark.parametrize("alpha, frame", [(0.8, 0), (0.5, 60)])
def test_an_episode_from_a_demo_state_does_not_depend_on_the_one_before(alpha, frame):
    """The first step after ``reset_to_state`` is the same on a used env as on a fresh one, bit for bit, so
    a sampler worker's results do not depend on which episodes it ran before (nor a resumed run on that).
    Frame 60 at alpha 0.5 starts inside the object and is backed off it, which must be judged with the
    gripper's and the confinement's joints where the reset puts them, not where the last episode left them."""
    def first_step(history: bool) -> np.ndarray:
        env = make_env("HerdDexYCB", "sawyer", alpha, scene=SCENE)
        try:
            low, high = env.action_spec
            if history:
                env.reset_to_state(0)
                rng = np.random.default_rng(0)
                for _ in range(30):
                    env.step(rng.uniform(low, high))
            env.reset_to_state(frame)
            env.step(0.3 * high)
            data = env.sim.data._data
            return np.concatenate([data.qpos, data.qvel])
        finally:
            env.close()

    assert np.array_equal(first_step(history=False), first_step(history=True))


def test_observations_are_what_they_say(hand_env):
    import mujoco

    env = hand_env
    env.reset_to_state(0)
    low, high = env.action_spec
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, _, _, _ = env.step(rng.uniform(low, high))
    model, data = env.sim.model._model, env.sim.data._data
    body = env.object_body_id
    np.testing.assert_allclose(obs["object_pos"], data.xpos[body], atol=1e-6)  # observables are float32-rounded
    np.testing.assert_allclose(obs["object_quat"], _xyzw(data.xquat[body]), atol=1e-6)  # observables are float32-rounded
    vel = np.zeros(6)
    mujoco.mj_forward(model, data)  # cvel of the state after the last substep (positions unchanged)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    np.testing.assert_allclose(obs["object_angvel"], vel[:3], atol=1e-6)  # observables are float32-rounded
    np.testing.assert_allclose(obs["object_linvel"], vel[3:], atol=1e-6)  # observables are float32-rounded
    palm = model.body("gripper0_right_palm").id
    np.testing.assert_allclose(obs["palm_pos"], data.xpos[palm], atol=1e-6)  # observables are float32-rounded
    np.testing.assert_allclose(obs["object_to_palm_pos"], data.xpos[palm] - data.xpos[body], atol=1e-6)  # observables are float32-rounded
    np.testing.assert_allclose(obs["object_to_goal_pos"], env.goal_pos - data.xpos[body], atol=1e-6)  # observables are float32-rounded
    goal_body = env.sim.model.body_name2id(env.goal.root_body)
    np.testing.assert_allclose(obs["goal_pos"], data.xpos[goal_body], atol=1e-6)  # observables are float32-rounded
    assert float(obs["object_to_goal_angle"]) == pytest.approx(quat_angle(data.xquat[body], data.xquat[goal_body]), abs=1e-6)


def test_success_criterion_counts_steps_at_the_goal(hand_env):
    env = hand_env
    goal = DemoState(env.demo_state(-1).hand_qpos, env.goal_pos.copy(), env.goal_quat.copy())
    env.reset_to_state(0)
    _, reward, _, info = env.step(env.demo_action(0))
    assert not info["success"] and reward == 0.0 and info["success_steps"] == 0
    env.reset_to_state(goal)
    assert env.object_at_goal()
    _, reward, _, info = env.step(env.hand_action(goal.hand_qpos))  # one step (50 ms) from the goal: still there
    assert info["success"] and reward == 1.0 and info["success_steps"] == 1 and not info["episode_success"]
    # Off the goal in orientation only, then in position only: not at the goal.
    env.reset_to_state(goal)
    turned = np.array([np.cos(0.4), 0.0, 0.0, np.sin(0.4)])  # 0.8 rad about z
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mulQuat(q, turned, env.goal_quat)
    env.sim.data._data.qpos[env._object_qpos.start + 3: env._object_qpos.stop] = q
    env.sim.forward()
    assert not env.object_at_goal()
    env.sim.data._data.qpos[env._object_qpos.start + 3: env._object_qpos.stop] = env.goal_quat
    env.sim.data._data.qpos[env._object_qpos.start: env._object_qpos.start + 3] = env.goal_pos + [0.06, 0, 0]
    env.sim.forward()
    assert not env.object_at_goal()
    env.success_steps = env.success_steps_required - 1
    assert not env.episode_success
    env.success_steps += 1
    assert env.episode_success


def test_evolving_robot_at_half_alpha_same_sizes(hand_env):
    obs0 = hand_env.reset()
    env = make_env("HerdDexYCB", "sawyer", 0.5, scene=SCENE)  # sizes are per target (Jaco has more sync joints)
    obs = env.reset()
    assert env.action_dim == hand_env.action_dim
    for key in list(OBJECT_OBS) + ["robot0_proprio-state"]:
        assert np.shape(obs[key]) == np.shape(obs0[key]), key
    _, _, _, info = env.step(np.zeros(env.action_dim))
    assert "success" in info and "episode_success" in info
    set_alpha(env, np.ones(len(env.herd_alpha)) * 0.2)
    env.reset_to_state(3)
    env.close()


def test_stock_robot_runs_and_refuses_hand_states():
    env = robosuite.make("HerdDexYCB", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                         use_camera_obs=False)
    obs = env.reset()
    assert obs["object-state"].shape == (sum(OBJECT_OBS.values()),)
    site = env.robots[0].gripper["right"].important_sites["grip_site"]
    np.testing.assert_allclose(obs["palm_pos"], env.sim.data.site_xpos[env.sim.model.site_name2id(site)])
    env.step(np.zeros(env.action_dim))
    with pytest.raises(ValueError, match="herd robot"):
        env.reset_to_state(0)
    env.close()


def test_a_demo_in_another_hand_orientation_gets_a_level_table_and_keeps_its_mount():
    """Upright demos are placed exactly as the robots hold the mount; a turned one is levelled (tests/test_side_approach.py)."""
    from herd_robosuite.models.robots import forearm_length, mount_home_pose
    from herd_robosuite.tasks.dexycb_env import tilt_of
    from herd_robosuite.tasks.scenes import get_scene

    env = make_env("HerdDexYCB", "sawyer", 0.0, scene=SCENE)
    home = env.base_to_world @ pose_matrix(*mount_home_pose(type(env.robots[0].robot_model), forearm_length("sawyer", 0.0)))
    assert np.array_equal(env.mount0_to_world, home)  # not levelled: the shipped demos hold the robots' mount
    env.close()
    states = get_scene(SCENE).load_states()
    states.mount_quat_wxyz = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])  # forearm horizontal
    env = make_env("HerdDexYCB", "sawyer", 0.0, scene=SCENE, states=states)
    assert tilt_of(env.table_to_world) < 1e-9
    mount_in_table = np.linalg.inv(env.table_to_world) @ env.mount0_to_world
    np.testing.assert_allclose(mount_in_table[:3, :3], pose_matrix(np.zeros(3), states.mount_quat_wxyz)[:3, :3], atol=1e-9)
    env.close()


def test_poor_fits_are_refused_unless_accepted():
    """The shipped fits are good; a fit 12 mm off, or 2 cm^3 inside the object in one frame, is refused."""
    from herd_robosuite.tasks.scenes import get_scene, list_scenes

    for scene in list_scenes():
        assert scene.load_states().fit_quality()["quality"] == "good", scene.name
    good = get_scene(SCENE).load_states()
    for key, value in (("keypoint_err_m", 0.012), ("penetration_m3", 2e-6)):
        states = get_scene(SCENE).load_states()
        states.extras[key] = states.extras[key].copy()
        states.extras[key][3] = value * (states.num_frames if key == "keypoint_err_m" else 1)
        quality = states.fit_quality()
        assert quality["quality"] == "poor" and len(quality["problems"]) == 1, quality
        with pytest.raises(ValueError, match="poor fit"):
            robosuite.make("HerdDexYCB", robots="Panda", scene=SCENE, states=states, has_renderer=False,
                           has_offscreen_renderer=False, use_camera_obs=False)
    env = robosuite.make("HerdDexYCB", robots="Panda", scene=SCENE, states=states, accept_poor_fit=True,
                         has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False)
    env.close()
    assert good.fit_quality()["problems"] == []


def test_gymnasium_checker_on_herd_dexycb():
    from gymnasium.utils.env_checker import check_env

    from herd_robosuite.learning.gym_adapter import make_gym_env

    env = make_gym_env("HerdDexYCB", robots="HerdSawyer", controller_configs=controller_config("sawyer"),
                       hard_reset=False, initialization_noise=None)
    check_env(env, skip_render_check=True)
    _, info = env.reset(seed=1)
    assert "success" in info
    env.close()


@pytest.mark.slow
def test_replay_runs_on_every_scene():
    from herd_robosuite.bench.tasks import replay_all

    result = replay_all()
    assert len(result) == 5 and all({"success", "success_steps", "max_lift_m"} <= set(r) for r in result.values())


def test_bench_targets_share_one_bench_parser():
    from herd_robosuite.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["bench", "models", "--quick", "--json"]).bench_target == "models"
    args = parser.parse_args(["bench", "tasks", "--quick", "--json"])
    assert args.bench_target == "tasks" and args.quick and args.json and not args.rerun_ik


def test_ik_figures_read_the_shipped_demos():
    from herd_robosuite.bench.tasks import ik_figures

    figures = ik_figures()
    assert set(figures["ik_keypoint_err_mm_per_scene"]) == {
        "005_tomato_soup_can_synthetic", "008_pudding_box_synthetic", "009_gelatin_box_synthetic",
        "010_potted_meat_can_synthetic", "061_foam_brick_synthetic"}
    assert 0 < figures["ik_keypoint_err_mm"] < 50 and figures["ik_s_per_frame"] > 0

"""Continuity along alpha: demonstration states on every robot, a free arm that holds still, idle parts held neutral."""
import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation
from robosuite.models.robots import Jaco, Sawyer

from herd_robosuite.evolution.manager import make_env, set_alpha
from herd_robosuite.learning.hand_task import HandTaskFactory
from herd_robosuite.learning.idle import IdleParts
from herd_robosuite.learning.npg import NPG
from herd_robosuite.learning.baseline import ValueBaseline
from herd_robosuite.learning.policies import GaussianMLPPolicy
from herd_robosuite.models.robots import _arm_kinematics, arm_start_qpos, forearm_length
from herd_robosuite.models.space import load_space
from herd_robosuite.demos.handscene import pose_matrix
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.dexycb_env import quat_angle

SCENE = "008_pudding_box_synthetic"
ALPHAS = (0.0, 0.01, 0.05, 0.2, 0.5, 0.8, 1.0)


@pytest.fixture(scope="module", params=["sawyer", "jaco"])
def task_env(request):
    env = make_env("HerdDexYCB", request.param, 0.0, scene=SCENE)
    yield env
    env.close()


def _palm(env):
    pos, quat = env._palm_pose()
    return pos.copy(), quat.copy()


@pytest.mark.parametrize("frame", [0, 40])
def test_a_demonstration_state_puts_the_palm_on_the_grasp_path_and_the_joints_in_range_on_every_robot(task_env, frame):
    """From the hand (alpha 0) to the gripper (alpha 1): the palm where the grasp correspondence's
    fraction mean(alpha) puts the hand's palm, within 1 mm and 1 degree; every joint in range."""
    env = task_env
    set_alpha(env, 0.0)
    env.reset_to_state(frame)
    hand_palm = pose_matrix(*_palm(env))
    demo = env.demo_state(frame).hand_qpos
    model, data = env.sim.model._model, env.sim.data._data
    for alpha in ALPHAS:
        set_alpha(env, alpha)
        env.reset_to_state(frame)
        pos, quat = _palm(env)
        expected = hand_palm @ demo_states.correspondence_at(env.grasp_correspondence_at(frame), alpha)
        # on the grasp path, or (a frame closing in, between hand and gripper) backed straight off the object
        away = expected[:3, 3] - env.demo_state(frame).object_pos
        offset = pos - expected[:3, 3]
        along = float(offset @ away / np.linalg.norm(away))
        assert np.linalg.norm(offset - along * away / np.linalg.norm(away)) < 1e-3, alpha
        assert -1e-3 < along < (0.061 if 0 < alpha < 1 and env.grasp_closing(frame) > 0 else 1e-3), alpha
        assert np.rad2deg(quat_angle(quat, Rotation.from_matrix(expected[:3, :3]).as_quat(scalar_first=True))) < 1.0, alpha
        lo, hi = model.jnt_range[env._hand_joints].T
        hand = data.qpos[env._hand_qpos]
        assert np.all(hand >= lo - 1e-12) and np.all(hand <= hi + 1e-12), alpha
        inside = (demo >= lo) & (demo <= hi)
        np.testing.assert_array_equal(hand[inside], demo[inside])  # the demonstration's value where the range allows
        np.testing.assert_array_equal(hand[~inside], np.clip(demo, lo, hi)[~inside])  # else its nearest limit
    set_alpha(env, 0.0)


def test_on_the_hand_the_arm_starts_where_it_always_did(task_env):
    set_alpha(task_env, 0.0)
    task_env.reset_to_state(0)
    robot = task_env.robots[0]
    np.testing.assert_allclose(task_env.sim.data.qpos[robot._ref_joint_pos_indexes], robot.init_qpos, atol=1e-9)


def test_the_arm_controller_tracks_the_space_s_site_and_the_control_site_is_the_grip_site_at_alpha_1(task_env):
    env = task_env
    set_alpha(env, 1.0)
    env.reset_to_state(0)
    model, data = env.sim.model, env.sim.data
    controller = env.robots[0].part_controllers["right"]
    assert controller.ref_name == "gripper0_right_" + load_space(env.herd_target).arm_control_site
    assert load_space("sawyer").arm_control_site == "control_site"
    control = model.site_name2id("gripper0_right_control_site")
    grip = model.site_name2id("gripper0_right_grip_site")
    # equal up to the frozen joints' width (1e-6 m or rad) in which the reset leaves the hand
    np.testing.assert_allclose(data.site_xpos[control], data.site_xpos[grip], atol=1e-5)
    np.testing.assert_allclose(data.site_xmat[control], data.site_xmat[grip], atol=1e-5)
    set_alpha(env, 0.0)


def _start_holding(env, alpha_text: str):
    """Reset frame 0 at ``alpha_text`` and return the action that holds the hand with the neutral grip."""
    set_alpha(env, load_space(env.herd_target).parse_alpha(alpha_text))
    env.reset_to_state(0)
    action = env.hand_action(env.sim.data.ctrl[env._hand_actuators])
    action[-1] = env.robots[0].gripper["right"].neutral_grip
    return action


@pytest.mark.parametrize("alpha_text", ["0", "elbow=0.05"])
def test_the_arm_holds_still_under_the_neutral_action(task_env, alpha_text):
    """Welded on the hand (alpha 0) and freed (elbow 0.05: the confinement box is open, 7.5 cm):
    neither the hand's weight nor a joint limit moves the arm."""
    env = task_env
    action = _start_holding(env, alpha_text)
    start = env.sim.data.xpos[env._eef_body_id].copy()
    arm = env.robots[0]._ref_joint_vel_indexes
    for _ in range(20):
        env.step(action)
    assert np.linalg.norm(env.sim.data.xpos[env._eef_body_id] - start) < 5e-3
    assert np.abs(env.sim.data.qvel[arm]).max() < 0.05
    set_alpha(env, 0.0)


@pytest.mark.parametrize("stock", [Sawyer, Jaco])
def test_the_arm_starts_inside_its_joint_limits_for_every_forearm(stock):
    """From the hand's forearm (0.43 m) to none (the gripper): every start joint clear of its limits."""
    model, _ = _arm_kinematics(stock)
    lo, hi = model.jnt_range[: model.nq].T
    limited = model.jnt_limited[: model.nq].astype(bool)
    for length in np.linspace(0.0, forearm_length(stock.__name__.lower(), 0.0), 12):
        q = arm_start_qpos(stock, float(length))
        assert np.all((q[limited] >= lo[limited] + 0.019) & (q[limited] <= hi[limited] - 0.019)), (stock, length)


def test_the_neutral_grip_holds_the_synchronised_joints_as_they_open(task_env):
    """Half-way open, the synchronised servos under the neutral grip stay at their frozen value (within 2 % of the range)."""
    env = task_env
    space = load_space(env.herd_target)
    group = "synchronised_joints" if "synchronised_joints" in space.parameter_groups() else "finger_joint_ranges"
    action = _start_holding(env, f"{group}=0.5")
    model, data = env.sim.model._model, env.sim.data._data
    prefix = env.robots[0].gripper["right"].naming_prefix
    specs = {s["name"]: s for f in space.fingers.values() for s in f["sync"]}
    for name, spec in specs.items():
        data.qpos[model.joint(prefix + name).qposadr[0]] = spec["frozen"]
    for _ in range(10):
        env.step(action)
    for name, spec in specs.items():
        if "ctrlrange" in spec:  # the actuated ones; their distal partners follow the coupling
            joint = model.joint(prefix + name)
            assert abs(data.qpos[joint.qposadr[0]] - spec["frozen"]) < 0.02 * np.ptp(model.jnt_range[joint.id]), name
    set_alpha(env, 0.0)


def test_idle_parts_of_the_hand_and_of_a_freed_robot():
    hand = HandTaskFactory(scene=SCENE, robot="hand")()
    try:
        idle = hand.idle_parts()
        groups = hand.action_groups()
        assert idle.action_indices == list(range(groups["arm"].start, groups["arm"].stop)) + [groups["grip"].start]
        slices = hand.observable_slices()
        assert load_space("sawyer").arm_readings_idle_when_confined
        for name in ("robot0_joint_pos", "robot0_joint_vel", "robot0_eef_quat"):
            assert set(range(slices[name].start, slices[name].stop)) <= set(idle.observations)
        assert not set(range(slices["object_pos"].start, slices["object_pos"].stop)) & set(idle.observations)
    finally:
        hand.close()
    freed = HandTaskFactory(scene=SCENE, robot="herd", alpha=0.05)()
    try:
        assert not freed.idle_parts()
    finally:
        freed.close()


def _policy(seed=0):
    return GaussianMLPPolicy(6, 3, hidden_sizes=(8,), init_log_std=-0.5, seed=seed)


def test_neutralise_zeroes_idle_rows_and_columns_and_the_mask_holds_them_in_npg():
    idle = IdleParts(actions=((0, 0.0), (2, -0.3)), observations=(1, 4))
    policy = _policy()
    idle.neutralise(policy)
    assert idle.is_neutral(policy)
    obs = torch.randn(5, 6, dtype=torch.float64)
    mean = policy(obs).detach()
    np.testing.assert_allclose(mean[:, 0], 0.0)
    np.testing.assert_allclose(mean[:, 2], -0.3)
    moved = obs.clone()
    moved[:, [1, 4]] += 100.0  # an idle observation changing changes nothing
    np.testing.assert_allclose(policy(moved).detach(), mean)

    class Ep:  # a batch of random episodes whose return depends on the idle actions
        def __init__(self, rng):
            self.obs = rng.standard_normal((20, 6))
            self.actions = rng.standard_normal((20, 3))
            self.rewards = self.actions[:, 0] + self.actions[:, 2] + self.actions[:, 1]
            self.start_timestep, self.terminated, self.final_obs = 0, True, self.obs[-1]

    rng = np.random.default_rng(0)
    before = policy.flat_parameters()
    mask = idle.parameter_mask(policy)
    npg = NPG(policy, ValueBaseline(6, hidden_sizes=(8,), seed=0), step_size=0.05, parameter_mask=mask)
    npg.update([Ep(rng) for _ in range(4)])
    after = policy.flat_parameters()
    assert torch.all(after[mask == 0] == before[mask == 0])
    assert torch.any(after[mask == 1] != before[mask == 1])  # the free parameters did learn
    assert idle.is_neutral(policy)


def test_idle_actions_stay_neutral_through_expert_training(tmp_path):
    """A few iterations of the expert's training on the hand: the arm's and the grip's outputs stay neutral."""
    from herd_robosuite.learning.expert import train_expert
    from herd_robosuite.learning.policies import load_policy

    summary = train_expert(SCENE, str(tmp_path / "run"), iterations=2, episodes=2, step_size=0.1, workers=1,
                           progress=False)
    policy = load_policy(summary["policy"])
    env = HandTaskFactory(scene=SCENE, robot="hand")()
    try:
        idle = env.idle_parts()
    finally:
        env.close()
    assert idle and idle.is_neutral(policy)


def test_the_sensitivity_table_s_command_on_one_cell():
    """``herd evaluate --robot herd --alpha elbow=0.05``: the shipped Sawyer expert, the arm freed 5 %, still succeeds."""
    import json
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "evaluate", "--scene", SCENE, "--robot", "herd",
                          "--target", "sawyer", "--alpha", "elbow=0.05", "--episodes", "1", "--workers", "1", "--json"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result["success"] == 1.0 and result["robot"] == "herd"
    bad = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "evaluate", "--scene", SCENE, "--robot", "herd",
                          "--alpha", "elbows=0.05", "--episodes", "1"], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and bad.stderr.startswith("herd: error:") and "elbows" in bad.stderr

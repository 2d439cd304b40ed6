"""The stock-robot adapter: robosuite's stock Sawyer/Jaco with the alpha = 1 robot's observation and action."""
import mujoco
import numpy as np
import pytest

from herd_robosuite.learning.hand_task import HandTaskFactory

SCENE = "008_pudding_box_synthetic"
TOL = 1e-5  # m, rad: the frozen joints' width
# Joint accelerations are not part of the state: they come out of the last constraint solve, where the
# alpha = 1 robot's frozen hand joints, clipped against their limits, add forces the stock robot has not.
NOT_STATE = ("robot0_joint_acc",)


@pytest.fixture(scope="module", params=["sawyer", "jaco"])
def pair(request):
    target = request.param
    herd = HandTaskFactory(scene=SCENE, robot="herd", target=target, alpha=1.0)()
    stock = HandTaskFactory(scene=SCENE, robot=target.capitalize(), target=target, interface="herd")()
    yield target, herd, stock
    herd.close()
    stock.close()


def _compare(herd, obs_herd, obs_stock):
    for name, where in herd.observable_slices().items():
        if name not in NOT_STATE:
            np.testing.assert_allclose(obs_stock[where], obs_herd[where], atol=TOL, err_msg=name)
    np.testing.assert_allclose(obs_stock[-30:], obs_herd[-30:], atol=TOL, err_msg="hand_servo_targets")


def test_the_adapter_observes_what_the_alpha_1_robot_observes(pair):
    target, herd, stock = pair
    assert stock.observation_layout == herd.observation_layout
    assert stock.observation_space.shape == herd.observation_space.shape
    assert stock.action_space.shape == herd.action_space.shape
    for frame in (0, 30):
        obs_herd, _ = herd.reset_to_state(frame)
        obs_stock, _ = stock.reset_to_state(frame)
        _compare(herd, obs_herd, obs_stock)


def test_the_grip_command_gives_the_stock_servos_the_alpha_1_servos_targets(pair):
    target, herd, stock = pair
    herd.reset_to_state(0)
    stock.reset_to_state(0)
    h_env, s_env = herd.env, stock.env
    sync = [a for a in h_env.robots[0].gripper["right"].actuators if "sync" in a]
    for grip in (-1.0, -0.3, 0.4, 1.0):
        action = np.zeros(herd.action_space.shape)
        action[-1] = grip
        herd.step(action)
        stock.step(action)
        herd_ctrl = sorted(h_env.sim.data.ctrl[[h_env.sim.model.actuator_name2id(a) for a in sync]])
        stock_ctrl = sorted(s_env.sim.data.ctrl[s_env.robots[0]._ref_joint_gripper_actuator_indexes["right"]])
        np.testing.assert_allclose(stock_ctrl, herd_ctrl, atol=1e-9)


def test_the_stock_robot_moves_as_the_alpha_1_robot_under_the_same_actions(pair):
    """Arm and fingers together, 40 steps of random actions: the observations stay together.

    The actions start right above the object. The alpha = 1 Jaco's collision geoms are
    boxes fitted to the stock gripper's meshes, so touching the object pushes the two
    apart by millimetres; its dynamics are compared with contacts off in both.
    """
    target, herd, stock = pair
    models = [env.sim.model._model for env in (herd.env, stock.env)]
    flags = [m.opt.disableflags for m in models]
    if target == "jaco":
        for m in models:
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    try:
        obs_herd, _ = herd.reset_to_state(0)
        obs_stock, _ = stock.reset_to_state(0)
        rng = np.random.default_rng(0)
        for _ in range(40):
            action = 0.3 * rng.uniform(-1, 1, herd.action_space.shape)
            obs_herd, *_ = herd.step(action)
            obs_stock, *_ = stock.step(action)
    finally:
        for m, f in zip(models, flags):
            m.opt.disableflags = f
    slices = herd.observable_slices()
    for name in ("robot0_eef_pos", "palm_pos") + (("object_pos",) if target == "sawyer" else ()):
        np.testing.assert_allclose(obs_stock[slices[name]], obs_herd[slices[name]], atol=2e-3, err_msg=name)
    np.testing.assert_allclose(obs_stock[slices["robot0_gripper_qpos"]], obs_herd[slices["robot0_gripper_qpos"]],
                               atol=1e-3)


def test_herd_evaluate_runs_a_herd_policy_on_the_stock_robot(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "evaluate", "--scene", SCENE, "--robot", "Sawyer",
                          "--episodes", "1", "--workers", "1", "--json"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["robot"] == "Sawyer" and result["episodes"] == 1 and result["start_frame"] == 0
    wrong = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "evaluate", "--scene", SCENE, "--robot", "Jaco",
                            "--episodes", "1", "--json"], capture_output=True, text=True, timeout=600)
    assert wrong.returncode == 2 and wrong.stderr.startswith("herd: error:") and "--target jaco" in wrong.stderr

"""robosuite's arm controllers on the evolving robots: every one that drives the stock arm drives its herd arm.

The herd robots are robosuite robots (``HerdSawyer``, ``HerdJaco``) whose arm is
the stock arm, so an arm controller is the stock arm's controller acting on the
hand's control site. ``IK_POSE`` admits robots by name; the herd arm is told its
stock arm's name, so it works wherever the stock arm works (Sawyer; robosuite
refuses Jaco for both). ``JOINT_VELOCITY`` fails on the stock arms too, in
robosuite 1.5's own code (its controller assigns a read-only property).
"""
import copy

import numpy as np
import pytest
import robosuite
from robosuite.controllers import load_composite_controller_config, load_part_controller_config

from herd_robosuite.evolution.manager import STOCK, make_env

ARM_CONTROLLERS = ("JOINT_POSITION", "JOINT_VELOCITY", "JOINT_TORQUE", "OSC_POSITION", "OSC_POSE", "IK_POSE")
STEPS = 10


def _config(target: str, kind: str) -> dict:
    """The stock arm's composite controller with its arm part replaced by ``kind`` (gripper part kept)."""
    config = copy.deepcopy(load_composite_controller_config(robot=STOCK[target][0]))
    part = load_part_controller_config(default_controller=kind)
    part["gripper"] = config["body_parts"]["right"]["gripper"]
    config["body_parts"]["right"] = part
    return config


def _build(target: str, kind: str, robot):
    """Lift with the stock arm (``robot="stock"``) or the herd robot at alpha ``robot``; the error if it refuses."""
    try:
        if robot == "stock":
            return robosuite.make("Lift", robots=STOCK[target][0], controller_configs=_config(target, kind),
                                  has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                                  initialization_noise=None), None
        return make_env("Lift", target=target, alpha=robot, controller_configs=_config(target, kind)), None
    except (AssertionError, AttributeError) as err:
        return None, err


def _drive(env, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hold an arm command (the rest of the action zero) for STEPS steps: the control site's and joints' motion."""
    robot = env.robots[0]
    site = env.sim.model.site_name2id(robot.part_controllers["right"].ref_name)
    joints = robot._ref_joint_pos_indexes
    site0, q0 = env.sim.data.site_xpos[site].copy(), env.sim.data.qpos[joints].copy()
    action = np.zeros(env.action_dim)
    action[: len(command)] = command
    for _ in range(STEPS):
        env.step(action)
    assert np.all(np.isfinite(env.sim.data.qpos))
    return env.sim.data.site_xpos[site] - site0, env.sim.data.qpos[joints] - q0


@pytest.mark.parametrize("kind", ARM_CONTROLLERS)
@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_every_arm_controller_of_the_stock_arm_drives_the_herd_arm(target, kind):
    stock, refused = _build(target, kind, "stock")
    for alpha in (0.5, 0.8):
        env, err = _build(target, kind, alpha)
        if refused is not None:  # robosuite refuses the stock arm: the herd arm is refused the same way
            assert env is None and type(err) is type(refused) and str(err).split("Inputted")[0] == \
                str(refused).split("Inputted")[0], (refused, err)
            continue
        assert env is not None, f"{kind} drives the stock {target} arm but not the herd arm at {alpha}: {err}"
        arm_dim = env.robots[0].part_controllers["right"].control_dim
        assert env.robots[0].part_controllers["right"].ref_name.endswith("control_site")
        env.reset()
        _, moved = _drive(env, np.full(arm_dim, 0.05))
        assert np.abs(moved).max() > 1e-4  # the arm follows the command
        env.close()
    if stock is not None:
        stock.close()


@pytest.mark.parametrize("kind", ["OSC_POSITION", "OSC_POSE"])
def test_an_operational_space_command_moves_the_herd_arm_as_it_moves_the_stock_arm(kind):
    """+x for half a second: the herd Sawyer's control site goes where the stock Sawyer's grip site goes."""
    motion = {}
    for robot in ("stock", 0.5, 0.8):
        env, err = _build("sawyer", kind, robot)
        assert env is not None, err
        env.reset()
        motion[robot], _ = _drive(env, np.array([1.0, 0.0, 0.0]))
        env.close()
    assert motion["stock"][0] > 0.05
    for alpha in (0.5, 0.8):
        assert np.abs(motion[alpha] - motion["stock"]).max() < 0.005, (alpha, motion)


def test_joint_velocity_fails_on_the_stock_arm_too():
    """robosuite 1.5's JOINT_VELOCITY controller assigns its read-only torque_compensation property."""
    env, err = _build("sawyer", "JOINT_VELOCITY", "stock")
    assert env is None and isinstance(err, AttributeError) and "torque_compensation" in str(err)

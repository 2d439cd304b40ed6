"""The obstacle shield: real physics, an arm driven straight at the obstacle."""
import herd_robosuite  # noqa: F401  (first: it picks MuJoCo's offscreen GL before mujoco is imported)
import mujoco
import numpy as np
import pytest

from herd_robosuite.reach.shield import ObstacleShield, ShieldConfig
from herd_robosuite.tasks.reach.env import ReachEnv


def _charge(env: ReachEnv, shield: ObstacleShield | None, steps: int = 25) -> float:
    """Drive the fingertip at full speed through the obstacle's centre; the run's minimum clearance."""
    model, data = env.model, env.data
    site = model.site(env.arm.fingertip_site).id
    jacp = np.zeros((3, model.nv))
    clearance = env.obstacle_distance()
    for _ in range(steps):
        mujoco.mj_jacSite(model, data, jacp, None, site)
        offset = env.obstacle - env.fingertip
        toward = offset + 0.1 * offset / np.linalg.norm(offset)  # aim 10 cm past the centre: never stop short
        velocity = np.linalg.lstsq(jacp, toward, rcond=None)[0]
        action = velocity / np.abs(velocity).max()
        if shield is not None:
            action = shield.filter(action)
        _, _, _, _, info = env.step(action)
        clearance = min(clearance, info["obstacle_distance"])
    return clearance


def _scene(robot: str, distance: float) -> ReachEnv:
    env = ReachEnv(robot=robot, start_noise=0.0, episode_steps=200)
    env.reset(seed=0)
    home = env.fingertip
    outward = (home - np.asarray(env.arm.workspace.shoulder)) / np.linalg.norm(home - env.arm.workspace.shoulder)
    sideways = np.cross(outward, [0.0, 0.0, 1.0])
    env.place_obstacle(home + distance * sideways / np.linalg.norm(sideways))
    mujoco.mj_forward(env.model, env.data)
    return env


@pytest.mark.parametrize("robot", ["arm5", "kinova"])
def test_the_shield_stops_an_arm_charging_at_the_obstacle(robot):
    radius = ReachEnv(robot=robot).arm.obstacle_radius
    unshielded = _charge(_scene(robot, 0.15), None)
    assert unshielded < radius - 0.01, "the charge must reach into the obstacle without the shield"
    config = ShieldConfig()
    env = _scene(robot, 0.15)
    shield = ObstacleShield(env, config)
    shielded = _charge(env, shield)
    assert shield.interventions > 0
    # held outside the sphere, up to a millimetre of linearisation error on the margin
    assert shielded >= radius + config.margin - 0.001, (unshielded, shielded)


def test_far_from_the_obstacle_the_action_passes_unchanged():
    env = ReachEnv(robot="arm5", start_noise=0.0)
    env.reset(seed=0)
    env.place_obstacle(env.fingertip + np.array([0.0, 0.0, 0.5]))
    shield = ObstacleShield(env)
    action = np.array([0.5, -0.3, 0.2, 0.9, -1.0])
    assert np.array_equal(shield.filter(action), action)
    assert shield.interventions == 0


def test_the_filtered_action_stays_in_the_action_box():
    env = _scene("arm5", 0.06)
    shield = ObstacleShield(env)
    for action in np.random.default_rng(0).uniform(-1, 1, size=(10, 5)):
        filtered = shield.filter(action)
        assert filtered.shape == (5,) and np.all(np.abs(filtered) <= 1.0)
        env.step(filtered)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="margin"):
        ShieldConfig(margin=-0.01)
    with pytest.raises(ValueError, match="influence"):
        ShieldConfig(margin=0.05, influence=0.02)
    with pytest.raises(ValueError, match="rate"):
        ShieldConfig(rate=0.0)
    with pytest.raises(ValueError, match="brake_steps"):
        ShieldConfig(brake_steps=0)
    with pytest.raises(ValueError, match="velocity"):
        ObstacleShield(ReachEnv(robot="arm5", action_mode="target"))


def test_the_shipped_arm5_follow_policy_keeps_off_the_obstacle_only_with_the_shield(mocap_dir):
    from herd_robosuite.reach import mocap
    from herd_robosuite.commands.reach import shipped_policy
    from herd_robosuite.reach.evaluation import follow
    from herd_robosuite.reach.policy_io import ReachPolicy

    policy = ReachPolicy(shipped_policy("arm5", task="arc"))
    arm = policy.make_env().arm
    traj = mocap.hand_trajectory(mocap_dir / "vicon_upper_limb_box.c3d", "Daphnee:WRIST", 1 / arm.control_dt,
                                 arm.workspace.follow_centre, arm.workspace.follow_half_extent)
    alone = follow(policy, traj["mapped"])["figures"]
    result = follow(policy, traj["mapped"], shield=ShieldConfig())
    shielded = result["figures"]
    assert alone["obstacle_penetrated"] and not shielded["obstacle_penetrated"]
    assert shielded["obstacle"] == alone["obstacle"] and shielded["shield_interventions"] > 0
    assert len(result["shielded"]) == len(result["clearance"])
    assert result["shielded"].sum() == shielded["shield_interventions"]

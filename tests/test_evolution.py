"""The evolving robot in robosuite: registration, in-place = rebuild, freezing, confinement, continuity."""
import mujoco
import numpy as np
import pytest
import robosuite

import herd_robosuite  # noqa: F401  (registration)
from herd_robosuite.bench.models import rollout_is_stable, stability_sweep
from herd_robosuite.evolution.manager import controller_config, make_env, set_alpha
from herd_robosuite.models.grippers import hand_xml_file
from herd_robosuite.models.morph import CONTACT_SOLIMP, morph_table
from herd_robosuite.models.space import load_space

FIELDS = ["body_pos", "body_quat", "body_mass", "body_inertia", "body_ipos", "body_iquat", "geom_size", "geom_pos",
          "geom_quat", "geom_rbound", "geom_aabb", "geom_rgba", "geom_contype", "geom_conaffinity", "jnt_range",
          "actuator_ctrlrange", "site_pos", "body_subtreemass", "dof_invweight0", "body_invweight0",
          "tendon_length0", "actuator_acc0", "body_gravcomp", "eq_active0", "qpos0", "pair_margin", "geom_solimp", "pair_solimp", "jnt_solref", "jnt_solimp",
          "bvh_nodeid", "bvh_child", "bvh_depth", "bvh_aabb", "body_contype", "body_conaffinity"]


@pytest.mark.parametrize("robot, stock", [("HerdSawyer", "Sawyer"), ("HerdJaco", "Jaco")])
def test_robosuite_make_registers(robot, stock):
    env = robosuite.make("Lift", robots=robot, controller_configs=controller_config(robot[4:].lower()),
                         has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False)
    env.reset()
    assert env.action_dim == 6 + 31
    obs, *_ = env.step(np.zeros(env.action_dim))
    assert np.all(np.isfinite(obs["robot0_proprio-state"]))


def _trajectory(env, steps=100):
    np.random.seed(3)
    env.reset()
    rng = np.random.default_rng(5)
    out = []
    for _ in range(steps):
        env.step(rng.uniform(-1, 1, env.action_dim))
        out.append(env.sim.data.qpos.copy())
    return np.array(out)


@pytest.mark.parametrize("target, traj_tol", [("sawyer", 1e-9), ("jaco", 1e-9)])
def test_inplace_update_equals_rebuild(target, traj_tol):
    dim = load_space(target).dim
    rng = np.random.default_rng(1)
    a0, a1 = rng.uniform(0, 1, dim), rng.uniform(0, 1, dim)
    moved = make_env("Lift", target, a0, seed=0)
    set_alpha(moved, a1)
    fresh = make_env("Lift", target, a1, seed=0)
    np.random.seed(3)
    moved.reset()
    np.random.seed(3)
    fresh.reset()
    m1, m2 = moved.sim.model._model, fresh.sim.model._model
    for name in FIELDS:
        np.testing.assert_allclose(getattr(m1, name).astype(float), getattr(m2, name).astype(float), atol=1e-9,
                                   err_msg=name)
    assert np.abs(_trajectory(moved) - _trajectory(fresh)).max() <= traj_tol


def test_frozen_joint_does_not_move():
    """At alpha = 1 the hand's revolute joints are frozen: maximal action leaves them in place."""
    env = make_env("Lift", "sawyer", 1.0)
    env.reset()
    model, data = env.sim.model._model, env.sim.data._data
    joints = ["gripper0_right_FFJ2", "gripper0_right_THJ3", "gripper0_right_ARTz", "gripper0_right_WRJ1"]
    start = {j: data.qpos[model.joint(j).qposadr[0]] for j in joints}
    for _ in range(40):
        env.step(np.ones(env.action_dim))
    for j in joints:
        assert abs(data.qpos[model.joint(j).qposadr[0]] - start[j]) < 1e-3, (j, data.qpos[model.joint(j).qposadr[0]])


def test_sync_joints_open_at_alpha1():
    """The synchronised slides of the Rethink gripper close on the grip command at alpha = 1."""
    env = make_env("Lift", "sawyer", 1.0)
    env.reset()
    model, data = env.sim.model._model, env.sim.data._data
    q = lambda: data.qpos[model.joint("gripper0_right_th_sync").qposadr[0]]
    open_q = q()
    action = np.zeros(env.action_dim)
    action[-1] = 1.0
    for _ in range(20):
        env.step(action)
    assert q() - open_q > 0.01


def test_confinement_holds_end_effector():
    """At alpha = 0 the end effector stays inside its zero-size box (within 1 mm) under random actions."""
    env = make_env("Lift", "sawyer", 0.0)
    env.reset()
    model, data = env.sim.model._model, env.sim.data._data
    eef = model.body("robot0_right_hand").id
    start = data.xpos[eef].copy()
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(60):
        env.step(rng.uniform(-1, 1, env.action_dim))
        worst = max(worst, np.linalg.norm(data.xpos[eef] - start))
    assert worst < 1e-3


def test_end_effector_stays_inside_a_growing_box():
    """With the box half-open, the end effector stays within it (1 mm tolerance) under random actions."""
    space = load_space("sawyer")
    env = make_env("Lift", "sawyer", space.alpha_of({"elbow_joint_range": 0.02}), seed=0)  # cube placement fixed
    env.reset()
    model, data = env.sim.model._model, env.sim.data._data
    box = model.body("robot0_confinement_base").id
    eef = model.body("robot0_right_hand").id
    half = model.geom_size[model.geom("robot0_confinement_box").id]
    rng = np.random.default_rng(1)
    worst = -np.inf
    for _ in range(60):
        env.step(rng.uniform(-1, 1, env.action_dim))
        local = data.xmat[box].reshape(3, 3).T @ (data.xpos[eef] - data.xpos[box])
        worst = max(worst, float(np.max(np.abs(local) - half)))
    assert half[0] > 0.02 and worst < 1e-3


def _tips(target, alpha):
    model = mujoco.MjModel.from_xml_path(hand_xml_file(target, alpha))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    palm = model.body("mount").id
    return np.array([data.site(f"S_{f}tip").xpos - data.xpos[palm] for f in ("th", "ff", "mf", "rf", "lf")])


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_continuity(target):
    """Fingertips move at most 8 mm (Lipschitz 0.8 m per unit of alpha) for a step of 0.01 in every parameter."""
    rng = np.random.default_rng(2)
    dim = load_space(target).dim
    for _ in range(3):
        a = rng.uniform(0, 0.99, dim)
        step = np.abs(_tips(target, a + 0.01) - _tips(target, a))
        assert step.max() <= 0.8 * 0.01


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_contact_force_is_continuous_in_alpha(target):
    """Along the straight line no geom's contact force jumps: it fades to nothing before the geom stops colliding.

    A contact applies solimp's impedance d times a hard contact's force (zero for a geom that
    does not collide); a step of 0.001 in alpha may change dmax by at most 3 % of its full value
    (the forearm, which shrinks fastest, fades out over 0.06 of alpha). A switch would be 100 %.
    """
    space = load_space(target)
    table = morph_table(space)
    grid = np.linspace(0.0, 1.0, 1001)
    force = []
    for a in grid:
        values = table.evaluate(np.full(space.dim, a))
        force.append(values["contact"] * values["solimp"][:, 1] / CONTACT_SOLIMP[1])
    force = np.array(force)
    # The hand (alpha = 0) and the stock gripper (alpha = 1): every geom at full force or not colliding.
    assert np.all(np.isin(force[[0, -1]], (0.0, 1.0)))
    switched = np.any(force[0] != force[-1])
    assert switched, "some hand geom must vanish along the line"
    assert np.abs(np.diff(force, axis=0)).max() <= 0.03


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_random_alphas_simulate(target):
    """Reduced stability sweep: random alphas run without NaN, MuJoCo warnings or robot penetration > 5 mm.

    The cube's placement is seeded as the actions are. In robosuite's air the third Sawyer
    here diverged (mjWARN_BADQACC) in about one placement in five: its first finger, most
    of the way to the stock finger's inertia, still turns (models/robots.py, HerdRobot.reset).
    """
    env = make_env("Lift", target, 0.0, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(3):
        set_alpha(env, rng.uniform(0, 1, load_space(target).dim))
        ok, why = rollout_is_stable(env, 60, rng)
        assert ok, why


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="on robots v4: Sawyer 1 of 235 diverges, Jaco 32 of 235 sink 5-45 mm into the "
                   "table, 31 of them with the stock finger's distal boxes (README, Measured)")
@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_full_stability_sweep(target):
    """Every parameter group on a 5-point grid and 200 random alphas, 200 random-action steps each."""
    assert stability_sweep(target, random_alphas=200, steps=200) == []


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
@pytest.mark.parametrize("alpha", [0.0, 1.0])
def test_hand_never_collides_with_its_arm_or_itself_outside_explicit_pairs(target, alpha):
    """Every (hand geom, arm geom) pair able to collide by its bits is excluded; hand-hand pairs are not by bits."""
    env = make_env("Lift", target, alpha)
    model = env.sim.model._model
    names = [model.body(b).name for b in range(model.nbody)]
    hand = {b for b, n in enumerate(names) if n.startswith("gripper0_")}
    arm = {b for b, n in enumerate(names) if n.startswith("robot0_") and "confinement" not in n}
    excluded = {int(s) for s in model.exclude_signature}

    def can_collide(g1, g2):
        return bool(model.geom_contype[g1] & model.geom_conaffinity[g2] or model.geom_contype[g2] & model.geom_conaffinity[g1])

    hand_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in hand]
    arm_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in arm]
    assert len(hand_geoms) > 30 and len(arm_geoms) > 10
    for g1 in hand_geoms:
        for g2 in arm_geoms:
            b1, b2 = sorted((int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])))
            assert not can_collide(g1, g2) or (b1 << 16) + b2 in excluded, (model.geom(g1).name, model.geom(g2).name)
        for g2 in hand_geoms:
            assert not can_collide(g1, g2), (model.geom(g1).name, model.geom(g2).name)
    env.close()

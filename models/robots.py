"""Robots ``HerdSawyer`` and ``HerdJaco``: stock robosuite arms carrying the evolving hand.

Each adds to the stock arm:

- **virtual confinement** (HERD supplementary, Fig. 2): a body fixed to the
  robot base at the end effector's start pose, carrying a chain of 3 slides +
  3 hinges whose ranges are the confinement box, welded (MuJoCo equality) to
  the arm's end effector. At alpha's ``elbow_joint_range`` = 0 the box has zero
  size and the arm is frozen; it grows with that parameter until it no longer
  restricts the arm, where the weld is switched off;
- **collision exclusion** of every (hand body, arm body) pair that carries collision geoms;
- an **arm start pose solved per alpha** (inverse kinematics) so that the palm
  starts at the same place for every alpha and the weld never snaps at reset:
  at reset the confinement is re-anchored at the end effector's actual pose.
"""
from __future__ import annotations

import functools

import mujoco
import numpy as np

import xml.etree.ElementTree as ET
from robosuite.models.robots.manipulators.jaco_robot import Jaco
from robosuite.models.robots.manipulators.sawyer_robot import Sawyer
from robosuite.robots import ROBOT_CLASS_MAPPING
from robosuite.robots.fixed_base_robot import FixedBaseRobot

from herd_robosuite.models import build_context
from herd_robosuite.models.midphase import MidphaseTrees
from herd_robosuite.models.morph import morph
from herd_robosuite.models.space import load_space

# Where the palm starts, in the robot base frame, for every alpha, fingers (gripper)
# pointing down; at alpha = 1 the palm is the gripper base. The task puts its table
# under it, so a home is where the arm holds the hand, not where the scene is.
# Sawyer: above the middle of robosuite's default table (top 0.112 m below the base),
# 0.30 m above the table top, where robosuite's stock Sawyer start pose holds its
# gripper base. Jaco: lower and closer. With the hand's 0.43 m forearm above the palm,
# the Sawyer home asks the Jaco's wrist joint 6 for 5.19 rad, past its 5.15 limit (no
# pose of the arm reaches it within its limits); here every forearm length from 0.43
# to 0 leaves each joint at least 0.3 rad inside its range, the demonstration's lift
# (the palm up to 0.1 m above home) included.
PALM_HOME_POS = {"Sawyer": np.array([0.56, 0.0, 0.188]), "Jaco": np.array([0.45, 0.0, 0.05])}
PALM_HOME_QUAT = np.array([0.0, 1.0, 0.0, 0.0])  # w, x, y, z: +z of the palm points down
# Three slides bound the translation box; one ball joint bounds the rotation angle.
# (Three hinges would give a rotation box, but their chain locks up at 90 degrees
# of pitch and the arm drives it unstable there.)
CONFINEMENT_SLIDES = ("confinement_tx", "confinement_ty", "confinement_tz")
CONFINEMENT_BALL = "confinement_rot"
CONFINEMENT_JOINTS = CONFINEMENT_SLIDES + (CONFINEMENT_BALL,)
_AXES = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def confinement_ranges(half) -> np.ndarray:
    """Joint ranges of the confinement chain for box half-widths (x, y, z, rx, ry, rz)."""
    half = np.maximum(np.asarray(half, dtype=float), 5e-7)
    slides = np.stack([-half[:3], half[:3]], axis=1)
    return np.vstack([slides, [[0.0, float(np.min(half[3:]))]]])
WELD_SOLREF = "0.004 1"
# Near-hard constraints: the default impedance lets the arm's controller push the
# end effector ~0.2 m out of a zero-size box; this keeps it within ~1 mm.
CONFINEMENT_SOLIMP = "0.9999 0.9999 0.001"
CONFINEMENT_ARMATURE = "0.01"


def _quat_rotate(q, v):
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3) @ v


def forearm_length(target: str, alpha) -> float:
    """Distance from the hand's mount (the arm's end effector) to its palm at ``alpha``."""
    values = morph(load_space(target), alpha)
    return float(values[("body", "wrist", "pos")][2] + values[("body", "palm", "pos")][2])


def palm_home_pos(arm_cls) -> np.ndarray:
    """The palm's home position (robot base frame) for an arm class, herd or stock; other arms take Sawyer's."""
    stock = getattr(arm_cls, "stock", arm_cls)
    return PALM_HOME_POS.get(stock.__name__, PALM_HOME_POS["Sawyer"])


def mount_home_pose(arm_cls, length: float) -> tuple[np.ndarray, np.ndarray]:
    """The end effector (hand mount) pose, in the robot base frame, that puts the palm at home."""
    return palm_home_pos(arm_cls) - _quat_rotate(PALM_HOME_QUAT, np.array([0.0, 0.0, length])), PALM_HOME_QUAT.copy()


@functools.lru_cache(maxsize=None)
def stock_init_qpos(stock_cls) -> np.ndarray:
    """robosuite's start pose of the stock arm: the IK seed."""
    return np.array(stock_cls().init_qpos, dtype=float)


@functools.lru_cache(maxsize=None)
def _arm_kinematics(stock_cls):
    """A kinematic model of the stock arm alone (compiled once per process, for IK)."""
    model = stock_cls().get_model()
    return model, mujoco.MjData(model)


GRID_STEP = 0.01  # m of forearm length between precomputed start poses


def arm_start_qpos(stock_cls, length: float) -> np.ndarray:
    """The arm's start joints that put the palm at home with a forearm of ``length``.

    Solved from the precomputed pose of the nearest grid length, so the answer
    is a function of ``length`` alone (a fresh build and an in-place update agree)
    and the start pose moves smoothly along the evolution.
    """
    seed = _grid_start(stock_cls, int(round(length / GRID_STEP)))
    pos, quat = mount_home_pose(stock_cls, length)
    return solve_arm_qpos(stock_cls, seed, pos, quat)


@functools.lru_cache(maxsize=None)
def _grid_start(stock_cls, k: int) -> np.ndarray:
    """Start joints at forearm length k * GRID_STEP, by continuation from the commercial robot (k = 0)."""
    seed = stock_init_qpos(stock_cls) if k == 0 else _grid_start(stock_cls, k - 1)
    pos, quat = mount_home_pose(stock_cls, k * GRID_STEP)
    return solve_arm_qpos(stock_cls, seed, pos, quat)


JOINT_LIMIT_MARGIN = 0.02  # rad: how far inside its range a start joint stays, clear of the limit constraint
IK_RESTARTS = 32  # fixed starts tried when the descent from the seed does not reach the pose


def solve_arm_qpos(stock_cls, seed, pos, quat, iterations: int = 100, tol: float = 1e-9,
                   restarts: int = IK_RESTARTS) -> np.ndarray:
    """Damped least-squares IK of the stock arm: eef body pose (base frame) -> joint angles, from ``seed``.

    Every joint stays ``JOINT_LIMIT_MARGIN`` inside its range. A start past a limit
    is not a pose the arm can hold: on the hand the confinement's weld holds the end
    effector while the limit pushes the joint back, and the arm rings between the
    two in its null space. A joint that reaches its bound drops out of the step
    (its Jacobian column is zeroed while the step would push it further), and the
    arm's other joints take up the pose, as a redundant arm can.

    A pose the descent from ``seed`` does not reach (a hand turned far from the
    seed's, as a side approach's) is tried again from ``restarts`` fixed starts
    spread over the joint ranges (the same ones on every machine), each with
    ``4 * iterations`` steps; such a solution may be another configuration of the arm
    than the seed's. Raises if none reaches the pose.
    """
    model, data = _arm_kinematics(stock_cls)
    base = model.body("robot0_base").id
    eef = model.body("robot0_right_hand").id
    limited = model.jnt_limited[: model.nq].astype(bool)
    lo = np.where(limited, model.jnt_range[: model.nq, 0] + JOINT_LIMIT_MARGIN, -np.inf)
    hi = np.where(limited, model.jnt_range[: model.nq, 1] - JOINT_LIMIT_MARGIN, np.inf)

    def descend(q, steps):
        q = np.clip(np.array(q, dtype=float), lo, hi)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        err = np.zeros(6)
        for _ in range(steps):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)  # the Jacobian needs the dof axes
            rb = data.xmat[base].reshape(3, 3)
            target_world = data.xpos[base] + rb @ pos
            err[:3] = target_world - data.xpos[eef]
            qb = data.xquat[base]
            qt = np.zeros(4)
            mujoco.mju_mulQuat(qt, qb, np.asarray(quat, dtype=float))
            qc = data.xquat[eef]
            qerr, qinv = np.zeros(4), np.zeros(4)
            mujoco.mju_negQuat(qinv, qc)
            mujoco.mju_mulQuat(qerr, qt, qinv)
            vel = np.zeros(3)
            mujoco.mju_quat2Vel(vel, qerr, 1.0)
            err[3:] = vel
            if err @ err < tol**2:
                break
            mujoco.mj_jacBody(model, data, jacp, jacr, eef)
            jac = np.vstack([jacp, jacr])
            dq = _dls_step(jac, err)
            blocked = ((q <= lo) & (dq < 0)) | ((q >= hi) & (dq > 0))
            if blocked.any():
                jac[:, blocked] = 0.0
                dq = _dls_step(jac, err)
            q = np.clip(q + dq, lo, hi)
        else:
            return None, float(np.linalg.norm(err))
        return q, 0.0

    q, residual = descend(seed, iterations)
    if q is not None:
        return q
    starts = np.random.default_rng(0).uniform(np.where(limited, lo, -np.pi), np.where(limited, hi, np.pi),
                                              size=(restarts, len(lo)))
    for start in starts:
        q, _ = descend(start, 4 * iterations)
        if q is not None:
            return q
    raise ValueError(f"{stock_cls.__name__}: no arm pose reaches the hand's start pose {np.asarray(pos).round(4)} "
                     f"(residual {residual:.2e} from the start pose, and none from {restarts} other starts)")


def _dls_step(jac: np.ndarray, err: np.ndarray, damping: float = 1e-4) -> np.ndarray:
    """The damped least-squares joint step ``J^T (J J^T + damping I)^-1 err``."""
    jjt = jac @ jac.T + damping * np.eye(len(err))
    step = np.zeros(len(err))
    mujoco.mju_cholFactor(jjt, 0.0)  # 6x6 SPD solve in C: numpy's LAPACK call costs ~100x more here
    mujoco.mju_cholSolve(step, jjt, err)
    return jac.T @ step


class HerdArm:
    """Mixin for the arm models: confinement chain, collision exclusion, start pose per alpha."""

    target: str = ""
    stock: type = object

    def _herd_init(self):
        self.space = load_space(self.target)
        self.alpha = build_context.current_alpha(self.target)
        root = self._elements["root_body"]
        prefix = self.naming_prefix
        length = forearm_length(self.target, self.alpha)
        pos, quat = mount_home_pose(self.stock, length)
        base = ET.SubElement(root, "body", name=f"{prefix}confinement_base", pos=_fmt(pos), quat=_fmt(quat))
        ET.SubElement(base, "inertial", pos="0 0 0", mass="1e-05", diaginertia="1e-10 1e-10 1e-10")
        values = morph(self.space, self.alpha)
        half = values[("confinement", "box", "half")]
        ET.SubElement(base, "geom", name=f"{prefix}confinement_box", type="box", size=_fmt(np.maximum(half[:3], 1e-5)),
                      rgba="1 0 0 0.15", contype="0", conaffinity="0", group="2", mass="0")
        anchor = ET.SubElement(base, "body", name=f"{prefix}confinement_anchor")
        ET.SubElement(anchor, "inertial", pos="0 0 0", mass="0.001", diaginertia="1e-06 1e-06 1e-06")
        ranges = confinement_ranges(half)
        for name, axis, rng in zip(CONFINEMENT_SLIDES, _AXES, ranges):
            ET.SubElement(anchor, "joint", name=f"{prefix}{name}", type="slide", axis=_fmt(axis), range=_fmt(rng),
                          limited="true", damping="0", armature=CONFINEMENT_ARMATURE, solreflimit=WELD_SOLREF,
                          solimplimit=CONFINEMENT_SOLIMP)
        ET.SubElement(anchor, "joint", name=f"{prefix}{CONFINEMENT_BALL}", type="ball", range=_fmt(ranges[3]),
                      limited="true", damping="0", armature=CONFINEMENT_ARMATURE, solreflimit=WELD_SOLREF,
                      solimplimit=CONFINEMENT_SOLIMP)
        equality = self.root.find("equality")
        if equality is None:
            equality = ET.SubElement(self.root, "equality")
        ET.SubElement(equality, "weld", name=f"{prefix}confinement_weld", body1=f"{prefix}confinement_anchor",
                      body2=self.eef_name["right"], relpose="0 0 0 1 0 0 0", solref=WELD_SOLREF, solimp=CONFINEMENT_SOLIMP,
                      active="true" if values[("confinement", "weld", "active")][0] > 0.5 else "false")
        self._init_qpos = arm_start_qpos(self.stock, length)

    @property
    def init_qpos(self):
        return self._init_qpos

    @property
    def default_gripper(self):
        return {"right": f"HerdHand{self.stock.__name__}"}

    @property
    def default_controller_config(self):
        return {"right": f"default_{self.stock.__name__.lower()}"}

    def set_mujoco_model(self, mujoco_model=None):
        """Skip robosuite's robot-only compile: nothing reads it, and it costs ~0.1 s per build."""
        self.mujoco_model = mujoco_model

    def add_gripper(self, gripper, arm_name=None):
        super().add_gripper(gripper, arm_name)
        contact = self.root.find("contact")
        if contact is None:
            contact = ET.SubElement(self.root, "contact")
        # Only bodies that carry a geom able to collide: MuJoCo scans the exclude list
        # linearly for every overlapping body pair, so pairs that could never touch
        # would cost time on every step (hand bodies that only hold visual meshes,
        # arm links that only hold cameras).
        hand_bodies = [b.get("name") for b in gripper.worldbody.iter("body") if _has_collision_geom(b)]
        arm_bodies = [b.get("name") for b in self._elements["root_body"].iter("body")
                      if _has_collision_geom(b) and b.get("name") not in hand_bodies
                      and not b.get("name", "").startswith(f"{self.naming_prefix}confinement")]
        for hb in hand_bodies:
            for ab in arm_bodies:
                ET.SubElement(contact, "exclude", body1=hb, body2=ab)


def _has_collision_geom(body) -> bool:
    """Whether any geom of ``body`` may collide: all but the ones with contype = conaffinity = 0.

    A geom that leaves the bits to a default class counts as colliding, so the
    exclusion errs on the safe side; the hand's geoms that morph switches off keep
    a nonzero contype (``CONTYPE_OFF``) and therefore count too.
    """
    return any((g.get("contype"), g.get("conaffinity")) != ("0", "0") for g in body.findall("geom"))


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


class HerdSawyer(HerdArm, Sawyer):
    """robosuite's Sawyer arm with the hand that evolves into the Rethink gripper."""

    target = "sawyer"
    stock = Sawyer

    def __init__(self, idn=0):
        Sawyer.__init__(self, idn=idn)
        self._herd_init()


class HerdJaco(HerdArm, Jaco):
    """robosuite's Jaco arm with the hand that evolves into the Jaco three-finger gripper."""

    target = "jaco"
    stock = Jaco

    def __init__(self, idn=0):
        Jaco.__init__(self, idn=idn)
        self._herd_init()


class HerdRobot(FixedBaseRobot):
    """A fixed-base robosuite robot that re-anchors its confinement at every reset."""

    def _load_controller(self):
        super()._load_controller()
        self._herd_action_dim = None

    def _postprocess_part_controller_config(self):
        """The arm's controller acts on the hand's control site, not on its grip site.

        robosuite's arm controllers track the gripper's grip site, which a stock gripper
        holds rigidly. The hand moves its grip site with its own elbow and wrist joints;
        an arm controller tracking it would fight every move of the hand. The control
        site is where the grip site is with those joints at zero, fixed to the mount, and
        at alpha = 1 (elbow and wrist frozen at zero) it is the grip site. The space file
        chooses (``arm_control_site``).

        The arm's controller is told the stock arm's name: robosuite's ``IK_POSE``
        admits robots by name (``SUPPORTED_IK_ROBOTS``), and the evolving robot's arm
        is the stock arm, joint for joint.
        """
        super()._postprocess_part_controller_config()
        site = self.robot_model.space.arm_control_site
        for arm in self.arms:
            self.part_controller_config[arm]["ref_name"] = self.gripper[arm].naming_prefix + site
            self.part_controller_config[arm]["robot_name"] = self.robot_model.stock.__name__

    @property
    def action_dim(self):
        """Length of this robot's action, fixed once its controller is loaded.

        robosuite derives it from the composite controller's action limits
        (concatenating every part's bounds) three times per physics substep; here
        it is derived once per controller load — the same number, none of the
        per-substep Python work.
        """
        if getattr(self, "_herd_action_dim", None) is None:
            self._herd_action_dim = super().action_dim
        return self._herd_action_dim

    def control(self, action, policy_step=False):
        """robosuite's control, less the hand's gravity compensation on the arm's joints.

        The hand's bodies are gravity-compensated (``body_gravcomp``, fading from 1 at
        alpha = 0 to 0 at alpha = 1), and MuJoCo applies that compensation to every joint
        above them, the arm's included. robosuite's arm controllers compensate gravity
        themselves (``qfrc_bias``), the hand's weight included. The arm would lift the
        hand's weight twice: an upward push that the confinement's weld hides at alpha =
        0 and that throws the arm against the confinement box as soon as it opens.
        """
        super().control(action, policy_step)
        data = self.sim.data._data
        arm = self._ref_arm_joint_actuator_indexes
        lo, hi = self.sim.model._model.actuator_ctrlrange[arm].T
        data.ctrl[arm] = np.clip(data.ctrl[arm] - data.qfrc_gravcomp[self._ref_joint_vel_indexes], lo, hi)

    def reset(self, deterministic=False, rng=None):
        super().reset(deterministic, rng=rng)
        model = self.sim.model._model
        # The hand makes the kinematic tree wide (51 dofs with a cube): sparse
        # constraint Jacobians solve faster than MuJoCo's dense default below 60 dofs.
        model.opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
        # No air. robosuite's arena has air (density 1.2, viscosity 2e-5), and MuJoCo drags
        # each body as the box of the body's mass and inertia. robosuite gives the stock
        # finger 0.01 kg m^2 on 20 g, a 1.7 m box; a finger on its way there that still
        # turns on its hinges is braked by the drag of a metre-sized box, stiff enough for
        # the Euler step to diverge (mjWARN_BADQACC under random commands). On bodies of
        # their true size the air's drag is under a hundredth of their weight at 1 m/s.
        model.opt.density = 0.0
        model.opt.viscosity = 0.0
        self.midphase()
        anchor_confinement(self.sim, self.robot_model)
        set_constants(model)

    def midphase(self) -> MidphaseTrees:
        """The hand's canonical mid-phase trees in the current model (laid out on first use)."""
        model = self.sim.model._model
        cached = getattr(self, "_herd_midphase", None)
        if cached is None or cached[0] is not model:
            gripper = self.gripper["right"]
            bodies = [model.body(b).id for b in gripper.bodies if b != gripper.root_body]
            cached = (model, MidphaseTrees(model, bodies))
            self._herd_midphase = cached
        return cached[1]


_SCRATCH: dict = {}


def set_constants(model) -> None:
    """Recompute the model's derived constants (``mj_setConst``) on a scratch ``MjData``.

    ``mj_setConst`` works in the data it is given (it poses it at ``qpos0``), so it
    gets a pristine one of its own: the simulation's state is left alone, and the
    result depends on the model alone — a fresh build and an in-place update,
    both passed through here, then agree to the last bit.
    """
    key = id(model)
    scratch = _SCRATCH.get(key)
    if scratch is None or scratch[0] is not model:
        if len(_SCRATCH) > 16:
            _SCRATCH.clear()
        scratch = (model, mujoco.MjData(model))
        _SCRATCH[key] = scratch
    data = scratch[1]
    mujoco.mj_resetData(model, data)
    mujoco.mj_setConst(model, data)


def anchor_confinement(sim, robot_model) -> None:
    """Place the confinement base at the end effector's current pose (chain joints at 0)."""
    model, data = sim.model._model, sim.data._data
    prefix = robot_model.naming_prefix
    for name in CONFINEMENT_SLIDES:
        data.qpos[model.joint(f"{prefix}{name}").qposadr[0]] = 0.0
        data.qvel[model.joint(f"{prefix}{name}").dofadr[0]] = 0.0
    ball = model.joint(f"{prefix}{CONFINEMENT_BALL}")
    data.qpos[ball.qposadr[0]: ball.qposadr[0] + 4] = (1.0, 0.0, 0.0, 0.0)
    data.qvel[ball.dofadr[0]: ball.dofadr[0] + 3] = 0.0
    mujoco.mj_kinematics(model, data)
    base = model.body(f"{prefix}base").id
    eef = model.body(robot_model.eef_name["right"]).id
    conf = model.body(f"{prefix}confinement_base").id
    rb = data.xmat[base].reshape(3, 3)
    model.body_pos[conf] = rb.T @ (data.xpos[eef] - data.xpos[base])
    qinv, q = np.zeros(4), np.zeros(4)
    mujoco.mju_negQuat(qinv, data.xquat[base])
    mujoco.mju_mulQuat(q, qinv, data.xquat[eef])
    model.body_quat[conf] = q
    mujoco.mj_kinematics(model, data)


for _cls in (HerdSawyer, HerdJaco):
    ROBOT_CLASS_MAPPING[_cls.__name__] = HerdRobot

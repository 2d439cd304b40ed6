"""The evolution manager: robosuite environments of the evolving robot at any alpha.

``make_env(env_name, target, alpha)`` builds a robosuite environment whose
robot is the hand-robot of ``target`` at ``alpha``. ``set_alpha(env, alpha)``
moves an existing environment to another alpha *in place*: the superset model
never changes topology, so the alpha-dependent fields are written straight into
the compiled ``MjModel`` (plus the derived ``geom_rbound``/``geom_aabb`` that
MuJoCo does not recompute) and ``mj_setConst`` refreshes the rest, with no
recompile. Both paths take their values from ``herd_robosuite.models.morph``.

Layout, the same for every alpha: the action is the arm controller's (OSC_POSE:
6) followed by the hand's 31 (``HerdHandGripper.action_names``); observations
are robosuite's proprioception of all 7 arm joints and every hand joint.
"""
from __future__ import annotations

import mujoco
import numpy as np
import robosuite
from robosuite.controllers import load_composite_controller_config

from herd_robosuite.models import build_context
from herd_robosuite.models.morph import CONTYPE_OFF, CONTYPE_ON, morph_table
from herd_robosuite.models.robots import (
    CONFINEMENT_JOINTS,
    anchor_confinement,
    arm_start_qpos,
    confinement_ranges,
    set_constants,
)
from herd_robosuite.models.space import TARGETS, load_space

ROBOTS = {"sawyer": "HerdSawyer", "jaco": "HerdJaco"}
STOCK = {"sawyer": ("Sawyer", "RethinkGripper"), "jaco": ("Jaco", "JacoThreeFingerGripper")}


def controller_config(target: str) -> dict:
    """The stock arm's default composite controller (OSC_POSE + GRIP), as robosuite uses for it."""
    return load_composite_controller_config(robot=STOCK[target][0])


def make_env(env_name: str = "Lift", target: str = "sawyer", alpha=0.0, **kwargs):
    """A robosuite environment with the evolving robot of ``target`` at ``alpha``.

    Keyword arguments go to ``robosuite.make``. Defaults differ from robosuite's
    where the evolution needs it: ``hard_reset=False`` (a hard reset recompiles
    and would undo in-place alpha updates) and no arm initialisation noise.
    """
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; expected one of {TARGETS}")
    alpha = load_space(target).validate(alpha)
    options = dict(has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                   hard_reset=False, initialization_noise=None, controller_configs=controller_config(target))
    options.update(kwargs)
    with build_context.building(target, alpha):
        env = robosuite.make(env_name, robots=ROBOTS[target], **options)
    env.herd_target = target
    env.herd_alpha = alpha
    # Once more in place: the compiled model then takes alpha's values through the same
    # writer as every later move (its frame flags included), so a rebuild equals a move exactly.
    set_alpha(env, alpha)
    env.sim.forward()  # the same values, now through the general frame path
    return env


def _robot(env):
    robot = env.robots[0]
    if type(robot.robot_model).__name__ not in ROBOTS.values():
        raise ValueError("set_alpha needs an environment built with a herd robot (make_env)")
    return robot


_OBJ = {"body": mujoco.mjtObj.mjOBJ_BODY, "geom": mujoco.mjtObj.mjOBJ_GEOM, "site": mujoco.mjtObj.mjOBJ_SITE,
        "joint": mujoco.mjtObj.mjOBJ_JOINT, "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
        "equality": mujoco.mjtObj.mjOBJ_EQUALITY}
# (kind, morph field) -> (MjModel field, columns); None means all columns.
_FIELDS = {
    ("body", "pos"): ("body_pos", None), ("body", "quat"): ("body_quat", None), ("body", "mass"): ("body_mass", None),
    ("body", "inertia"): ("body_inertia", None), ("body", "ipos"): ("body_ipos", None),
    ("body", "iquat"): ("body_iquat", None), ("geom", "pos"): ("geom_pos", None), ("geom", "quat"): ("geom_quat", None),
    ("geom", "radius"): ("geom_size", (0,)), ("geom", "size_half"): ("geom_size", (1,)),
    ("geom", "alpha"): ("geom_rgba", (3,)), ("site", "pos"): ("site_pos", None), ("joint", "range"): ("jnt_range", None),
    ("actuator", "ctrlrange"): ("actuator_ctrlrange", None), ("equality", "polycoef0"): ("eq_data", (0,)),
    ("joint", "solreflimit"): ("jnt_solref", None), ("joint", "solimplimit"): ("jnt_solimp", (0, 1, 2)),
}


class _Writer:
    """Everything ``set_alpha`` writes into one compiled model.

    Built once per model from the morph table: every model field that alpha
    drives is filled by one flat scatter from the table's concatenated outputs,
    then the derived data MuJoCo compiles once (geom bounds, body collision bits,
    mid-phase trees, confinement) are brought up to date.
    """

    def __init__(self, env, target):
        model = env.sim.model._model
        robot = _robot(env)
        gripper = robot.gripper["right"]
        gp, rp = gripper.naming_prefix, robot.robot_model.naming_prefix
        self.space = load_space(target)
        self.table = morph_table(self.space)
        # One flat scatter per model field: field.ravel()[targets] = values[sources], where
        # values = the table's outputs concatenated (lerp, slerp, zto, halfnorm).
        offsets = self.table.flat_offsets()
        scatter: dict = {}
        for key, (kind, a, b) in self.table.slices.items():
            obj, name, fld = key
            if obj in ("confinement", "hand"):
                continue
            row = mujoco.mj_name2id(model, _OBJ[obj], gp + name)
            if row < 0:
                raise KeyError(f"model has no {obj} {gp}{name}")
            field_name, cols = ("geom_size", tuple(range(b - a))) if (obj, fld) == ("geom", "size") else _FIELDS[(obj, fld)]
            width = getattr(model, field_name).shape[1] if getattr(model, field_name).ndim > 1 else 1
            width_value = (b - a) if kind == "lerp" else (4 if kind in ("slerp", "zto") else 1)
            cols = tuple(range(width_value)) if cols is None else cols
            start = offsets[kind] + (a if kind == "lerp" else a * width_value)
            targets, sources = scatter.setdefault(field_name, ([], []))
            targets += [row * width + c for c in cols]
            sources += [start + i for i in range(len(cols))]
        self.scatter = [(f, np.array(t), np.array(src)) for f, (t, src) in scatter.items()]
        # The compiler marks a geom, site or body inertia whose frame coincides with its body's
        # (``*_sameframe``) and MuJoCo then skips its own pos/quat: right at the alpha it was
        # compiled at, wrong once alpha moves them. Every frame alpha moves uses the general path.
        self.sameframe = []
        for field_name, frame_fields in (("geom_sameframe", ("geom_pos", "geom_quat")),
                                         ("site_sameframe", ("site_pos",)),
                                         ("body_sameframe", ("body_ipos", "body_iquat"))):
            rows = sorted({int(t) // getattr(model, f).shape[1] for f, tt, _ in self.scatter if f in frame_fields
                           for t in tt})
            if rows:
                self.sameframe.append((field_name, np.array(rows)))
        self.sized_geoms = sorted({t // 3 for f, tt, _ in self.scatter if f == "geom_size" for t in tt})
        contact_rows = [mujoco.mj_name2id(model, _OBJ["geom"], gp + g) for g in self.table.contact["geoms"]]
        self.contact_rows = np.array(contact_rows)
        owners = sorted({int(model.geom_bodyid[g]) for g in contact_rows})
        per_body = [np.flatnonzero(model.geom_bodyid == b) for b in owners]
        self.bit_bodies = np.array(owners, dtype=int)
        self.bit_geoms = np.concatenate(per_body)
        self.bit_starts = np.cumsum([0] + [len(g) for g in per_body[:-1]])
        self.pair_rows = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, gp + n) for n in self.table.pairs["names"]])
        if np.any(self.contact_rows < 0) or np.any(self.pair_rows < 0):
            raise KeyError("model lacks a geom or contact pair of the hand; was it built by make_env?")
        self.hand_bodies = np.array([mujoco.mj_name2id(model, _OBJ["body"], b) for b in gripper.bodies if b != gripper.root_body])
        self.conf_joints = np.array([mujoco.mj_name2id(model, _OBJ["joint"], rp + j) for j in CONFINEMENT_JOINTS])
        self.conf_box = mujoco.mj_name2id(model, _OBJ["geom"], rp + "confinement_box")
        self.bounds = _GeomBounds(model, list(self.sized_geoms) + [self.conf_box])
        self.weld = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, rp + "confinement_weld")
        half = self.table.slices[("confinement", "box", "half")]
        self.half = slice(half[1], half[2])
        grav = self.table.slices[("hand", "all", "gravcomp")]
        self.gravcomp = grav[1]
        self.bvh = robot.midphase()

    def forearm_length(self, values) -> float:
        """Mount-to-palm distance (the wrist's and the palm's offsets along the forearm)."""
        return float(sum(values["lerp"][self.table.slices[("body", b, "pos")][2] - 1] for b in ("wrist", "palm")))

    def write(self, model, data, alpha) -> dict:
        values = self.table.evaluate(alpha)
        flat = np.concatenate([values["lerp"], values["slerp"].ravel(), values["zto"].ravel(), values["halfnorm"]])
        for field_name, targets, sources in self.scatter:
            getattr(model, field_name).reshape(-1)[targets] = flat[sources]
        for field_name, rows in self.sameframe:
            getattr(model, field_name)[rows] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
        model.geom_contype[self.contact_rows] = np.where(values["contact"] > 0.5, CONTYPE_ON, CONTYPE_OFF)
        model.geom_conaffinity[self.contact_rows] = 0
        model.geom_solimp[self.contact_rows, :2] = values["solimp"]
        model.pair_margin[self.pair_rows] = values["pair_margin"]
        model.pair_solimp[self.pair_rows, :2] = values["pair_solimp"]
        # The broad phase filters body pairs by the union of their geoms' bits (compiled once).
        model.body_contype[self.bit_bodies] = np.bitwise_or.reduceat(model.geom_contype[self.bit_geoms], self.bit_starts)
        model.body_conaffinity[self.bit_bodies] = np.bitwise_or.reduceat(model.geom_conaffinity[self.bit_geoms], self.bit_starts)
        model.body_gravcomp[self.hand_bodies] = values["lerp"][self.gravcomp]
        half = np.maximum(values["lerp"][self.half], 5e-7)
        model.jnt_range[self.conf_joints] = confinement_ranges(half)
        model.geom_size[self.conf_box] = np.maximum(half[:3], 1e-5)
        self.bounds.update(model)
        active = bool(values["weld"][0] > 0.5)
        model.eq_active0[self.weld] = active
        data.eq_active[self.weld] = active
        self.bvh.update(model)
        return values


class _GeomBounds:
    """Recomputes ``geom_rbound``/``geom_aabb`` of primitive geoms after size changes (as MuJoCo's compiler does)."""

    def __init__(self, model, geoms):
        geoms = np.asarray(geoms, dtype=int)
        kind = model.geom_type[geoms]
        self.box = geoms[kind == mujoco.mjtGeom.mjGEOM_BOX]
        self.capsule = geoms[kind == mujoco.mjtGeom.mjGEOM_CAPSULE]
        self.cylinder = geoms[kind == mujoco.mjtGeom.mjGEOM_CYLINDER]
        self.sphere = geoms[kind == mujoco.mjtGeom.mjGEOM_SPHERE]
        self.all = np.concatenate([self.box, self.capsule, self.cylinder, self.sphere])

    def update(self, model) -> None:
        size, aabb, rbound = model.geom_size, model.geom_aabb, model.geom_rbound
        aabb[self.all, :3] = 0.0
        s = size[self.box]
        aabb[self.box, 3:] = s
        rbound[self.box] = np.sqrt((s * s).sum(axis=1))
        r, h = size[self.capsule, 0], size[self.capsule, 1]
        aabb[self.capsule, 3:] = np.stack([r, r, r + h], axis=1)
        rbound[self.capsule] = r + h
        r, h = size[self.cylinder, 0], size[self.cylinder, 1]
        aabb[self.cylinder, 3:] = np.stack([r, r, h], axis=1)
        rbound[self.cylinder] = np.hypot(r, h)
        r = size[self.sphere, 0]
        aabb[self.sphere, 3:] = r[:, None]
        rbound[self.sphere] = r


def _writer(env, target) -> _Writer:
    cached = getattr(env, "_herd_writer", None)
    if cached is None or cached[0] is not env.sim.model._model:
        cached = (env.sim.model._model, _Writer(env, target))
        env._herd_writer = cached
    return cached[1]


def set_alpha(env, alpha) -> None:
    """Move ``env`` (from ``make_env``) to ``alpha`` in place, without recompiling.

    Call ``env.reset()`` afterwards to start an episode on the new robot.
    """
    target = env.herd_target
    space = load_space(target)
    alpha = space.validate(alpha)
    model, data = env.sim.model._model, env.sim.data._data
    writer = _writer(env, target)
    values = writer.write(model, data, alpha)
    set_constants(model)
    _sync_robosuite(env, target, alpha, writer.forearm_length(values))
    env.herd_alpha = alpha


def _sync_robosuite(env, target, alpha, forearm_length: float) -> None:
    """Refresh what robosuite cached from the old model: start pose, gripper ranges, servo ranges."""
    robot = _robot(env)
    arm = robot.robot_model
    arm.alpha = alpha
    arm._init_qpos = arm_start_qpos(arm.stock, forearm_length)
    robot.init_qpos = arm._init_qpos
    gripper = robot.gripper["right"]
    gripper.set_alpha(alpha)
    controller = robot.part_controllers.get("right_gripper")
    if controller is not None:
        idx = robot._ref_joint_gripper_actuator_indexes["right"]
        controller.actuator_min = env.sim.model.actuator_ctrlrange[idx, 0].copy()
        controller.actuator_max = env.sim.model.actuator_ctrlrange[idx, 1].copy()


__all__ = ["make_env", "set_alpha", "controller_config", "anchor_confinement", "ROBOTS", "STOCK"]

"""Is alpha = 0 the Adroit hand and alpha = 1 the commercial gripper? Measured, not assumed.

- alpha = 0: fingertip positions relative to the wrist, over random hand joint
  configurations, against Adroit's own (untouched) MJCF from gymnasium-robotics;
- alpha = 1: fingertip positions relative to the grip site, across the whole
  stroke of the synchronised joints, against robosuite's own stock gripper MJCF,
  and the synchronised joints' ranges and dynamics (damping, armature, friction
  loss, the softness of their limits) against the stock joints'.
"""
from __future__ import annotations

import mujoco
import numpy as np
from lxml import etree

from herd_robosuite.models import adroit
from herd_robosuite.models.grippers import hand_xml_file
from herd_robosuite.models.hand_builder import robosuite_gripper_assets
from herd_robosuite.models.morph import sync_specs
from herd_robosuite.models.space import load_space

STOCK_GRIPPER_XML = {"sawyer": "rethink_gripper.xml", "jaco": "jaco_three_finger_gripper.xml"}
# What moves a synchronised joint besides its kinematics: (model, joint view) -> values.
JOINT_DYNAMICS = {
    "damping": lambda m, j: m.dof_damping[j.dofadr[0]],
    "armature": lambda m, j: m.dof_armature[j.dofadr[0]],
    "frictionloss": lambda m, j: m.dof_frictionloss[j.dofadr[0]],
    "solreflimit": lambda m, j: j.solref,
    "solimplimit": lambda m, j: j.solimp,
}


def stock_gripper_model(target: str) -> mujoco.MjModel:
    """robosuite's own gripper MJCF of ``target``, compiled alone in radians as robosuite's world does."""
    folder = robosuite_gripper_assets()
    root = etree.parse(str(folder / STOCK_GRIPPER_XML[target])).getroot()
    for el in root.iter():
        if el.get("file"):
            el.set("file", str(folder / el.get("file")))
    root.insert(0, etree.Element("compiler", angle="radian"))
    return mujoco.MjModel.from_xml_string(etree.tostring(root).decode())


def _site_in_frame(model, data, site: str, body: str) -> np.ndarray:
    b = model.body(body).id
    return data.xmat[b].reshape(3, 3).T @ (data.site(site).xpos - data.xpos[b])


def alpha0_fingertip_error(target: str, configurations: int = 50, seed: int = 0) -> float:
    """Max fingertip position error (m) of the alpha = 0 hand against Adroit, relative to the wrist."""
    ours = mujoco.MjModel.from_xml_path(hand_xml_file(target, np.zeros(load_space(target).dim)))
    ref = mujoco.MjModel.from_xml_path(str(adroit.asset_dir() / "adroit_relocate.xml"))
    d_ours, d_ref = mujoco.MjData(ours), mujoco.MjData(ref)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(configurations):
        for joint in adroit.HAND_JOINTS:
            lo, hi = ref.joint(joint).range
            value = rng.uniform(lo, hi)
            d_ref.qpos[ref.joint(joint).qposadr[0]] = value
            d_ours.qpos[ours.joint(joint).qposadr[0]] = value
        mujoco.mj_kinematics(ours, d_ours)
        mujoco.mj_kinematics(ref, d_ref)
        for site in adroit.TIP_SITES:
            err = _site_in_frame(ours, d_ours, site, "wrist") - _site_in_frame(ref, d_ref, site, "wrist")
            worst = max(worst, float(np.linalg.norm(err)))
    return worst


def alpha1_gripper_match(target: str, stroke_samples: int = 50, seed: int = 0) -> dict:
    """Fingertip error (m) across the stroke and range equality of the alpha = 1 hand against the stock gripper."""
    space = load_space(target)
    ours = mujoco.MjModel.from_xml_path(hand_xml_file(target, np.ones(space.dim)))
    stock = stock_gripper_model(target)
    d_ours, d_stock = mujoco.MjData(ours), mujoco.MjData(stock)
    syncs = sync_specs(space)
    ranges_equal = all(
        np.allclose(ours.joint(name).range, stock.joint(s["stock_joint"]).range, atol=1e-9) for name, s in syncs.items()
    )
    dynamics_unequal = sorted({f"{name}.{field}" for name, s in syncs.items() for field, read in JOINT_DYNAMICS.items()
                               if not np.allclose(read(ours, ours.joint(name)),
                                                  read(stock, stock.joint(s["stock_joint"])), atol=1e-9)})
    rng = np.random.default_rng(seed)
    worst = 0.0
    for k in range(stroke_samples):
        for name, s in syncs.items():
            lo, hi = stock.joint(s["stock_joint"]).range
            value = lo + (hi - lo) * (k / (stroke_samples - 1) if "distal" not in name else rng.uniform())
            d_stock.qpos[stock.joint(s["stock_joint"]).qposadr[0]] = value
            d_ours.qpos[ours.joint(name).qposadr[0]] = value
        mujoco.mj_kinematics(ours, d_ours)
        mujoco.mj_kinematics(stock, d_stock)
        gs_ours = ours.site("grip_site").id
        gs_stock = stock.site("grip_site").id
        for finger, spec in space.fingers.items():
            tip_body = stock.body(spec["tip"]["stock_body"]).id
            tip_world = d_stock.xpos[tip_body] + d_stock.xmat[tip_body].reshape(3, 3) @ np.asarray(spec["tip"]["pos"])
            rs = d_stock.site_xmat[gs_stock].reshape(3, 3).T @ (tip_world - d_stock.site_xpos[gs_stock])
            ro = d_ours.site_xmat[gs_ours].reshape(3, 3).T @ (d_ours.site(f"S_{finger}tip").xpos - d_ours.site_xpos[gs_ours])
            worst = max(worst, float(np.linalg.norm(rs - ro)))
    return {"fingertip_max_err": worst, "joint_ranges_equal": bool(ranges_equal),
            "joint_dynamics_unequal": dynamics_unequal}


def check(target: str, configurations: int = 50) -> dict:
    """The figures of ``herd check``, in millimetres."""
    alpha1 = alpha1_gripper_match(target, stroke_samples=configurations)
    return {
        "target": target,
        "alpha0_fingertip_max_err_mm": alpha0_fingertip_error(target, configurations) * 1000.0,
        "alpha1_fingertip_max_err_mm": alpha1["fingertip_max_err"] * 1000.0,
        "alpha1_joint_ranges_equal": alpha1["joint_ranges_equal"],
        "alpha1_joint_dynamics_unequal": alpha1["joint_dynamics_unequal"],
        "configurations": configurations,
    }

"""Build the evolving hand's MJCF: one superset model for every alpha of a target.

The superset holds everything any intermediate robot needs — Adroit's 30
joints (6 elbow + 24 hand), the gripper's synchronised joints, the stock
finger collision boxes and visuals — so the model's topology (and therefore
the action and observation layout) never changes with alpha. ``apply_to_xml``
writes the values of ``morph`` into it before compiling.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from lxml import etree

from herd_robosuite.models import adroit
from herd_robosuite.models.morph import CONTACT_SOLIMP, CONTYPE_OFF, CONTYPE_ON, PAIR_MARGIN, SYNC_LIMIT, Key, coupling_offset, hand_base, sync_specs
from herd_robosuite.models.space import ParameterSpace

HAND_RGBA = (0.9, 0.7, 0.5, 1.0)
# Stiffer contacts for every collision geom of the hand, the stock-shaped finger
# boxes included (MuJoCo's defaults are 0.02 s / 0.9-0.95): light finger links
# pressed by the elbow servos or the arm would otherwise sink 0.5-2 cm into a table.
# ``solmix`` makes these win over the other geom's. A solref the stock gripper sets
# itself (Jaco's fingertips) is kept.
HAND_CONTACT_SOLREF = "0.005 1"
HAND_CONTACT_SOLIMP = " ".join(repr(v) for v in CONTACT_SOLIMP)  # morph fades it on geoms that vanish
HAND_CONTACT = {"solref": HAND_CONTACT_SOLREF, "solimp": HAND_CONTACT_SOLIMP, "solmix": "100"}
# The elbow servos' force limits (N for slides, N m for hinges): the hand's weight is
# gravity-compensated, so these are the forces it can exert on the world.
ELBOW_FORCE_LIMITS = (20.0, 5.0)
STOCK_COLLISION_RGBA = (0.3, 0.3, 0.3, 1.0)
# The arm controller's reference frame on the mount (see superset_xml): its bodies and its site.
CONTROL_BODIES = ("control_forearm", "control_eef")
CONTROL_SITE = "control_site"
CONTROL_FOREARM = (0.0, 0.0, 0.43)  # Adroit's wrist (0.396) plus palm (0.034) offsets along the forearm


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def robosuite_gripper_assets() -> Path:
    import robosuite

    return Path(robosuite.__file__).parent / "models" / "assets" / "grippers"


def superset_xml(space: ParameterSpace) -> etree._Element:
    """The hand of ``space`` as a robosuite gripper MJCF (values at alpha = 0)."""
    parts = adroit.hand_parts()
    root = etree.Element("mujoco", model=f"herd_hand_{space.target}")
    # robosuite's world compiles in radians; say so for standalone use too (robosuite drops it on merge).
    etree.SubElement(root, "compiler", angle="radian", inertiafromgeom="false")
    asset = parts["asset"]
    stock_dir = robosuite_gripper_assets()
    for name, rel in space.meshes.items():
        etree.SubElement(asset, "mesh", name=f"stock_{name}", file=str(stock_dir / rel))
    root.append(asset)
    world = etree.SubElement(root, "worldbody")
    mount = etree.SubElement(world, "body", name="mount", pos="0 0 0")
    etree.SubElement(mount, "inertial", pos="0 0 0", mass="1e-05", diaginertia="1e-10 1e-10 1e-10")
    etree.SubElement(mount, "site", name="ft_frame", pos="0 0 0", size="0.01", rgba="1 0 0 0", type="sphere", group="1")
    forearm = etree.SubElement(mount, "body", name="forearm", pos="0 0 0")
    etree.SubElement(forearm, "inertial", pos=_fmt(adroit.FOREARM_IPOS), quat=_fmt(adroit.FOREARM_IQUAT),
                     mass=str(adroit.FOREARM_MASS), diaginertia=_fmt(adroit.FOREARM_DIAGINERTIA))
    for name, axis, rng in zip(adroit.ELBOW_JOINTS, adroit.ELBOW_AXES, adroit.ELBOW_RANGES):
        kind = "slide" if name.startswith("ART") else "hinge"
        etree.SubElement(forearm, "joint", name=name, type=kind, axis=_fmt(axis), range=_fmt(rng), limited="true",
                         damping="20", armature="0.001")
    etree.SubElement(forearm, "geom", name="C_forearm1", type="capsule", size=_fmt(adroit.FOREARM_CAPSULE["size"]),
                     pos=_fmt(adroit.FOREARM_CAPSULE["pos"]), conaffinity="0", group="0", rgba=_fmt(HAND_RGBA))
    etree.SubElement(forearm, "geom", name="V_forearm", type="mesh", mesh="forearm_simple", pos=_fmt(adroit.FOREARM_MESH_POS),
                     euler=_fmt(adroit.FOREARM_MESH_EULER), contype="0", conaffinity="0", group="1", material="MatViz")
    wrist = parts["wrist"]
    wrist.set("pos", "0 0 0.396")
    forearm.append(wrist)
    for site in list(root.iter("site")):
        if site.get("name", "").startswith("Tch_"):
            site.getparent().remove(site)  # touch pads of Adroit's sensors, which the hand does not carry
    for joint in root.iter("joint"):
        # Firm limits: a frozen joint (range ~0) must hold under full load. No limit
        # margin and no joint friction: with ranges near zero, Adroit's margin (0.01)
        # would keep both limits of every frozen joint in the solver, and its
        # 0.001 N m friction costs one solver row per joint for a negligible force.
        joint.set("solreflimit", "0.01 1")
        joint.set("solimplimit", "0.99 0.999 0.001")
        joint.set("margin", "0")
        joint.set("frictionloss", "0")
    bodies = {b.get("name"): b for b in root.iter("body")}
    for el in root.iter("geom"):
        name = el.get("name", "")
        if name.startswith("C_"):
            # Collision primitives: hidden (the meshes show the hand); contact bits set by morph.
            el.set("rgba", _fmt(HAND_RGBA[:3] + (0.0,)))
            el.set("contype", "1")
            el.set("conaffinity", "0")
            for key, value in HAND_CONTACT.items():
                el.set(key, value)
        elif name.startswith("V_"):
            # Visual meshes fade by geom alpha, which a material would override.
            el.attrib.pop("material", None)
            el.set("rgba", _fmt(HAND_RGBA))
            if el.get("class") != "D_Vizual":
                # Adroit's 1 mm placeholder boxes of the thumb (V_thbase, V_thhub) keep the
                # default bits; give them the hand's own convention (contype 1, conaffinity 0)
                # so that, like every other hand geom, they touch the world but not the hand.
                el.set("conaffinity", "0")
    # Synchronised joints: first in their host body, frozen at `frozen` (compiled with ref = frozen).
    for sync in sync_specs(space).values():
        host = bodies[sync["host"]]
        joint = etree.Element("joint", name=sync["name"], type=sync["type"], axis=_fmt(sync["axis"]),
                              range=_fmt([sync["frozen"] - 5e-7, sync["frozen"] + 5e-7]), limited="true",
                              ref=repr(float(sync["frozen"])), damping=repr(float(sync.get("damping", 0.1))),
                              armature=repr(float(sync.get("armature", 0.001))),
                              frictionloss=repr(float(sync.get("frictionloss", 0.0))),
                              solreflimit=_fmt(SYNC_LIMIT["frozen"]["solreflimit"]),
                              solimplimit=_fmt(SYNC_LIMIT["frozen"]["solimplimit"]))  # then morph's
        host.insert(_first_joint_index(host), joint)
    # Stock gripper finger geoms (collision boxes, grown from nothing) and visuals (faded in).
    for finger, spec in space.fingers.items():
        for geom in spec["geoms"]:
            attrs = dict(name=f"G_{geom['name']}", type=geom["type"], size=_fmt(geom["size"]), pos=_fmt(geom["pos"]),
                         quat=_fmt(geom["quat"]), group="0", rgba=_fmt(STOCK_COLLISION_RGBA[:3] + (0.0,)),
                         contype="1", conaffinity="0", **HAND_CONTACT)
            for key in ("friction", "solref"):
                if key in geom:
                    attrs[key] = _fmt(geom[key])
            etree.SubElement(bodies[geom["host"]], "geom", **attrs)
        for i, vis in enumerate(spec["visuals"]):
            etree.SubElement(bodies[vis["host"]], "geom", name=f"VS_{finger}_{i}", type="mesh", mesh=f"stock_{vis['mesh']}",
                             pos=_fmt(vis["pos"]), quat=_fmt(vis["quat"]), rgba=_fmt(vis["rgba"]), contype="0",
                             conaffinity="0", group="1")
    palm = bodies["palm"]
    for geom in space.palm["geoms"]:
        etree.SubElement(palm, "geom", name=f"G_{geom['name']}", type=geom["type"], size=_fmt(geom["size"]),
                         pos=_fmt(geom["pos"]), quat=_fmt(geom["quat"]), group="0",
                         rgba=_fmt(STOCK_COLLISION_RGBA[:3] + (0.0,)), contype="1", conaffinity="0", **HAND_CONTACT)
    for i, vis in enumerate(space.palm["visuals"]):
        etree.SubElement(palm, "geom", name=f"VS_palm_{i}", type="mesh", mesh=f"stock_{vis['mesh']}", pos=_fmt(vis["pos"]),
                         quat=_fmt(vis["quat"]), rgba=_fmt(vis["rgba"]), contype="0", conaffinity="0", group="1")
    eef = etree.SubElement(palm, "body", name="eef", pos=_fmt(hand_base().grasp_site_pos), quat=_fmt(space.palm["eef"]["quat"]))
    etree.SubElement(eef, "inertial", pos="0 0 0", mass="1e-05", diaginertia="1e-10 1e-10 1e-10")
    etree.SubElement(eef, "site", name="grip_site", pos="0 0 0", size="0.01", rgba="1 0 0 0.5", type="sphere", group="1")
    etree.SubElement(eef, "site", name="grip_site_cylinder", pos="0 0 0", size="0.005 10", rgba="0 1 0 0.3",
                     type="cylinder", group="1")
    # The arm controller's reference: where the grip site is with the elbow and the wrist
    # at zero, rigidly on the mount (two bodies, each moved by one parameter: the forearm's
    # length, then the grip site's place on the palm). At alpha = 1, where the elbow and the
    # wrist are frozen at zero, it is the grip site itself.
    mount_el = world.find("body[@name='mount']")
    control = etree.SubElement(mount_el, "body", name=CONTROL_BODIES[0], pos=_fmt(CONTROL_FOREARM))
    etree.SubElement(control, "inertial", pos="0 0 0", mass="1e-05", diaginertia="1e-10 1e-10 1e-10")
    control_eef = etree.SubElement(control, "body", name=CONTROL_BODIES[1], pos=_fmt(hand_base().grasp_site_pos),
                                   quat=_fmt(space.palm["eef"]["quat"]))
    etree.SubElement(control_eef, "inertial", pos="0 0 0", mass="1e-05", diaginertia="1e-10 1e-10 1e-10")
    etree.SubElement(control_eef, "site", name=CONTROL_SITE, pos="0 0 0", size="0.005", rgba="0 0 1 0", type="sphere",
                     group="1")
    # Tendons: those of Adroit's that can bind, plus the stock gripper's distal couplings.
    tendon = parts["tendon"]
    ranges = {j.get("name"): [float(v) for v in j.get("range").split()] for j in root.iter("joint")}
    for fixed in list(tendon):
        if not tendon_can_bind(fixed, ranges):
            tendon.remove(fixed)
    equality = etree.Element("equality")
    syncs = sync_specs(space)
    for finger, spec in space.fingers.items():
        if "tendon" not in spec:
            continue
        t = spec["tendon"]
        fixed = etree.SubElement(tendon, "fixed", name=f"T_{t['name']}", range=_fmt(t["range"]), limited="true",
                                 stiffness=repr(t["stiffness"]), springlength=repr(t["springlength"]),
                                 frictionloss=repr(t["frictionloss"]))
        for sync, coef in zip(spec["sync"], t["coef"]):
            etree.SubElement(fixed, "joint", joint=sync["name"], coef=repr(float(coef)))
        # robosuite's coupling keeps the tendon at its length in the stock reference pose;
        # alpha moves it there from the frozen pose's (morph: "polycoef0").
        etree.SubElement(equality, "tendon", name=f"E_{t['name']}", tendon1=f"T_{t['name']}",
                         polycoef=_fmt([coupling_offset(spec), 0, 0, 0, 0]))
    root.append(tendon)
    if len(equality):
        root.append(equality)
    contact = parts["contact"]
    seen = set()
    for pair in list(contact):  # Adroit lists one pair twice
        key = (pair.get("geom1"), pair.get("geom2"))
        if key in seen:
            contact.remove(pair)
        seen.add(key)
        pair.set("name", pair_name(*key))
        pair.set("margin", repr(PAIR_MARGIN))
        pair.set("solref", HAND_CONTACT_SOLREF)
        pair.set("solimp", HAND_CONTACT_SOLIMP)
    root.append(contact)
    actuator = etree.Element("actuator")
    for name, rng in zip(adroit.ELBOW_JOINTS, adroit.ELBOW_RANGES):
        limit = ELBOW_FORCE_LIMITS[0] if name.startswith("ART") else ELBOW_FORCE_LIMITS[1]
        etree.SubElement(actuator, "position", name=f"A_{name}", joint=name, ctrlrange=_fmt(rng), ctrllimited="true", kp="200",
                         forcelimited="true", forcerange=_fmt([-limit, limit]))
    for el in parts["actuator"]:
        actuator.append(el)
    for sync in syncs.values():
        if "ctrlrange" in sync:
            etree.SubElement(actuator, "position", name=f"A_{sync['name']}", joint=sync["name"], ctrllimited="true",
                             ctrlrange=_fmt([sync["frozen"] - 5e-7, sync["frozen"] + 5e-7]), kp=repr(float(sync["kp"])),
                             forcelimited="true", forcerange=_fmt(sync["forcerange"]))
    root.append(actuator)
    sensor = etree.SubElement(root, "sensor")
    etree.SubElement(sensor, "force", name="force_ee", site="ft_frame")
    etree.SubElement(sensor, "torque", name="torque_ee", site="ft_frame")
    return root


def pair_name(geom1: str, geom2: str) -> str:
    return f"P_{geom1}_{geom2}"


def tendon_can_bind(fixed, joint_ranges) -> bool:
    """Whether a limited fixed tendon's range is reachable within its joints' ranges.

    Most of Adroit's tendons mirror its real hand's cables and are wider than the
    joint limits; they never bind but each one costs work every step.
    """
    lo = hi = 0.0
    for j in fixed.findall("joint"):
        coef = float(j.get("coef"))
        a, b = (coef * v for v in joint_ranges[j.get("joint")])
        lo, hi = lo + min(a, b), hi + max(a, b)
    tmin, tmax = (float(v) for v in fixed.get("range").split())
    return tmin > lo or tmax < hi


def _first_joint_index(body) -> int:
    for i, child in enumerate(body):
        if child.tag == "joint":
            return i
    return len(body)


def apply_to_xml(root: etree._Element, values: dict[Key, np.ndarray]) -> None:
    """Write alpha-dependent values (from ``morph``) into the hand MJCF, in place."""
    index = {(el.tag, el.get("name")): el for el in root.iter() if isinstance(el.tag, str) and el.get("name")}
    for (kind, name, fld), value in values.items():
        if kind in ("confinement",):
            continue
        if kind == "hand":  # gravity compensation of every hand body
            for el in root.iter("body"):
                if el.get("name") != "mount":
                    el.set("gravcomp", _fmt(value))
            continue
        tag = {"body": "body", "geom": "geom", "site": "site", "joint": "joint", "pair": "pair", "equality": "tendon"}.get(kind)
        if kind == "actuator":
            el = index.get(("general", name))
            el = index.get(("position", name)) if el is None else el
        else:
            el = index.get((tag, name))
        if el is None:
            raise KeyError(f"hand model has no {kind} named {name!r}")
        if kind == "body" and fld in ("mass", "inertia", "ipos", "iquat"):
            inertial = el.find("inertial")
            attr = {"mass": "mass", "inertia": "diaginertia", "ipos": "pos", "iquat": "quat"}[fld]
            inertial.set(attr, _fmt(value))
        elif kind == "geom" and fld in ("radius", "size_half"):
            size = [float(v) for v in el.get("size").split()]
            size[0 if fld == "radius" else 1] = float(value[0])
            el.set("size", _fmt(size))
        elif kind == "geom" and fld == "alpha":
            rgba = [float(v) for v in el.get("rgba").split()]
            rgba[3] = float(value[0])
            el.set("rgba", _fmt(rgba))
        elif kind == "geom" and fld == "contact":
            el.set("contype", str(CONTYPE_ON if value[0] > 0.5 else CONTYPE_OFF))
            el.set("conaffinity", "0")
        elif kind in ("geom", "pair") and fld == "solimp":
            solimp = [float(v) for v in el.get("solimp").split()]
            solimp[: len(value)] = value
            el.set("solimp", _fmt(solimp))
        elif kind == "geom" and fld == "size":
            size = [float(v) for v in el.get("size").split()]
            size[: len(value)] = value
            el.set("size", _fmt(size))
        elif kind == "geom" and fld == "quat":
            el.attrib.pop("euler", None)
            el.set("quat", _fmt(value))
        elif kind == "equality" and fld == "polycoef0":
            polycoef = [float(v) for v in el.get("polycoef").split()]
            polycoef[0] = float(value[0])
            el.set("polycoef", _fmt(polycoef))
        elif fld in ("pos", "quat", "range", "ctrlrange", "margin", "solreflimit", "solimplimit"):
            el.set(fld, _fmt(value))
        else:
            raise KeyError(f"unknown field {fld!r} for {kind} {name!r}")

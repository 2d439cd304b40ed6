"""From alpha to physical model values: the one place that decides what each parameter drives.

``morph(space, alpha)`` returns every α-dependent model value as a flat mapping
``(element kind, element name, field) -> array``. The MJCF builder writes these
values into XML attributes before compiling; the evolution manager writes the
same values into an existing ``MjModel`` in place. Because both paths read this
one function, a fresh build and an in-place update agree by construction.

What each parameter kind drives (names are the hand's, before robosuite prefixes):

- ``segment``: the offset of a finger segment (a body's or the fingertip site's
  position, 3-D) and the capsule spanning it (its half-length, centre, axis);
  a segment that hosts a synchronised joint also turns to the stock mounting.
- ``joint_range``: joint ranges and the range of each joint's position servo;
  ``grows`` lists synchronised joints that open up with the same progress. A
  synchronised joint's limits soften with its range (``SYNC_LIMIT``).
- ``shape``: capsule radii shrink, the stock gripper finger's collision boxes
  grow from nothing, masses and inertias move to the stock finger's, visuals
  cross-fade; a ``vanish`` finger also freezes its joints and stops colliding.
- ``knuckle``: the finger's mounting (position and orientation) on the palm.
- ``palm``: palm boxes -> gripper base, palm inertial, the grip site.
- ``arm_length``: forearm length (mount to palm), forearm and wrist bodies.
- ``elbow``: the six elbow joints freeze, and the virtual confinement box of
  the arm's end effector grows with the same progress (plus gravity
  compensation of the hand fading out as the elbow freezes).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from herd_robosuite.models import adroit
from herd_robosuite.models.space import ParameterSpace

# Smallest values written to the model: MuJoCo rejects zero sizes, zero-width
# joint ranges and massless moving bodies, so "zero" means these.
SIZE_FLOOR = 1e-5  # m
MASS_FLOOR = 1e-5  # kg
INERTIA_FLOOR = 1e-10  # kg m^2
FROZEN_WIDTH = 1e-6  # width of a frozen joint's range (rad or m)
# contype of a hand geom that takes part in collisions, and of one switched off. An
# "off" geom keeps a bit no world geom listens to (rather than 0), so MuJoCo still
# puts it in its body's mid-phase tree and an in-place update can switch it back on.
CONTYPE_ON = 1
CONTYPE_OFF = 1 << 30
# Version of the evolving robots. Each change that alters a robot at some alpha counts one, so
# that a run is never continued on other robots without saying so (``herd evolve --accept-morph-change``).
#   1: a geom collided, at full stiffness, while its smallest half-size was at least 1 mm (the
#      gripper base cylinder's unused third size entry kept it from ever colliding).
#   2: contacts fade with the geom's thickness (below), which counts only the size entries
#      that bound its type.
#   3: the robot's world has no air (models/robots.py HerdRobot.reset): the drag on a
#      finger carrying the stock finger's inertia diverged under Euler.
#   4: a synchronised joint's limits soften as its range opens, to the stock gripper's
#      (SYNC_LIMIT below): at alpha = 1 they were still the firm limits of the frozen joint.
MORPH_VERSION = 4
# A geom collides while its thickness (its smallest half-size that bounds it: a capsule's
# radius, a cylinder's radius or half-height, a box's smallest half-side) is at least
# CONTACT_MIN_SIZE: a shrinking finger would otherwise poke objects with a massless needle.
# Between CONTACT_MIN_SIZE and CONTACT_FADE_SIZE its contact fades instead of switching:
# solimp's impedance d, the fraction of the hard constraint's force the contact applies,
# scales linearly from zero to full. A hard switch made a whole row of phalanges let go
# of the object at one alpha (0.90 on Sawyer's straight line), a cliff no policy steps
# across. A geom thinner than CONTACT_FADE_SIZE
# at its full size (Jaco's 1 mm finger pads) fades over the same fractions of its own
# thickness, so that it collides at full stiffness on the robot it belongs to.
CONTACT_MIN_SIZE = 1e-3  # m
CONTACT_FADE_SIZE = 3e-3  # m
THICKNESS_ENTRIES = {"sphere": 1, "capsule": 1, "cylinder": 2, "box": 3, "ellipsoid": 3}  # size entries that bound a geom
# solimp (dmin, dmax, width) of every collision geom of the hand and of the stock-shaped
# finger geoms (at full strength), and the smallest impedance MuJoCo accepts (mjMINIMP).
CONTACT_SOLIMP = (0.95, 0.99, 0.001)
MIN_IMPEDANCE = 1e-4
PAIR_MARGIN = 0.0005  # margin of Adroit's explicit finger contact pairs (its geom margin)
PAIR_OFF_MARGIN = -1.0  # margin of a pair switched off: contact only past 1 m of penetration
# Confinement half-widths at or beyond these no longer restrict the arm: the weld is switched off.
CONFINEMENT_FREE = np.array([1.5, 1.5, 1.5, np.pi - 1e-3, np.pi - 1e-3, np.pi - 1e-3])

Key = tuple[str, str, str]

# Limit softness (solreflimit, solimplimit's dmin dmax width) of a synchronised joint, from
# frozen to open with the same progress as its range. Frozen, its range is 1e-6 wide and must
# hold under a grasp's load: firm. Open, it is the stock gripper's joint, which keeps MuJoCo's
# default softness (robosuite's grippers set none): the stock Jaco's distal links bend back
# past their limits under a grasp's load and wrap the object with tip, pad and link, a grasp
# that firm limits, still in place at alpha = 1 before robots version 4, did not allow.
SYNC_LIMIT = {"frozen": {"solreflimit": (0.004, 1.0), "solimplimit": (0.9999, 0.9999, 0.001)},
              "stock": {"solreflimit": (0.02, 1.0), "solimplimit": (0.9, 0.95, 0.001)}}




def slerp(q0, q1, t: float) -> np.ndarray:
    q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)
    q1 = np.asarray(q1, dtype=float) / np.linalg.norm(q1)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + t * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(dot)
    return (np.sin((1 - t) * theta) * q0 + np.sin(t * theta) * q1) / np.sin(theta)


def quat_mul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * axis]






@dataclass(frozen=True)
class HandBase:
    """Values of the Adroit hand that the parameters start from (read from its MJCF)."""

    parent: dict[str, str]  # body -> parent body
    site_body: dict[str, str]
    capsules: dict[str, tuple[str, tuple[float, float]]]  # body -> (capsule geom, (radius, half-length))
    boxes: dict[str, tuple[float, float, float]]  # palm/metacarpal box geoms -> size
    visuals: dict[str, list[str]]  # body -> visual geom names
    inertials: dict[str, dict[str, np.ndarray]]  # body -> mass, diaginertia, pos, quat
    joint_range: dict[str, np.ndarray]
    ctrlrange: dict[str, np.ndarray]  # actuator -> ctrlrange
    finger_bodies: dict[str, list[str]]
    finger_joints: dict[str, list[str]]
    grasp_site_pos: np.ndarray
    pairs: list[tuple[str, str]]  # Adroit's explicit contact pairs (geom names), duplicates dropped


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


@functools.lru_cache(maxsize=1)
def hand_base() -> HandBase:
    parts = adroit.hand_parts()
    wrist = parts["wrist"]
    parent, site_body, capsules, boxes, visuals, inertials, ranges = {}, {}, {}, {}, {}, {}, {}
    fingers = {f: [] for f in adroit.FINGERS}
    finger_joints = {f: [] for f in adroit.FINGERS}
    for body in wrist.iter("body"):
        name = body.get("name")
        up = body.getparent()
        parent[name] = up.get("name") if up is not None and up.tag == "body" else "forearm"
        for f in adroit.FINGERS:
            if name.startswith(f):
                fingers[f].append(name)
        inertial = body.find("inertial")
        inertials[name] = {
            "mass": np.array([float(inertial.get("mass"))]),
            "diaginertia": _floats(inertial.get("diaginertia")),
            "pos": _floats(inertial.get("pos", "0 0 0")),
            "quat": _floats(inertial.get("quat", "1 0 0 0")),
        }
        for geom in body.findall("geom"):
            gname = geom.get("name")
            if geom.get("type") == "capsule":
                capsules[name] = (gname, tuple(_floats(geom.get("size"))))
            elif geom.get("type") == "box" and gname.startswith("C_"):
                boxes[gname] = tuple(_floats(geom.get("size")))
            elif geom.get("group") == "1":
                visuals.setdefault(name, []).append(gname)
        for joint in body.findall("joint"):
            ranges[joint.get("name")] = _floats(joint.get("range"))
            for f in adroit.FINGERS:
                if joint.get("name").lower().startswith(f):
                    finger_joints[f].append(joint.get("name"))
        for site in body.findall("site"):
            site_body[site.get("name")] = name
    ctrl = {a.get("name"): _floats(a.get("ctrlrange")) for a in parts["actuator"]}
    ctrl.update({f"A_{j}": np.array(r, dtype=float) for j, r in zip(adroit.ELBOW_JOINTS, adroit.ELBOW_RANGES)})
    grasp = wrist.find(".//site[@name='S_grasp']")
    pairs = list(dict.fromkeys((p.get("geom1"), p.get("geom2")) for p in parts["contact"]))
    return HandBase(parent, site_body, capsules, boxes, visuals, inertials, ranges, ctrl, fingers,
                    finger_joints, _floats(grasp.get("pos")), pairs)


def actuated_syncs(space: ParameterSpace) -> list[dict]:
    """The synchronised joints the grip command drives, a position servo each (those with a ``ctrlrange``)."""
    return [spec for spec in sync_specs(space).values() if "ctrlrange" in spec]


def sync_specs(space: ParameterSpace) -> dict[str, dict]:
    """All synchronised joints of a space by name, with their finger."""
    out = {}
    for finger, spec in space.fingers.items():
        for sync in spec["sync"]:
            out[sync["name"]] = dict(sync, finger=finger)
    return out


def coupling_offset(spec: dict) -> float:
    """The stock length, relative to the frozen pose's, at which a finger's distal coupling holds its tendon.

    A synchronised pair (a proximal servo and its distal joint) is coupled by a
    tendon equality; MuJoCo holds the tendon at its length in ``qpos0`` plus this
    offset. The joints are compiled with ``ref = frozen``, so ``qpos0`` is the frozen
    pose, and the stock gripper's coupling (its joints' ``ref`` = ``stock_ref``) is
    the frozen pose's length plus ``sum(coef * (stock_ref - frozen))``.
    """
    return float(sum(coef * (sync.get("stock_ref", sync["frozen"]) - sync["frozen"])
                     for sync, coef in zip(spec["sync"], spec["tendon"]["coef"])))


def host_offset_quat(space: ParameterSpace, body: str) -> np.ndarray:
    """Extra turn of a body that hosts a synchronised joint frozen away from the stock reference.

    A sync joint is frozen at ``frozen`` (inside its stock range, so opening it
    never starts outside its limits) and compiled with ``ref = frozen``; its host
    body's stock mounting is turned by ``frozen - stock_ref`` about the joint
    axis so that every joint value places the finger where the stock one is.
    """
    q = np.array([1.0, 0, 0, 0])
    for sync in sync_specs(space).values():
        if sync["host"] == body:
            q = quat_mul(q, axis_angle_quat(sync["axis"], sync["frozen"] - sync.get("stock_ref", sync["frozen"])))
    return q


class _Recorder:
    """Collects the channels of a space: each output value as a function of one alpha_i.

    Channel kinds: ``lerp`` (linear, optionally floored; ranges are widened to
    ``FROZEN_WIDTH``), ``slerp`` (unit quaternions), ``zto`` (the quaternion that
    turns +z onto a linearly moving vector) and ``halfnorm`` (half the length of
    a linearly moving vector, floored). Later channels of the same key replace
    earlier ones.
    """

    def __init__(self):
        self.channels: dict[Key, tuple] = {}
        self.param = -1

    def lerp(self, key, source, target, floor=None, is_range=False):
        source, target = np.atleast_1d(np.asarray(source, float)), np.atleast_1d(np.asarray(target, float))
        self.channels[key] = ("lerp", self.param, source, target, -np.inf if floor is None else floor, is_range)

    def slerp(self, key, q0, q1):
        self.channels[key] = ("slerp", self.param, np.asarray(q0, float), np.asarray(q1, float))

    def zto(self, key, source, target):
        self.channels[key] = ("zto", self.param, np.asarray(source, float), np.asarray(target, float))

    def halfnorm(self, key, source, target, floor):
        self.channels[key] = ("halfnorm", self.param, np.asarray(source, float), np.asarray(target, float), floor)


def _record(space: ParameterSpace) -> _Recorder:
    base = hand_base()
    syncs = sync_specs(space)
    rec = _Recorder()

    def ranges(joint, src, tgt, ctrl_src, ctrl_tgt):
        rec.lerp(("joint", joint, "range"), src, tgt, is_range=True)
        rec.lerp(("actuator", f"A_{joint}", "ctrlrange"), ctrl_src, ctrl_tgt, is_range=True)

    def sync_limits(joint):
        """A synchronised joint's limits soften from the frozen joint's to the stock's (SYNC_LIMIT)."""
        for fld in ("solreflimit", "solimplimit"):
            rec.lerp(("joint", joint, fld), SYNC_LIMIT["frozen"][fld], SYNC_LIMIT["stock"][fld])

    def inertial(body, source, target, t1=1.0):
        """Inertial from ``source`` toward ``target``, reaching the point ``t1`` of the way at alpha_i = 1."""
        reach = lambda a, b: np.asarray(a, float) + (np.asarray(b, float) - np.asarray(a, float)) * t1
        rec.lerp(("body", body, "mass"), source["mass"], reach(source["mass"], [target["mass"]]), floor=MASS_FLOOR)
        rec.lerp(("body", body, "inertia"), source["diaginertia"], reach(source["diaginertia"], target["diaginertia"]),
                 floor=INERTIA_FLOOR)
        rec.lerp(("body", body, "ipos"), source["pos"], reach(source["pos"], target.get("pos", source["pos"])))
        rec.slerp(("body", body, "iquat"), source["quat"], slerp(source["quat"], target.get("quat", source["quat"]), t1))

    def fade(geoms, a0, a1):
        for g in geoms:
            rec.lerp(("geom", g, "alpha"), [a0], [a1])

    for i, p in enumerate(space.parameters):
        rec.param = i
        spec = p.spec
        if p.kind == "segment":
            src, tgt = spec["source"], spec["target"]
            if "body" in spec:
                body = spec["body"]
                rec.lerp(("body", body, "pos"), src, tgt)
                rec.slerp(("body", body, "quat"), [1, 0, 0, 0], host_offset_quat(space, body))
                holder = base.parent[body]
            else:
                rec.lerp(("site", spec["site"], "pos"), src, tgt)
                holder = base.site_body[spec["site"]]
            capsule = base.capsules[holder][0]
            rec.lerp(("geom", capsule, "pos"), np.asarray(src) / 2, np.asarray(tgt) / 2)
            rec.zto(("geom", capsule, "quat"), src, tgt)
            rec.halfnorm(("geom", capsule, "size_half"), src, tgt, SIZE_FLOOR)
        elif p.kind in ("joint_range", "elbow"):
            for joint, src, tgt in zip(spec["joints"], spec["source"], spec["target"]):
                if joint in syncs:
                    ranges(joint, src, tgt, [syncs[joint]["frozen"]] * 2, syncs[joint]["ctrlrange"])
                    sync_limits(joint)
                else:
                    ranges(joint, src, tgt, base.ctrlrange[f"A_{joint}"], [tgt[0], tgt[0]])
            for joint in spec.get("grows", []):
                sync = syncs[joint]
                rec.lerp(("joint", joint, "range"), [sync["frozen"]] * 2, sync["range"], is_range=True)
                sync_limits(joint)
                if "ctrlrange" in sync:
                    rec.lerp(("actuator", f"A_{joint}", "ctrlrange"), [sync["frozen"]] * 2, sync["ctrlrange"], is_range=True)
                finger = space.fingers[sync["finger"]]
                if "tendon" in finger and joint == finger["sync"][0]["name"]:
                    # The coupling opens with its joints: at the frozen pose while they are
                    # frozen (the stock length there would drag them to a limit as they
                    # start to open), the stock gripper's at alpha = 1.
                    rec.lerp(("equality", f"E_{finger['tendon']['name']}", "polycoef0"), [0.0],
                             [coupling_offset(finger)])
            if p.kind == "elbow":
                rec.lerp(("confinement", "box", "half"), spec["confinement"]["source"], spec["confinement"]["target"])
                rec.lerp(("hand", "all", "gravcomp"), [1.0], [0.0])
        elif p.kind == "shape":
            finger = spec["finger"]
            stock = space.fingers.get(finger)
            bodies = base.finger_bodies[finger]
            for body in bodies:
                if body in base.capsules:
                    gname, (radius, _) = base.capsules[body]
                    rec.lerp(("geom", gname, "radius"), [radius], [0.0], floor=SIZE_FLOOR)
                for gname, size in base.boxes.items():
                    if gname == f"C_{body}":
                        rec.lerp(("geom", gname, "size"), size, [0, 0, 0], floor=SIZE_FLOOR)
            fade([g for b in bodies for g in base.visuals.get(b, [])], 1.0, 0.0)
            targets = stock["inertials"] if stock else {}
            for body in bodies:
                inertial(body, base.inertials[body], targets.get(body, {"mass": 0.0, "diaginertia": [0, 0, 0]}))
            if stock:
                for geom in stock["geoms"]:
                    rec.lerp(("geom", f"G_{geom['name']}", "size"), [0, 0, 0], geom["size"], floor=SIZE_FLOOR)
                fade([f"VS_{finger}_{k}" for k in range(len(stock["visuals"]))], 0.0, 1.0)
            if spec.get("vanish"):
                for joint in base.finger_joints[finger]:
                    ranges(joint, base.joint_range[joint], [0, 0], base.ctrlrange[f"A_{joint}"], [0, 0])
        elif p.kind == "knuckle":
            body = spec["body"]
            rec.lerp(("body", body, "pos"), spec["source"]["pos"], spec["target"]["pos"])
            rec.slerp(("body", body, "quat"), spec["source"]["quat"],
                      quat_mul(spec["target"]["quat"], host_offset_quat(space, body)))
        elif p.kind == "palm":
            palm = space.palm
            for gname, size in base.boxes.items():
                if gname.startswith("C_palm"):
                    rec.lerp(("geom", gname, "size"), size, [0, 0, 0], floor=SIZE_FLOOR)
            for geom in palm["geoms"]:
                rec.lerp(("geom", f"G_{geom['name']}", "size"), [0, 0, 0], geom["size"], floor=SIZE_FLOOR)
            fade(base.visuals.get("palm", []), 1.0, 0.0)
            fade([f"VS_palm_{k}" for k in range(len(palm["visuals"]))], 0.0, 1.0)
            inertial("palm", base.inertials["palm"], palm["inertial"])
            rec.lerp(("body", "eef", "pos"), base.grasp_site_pos, palm["eef"]["pos"])
            rec.lerp(("body", "control_eef", "pos"), base.grasp_site_pos, palm["eef"]["pos"])
        elif p.kind == "arm_length":
            s1 = spec["target"] / spec["source"]  # the forearm's scale at alpha_i = 1 (at 0 it is 1)
            rec.lerp(("body", "wrist", "pos"), [0, 0, 0.396], [0, 0, 0.396 * s1])
            rec.lerp(("body", "palm", "pos"), [0, 0, 0.034], [0, 0, 0.034 * s1])
            rec.lerp(("body", "control_forearm", "pos"), [0, 0, 0.43], [0, 0, 0.43 * s1])  # wrist + palm offsets
            rec.lerp(("geom", "C_forearm1", "size"), [0.05, 0.033], [0.05 * s1, 0.033 * s1], floor=SIZE_FLOOR)
            rec.lerp(("geom", "C_forearm1", "pos"), [0, 0, 0.29], [0, 0, 0.29 * s1])
            rec.lerp(("geom", "C_wrist", "size"), [0.015, 0.01], [0.015 * s1, 0.01 * s1], floor=SIZE_FLOOR)
            fade(["V_forearm"] + base.visuals.get("wrist", []), 1.0, s1)
            forearm = {"mass": [adroit.FOREARM_MASS], "diaginertia": adroit.FOREARM_DIAGINERTIA,
                       "pos": adroit.FOREARM_IPOS, "quat": adroit.FOREARM_IQUAT}
            gone = {"mass": 0.0, "diaginertia": [0, 0, 0]}
            inertial("forearm", forearm, gone, t1=1 - s1)
            inertial("wrist", base.inertials["wrist"], gone, t1=1 - s1)
        else:
            raise ValueError(f"{space.target}: parameter {p.name} has unknown kind {p.kind!r}")
    return rec


@dataclass
class MorphTable:
    """All channels of a space, stacked for vectorised evaluation.

    ``evaluate(alpha)`` returns the flat value arrays; ``slices[key]`` says where
    each key's value lies (``(kind, start, stop)``).
    """

    keys: list
    slices: dict = field(repr=False)
    lerp: dict = field(repr=False)
    slerp: dict = field(repr=False)
    zto: dict = field(repr=False)
    halfnorm: dict = field(repr=False)
    contact: dict = field(repr=False)
    pairs: dict = field(repr=False)

    def flat_offsets(self) -> dict[str, int]:
        """Where each kind's values start when ``evaluate``'s arrays are concatenated (lerp, slerp, zto, halfnorm)."""
        n_lerp = len(self.lerp["source"])
        n_slerp = 4 * len(self.slerp["param"])
        n_zto = 4 * len(self.zto["param"])
        return {"lerp": 0, "slerp": n_lerp, "zto": n_lerp + n_slerp, "halfnorm": n_lerp + n_slerp + n_zto}

    def evaluate(self, alpha: np.ndarray) -> dict[str, np.ndarray]:
        out = {}
        lp = self.lerp
        v = lp["source"] + lp["delta"] * alpha[lp["param"]]
        np.maximum(v, lp["floor"], out=v)
        lo, hi = v[lp["range_lo"]], v[lp["range_hi"]]
        narrow = (hi - lo) < FROZEN_WIDTH
        mid = 0.5 * (lo + hi)
        v[lp["range_lo"]] = np.where(narrow, mid - FROZEN_WIDTH / 2, lo)
        v[lp["range_hi"]] = np.where(narrow, mid + FROZEN_WIDTH / 2, hi)
        out["lerp"] = v
        sl = self.slerp
        t = alpha[sl["param"]][:, None]
        q = np.where(sl["linear"][:, None], sl["q0"] + t * (sl["q1"] - sl["q0"]),
                     (np.sin((1 - t) * sl["theta"][:, None]) * sl["q0"] + np.sin(t * sl["theta"][:, None]) * sl["q1"])
                     / sl["sin"][:, None])
        out["slerp"] = q / np.linalg.norm(q, axis=1, keepdims=True)
        zt = self.zto
        vec = zt["source"] + zt["delta"] * alpha[zt["param"]][:, None]
        out["zto"] = _z_to_many(vec)
        hn = self.halfnorm
        vec = hn["source"] + hn["delta"] * alpha[hn["param"]][:, None]
        out["halfnorm"] = np.maximum(np.linalg.norm(vec, axis=1) / 2, hn["floor"])
        # Each geom's contact fades with its thickness (see CONTACT_MIN_SIZE).
        thickness = np.full(len(self.contact["geoms"]), np.inf)
        np.minimum.at(thickness, self.contact["owner"], v[self.contact["size_index"]])
        fade_from, fade_to = self.contact["fade_from"], self.contact["fade_to"]
        active = (thickness >= fade_from).astype(float)
        out["contact"] = active
        strength = np.clip((thickness - fade_from) / (fade_to - fade_from), 0.0, 1.0)
        out["strength"] = strength  # the fraction of a hard contact's force, where the geom collides
        out["solimp"] = faded_solimp(strength)
        # Explicit contact pairs ignore contype: switch a pair off once either of its geoms
        # vanished, and fade it with the weaker of the two.
        flags = np.r_[active, 1.0]  # the last entry stands for geoms that never vanish
        on = np.minimum(flags[self.pairs["geom1"]], flags[self.pairs["geom2"]]) > 0.5
        out["pair_margin"] = np.where(on, PAIR_MARGIN, PAIR_OFF_MARGIN)
        pair_strength = np.r_[strength, 1.0]
        out["pair_solimp"] = faded_solimp(np.minimum(pair_strength[self.pairs["geom1"]], pair_strength[self.pairs["geom2"]]))
        half = v[self.slices[("confinement", "box", "half")][1]:self.slices[("confinement", "box", "half")][2]]
        out["weld"] = np.array([float(np.any(half < CONFINEMENT_FREE))])
        return out


def faded_solimp(strength: np.ndarray) -> np.ndarray:
    """solimp's (dmin, dmax) per geom for a contact at ``strength`` of its full force.

    MuJoCo's regulariser is (1 - d) / d times the constraint's inverse mass, so a
    contact applies d times the force of a hard one: d itself scales. (Scaling
    d / (1 - d) instead kept the ring finger's proximal phalanx at 64 % of its force
    35 um before it stopped colliding, and the grasp still fell off at one alpha.)
    At strength 1 the values are CONTACT_SOLIMP's.
    """
    strength = np.asarray(strength, dtype=float)[:, None]
    return np.maximum(strength * np.array(CONTACT_SOLIMP[:2]), MIN_IMPEDANCE)


def _z_to_many(vectors: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(vectors, axis=1)
    out = np.tile([1.0, 0, 0, 0], (len(vectors), 1))
    ok = norm > 1e-12
    unit = vectors[ok] / norm[ok, None]
    axis = np.stack([-unit[:, 1], unit[:, 0], np.zeros(len(unit))], axis=1)  # z x v
    s = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(s, unit[:, 2])
    safe = s > 1e-12
    axis[safe] /= s[safe, None]
    q = np.zeros((len(unit), 4))
    q[:, 0] = np.cos(angle / 2)
    q[:, 1:] = np.sin(angle / 2)[:, None] * axis
    q[~safe] = np.where((unit[~safe, 2] > 0)[:, None], [1.0, 0, 0, 0], [0.0, 1, 0, 0])
    out[ok] = q
    return out


_TABLES: dict[str, MorphTable] = {}


def morph_table(space: ParameterSpace) -> MorphTable:
    """The compiled channels of ``space`` (cached per target)."""
    if space.target not in _TABLES:
        _TABLES[space.target] = _compile(space)
    return _TABLES[space.target]


def _compile(space: ParameterSpace) -> MorphTable:
    rec = _record(space)
    keys = list(rec.channels)
    slices, lerp_parts, slerp_rows, zto_rows, hn_rows = {}, [], [], [], []
    n_lerp = 0
    range_lo, range_hi = [], []
    for key in keys:
        ch = rec.channels[key]
        kind = ch[0]
        if kind == "lerp":
            _, param, src, tgt, floor, is_range = ch
            slices[key] = ("lerp", n_lerp, n_lerp + len(src))
            lerp_parts.append((param, src, tgt, floor))
            if is_range:
                range_lo.append(n_lerp)
                range_hi.append(n_lerp + 1)
            n_lerp += len(src)
        elif kind == "slerp":
            slices[key] = ("slerp", len(slerp_rows), len(slerp_rows) + 1)
            slerp_rows.append(ch[1:])
        elif kind == "zto":
            slices[key] = ("zto", len(zto_rows), len(zto_rows) + 1)
            zto_rows.append(ch[1:])
        else:
            slices[key] = ("halfnorm", len(hn_rows), len(hn_rows) + 1)
            hn_rows.append(ch[1:])
    lerp = {
        "param": np.concatenate([np.full(len(s), p) for p, s, _, _ in lerp_parts]),
        "source": np.concatenate([s for _, s, _, _ in lerp_parts]),
        "delta": np.concatenate([t - s for _, s, t, _ in lerp_parts]),
        "floor": np.concatenate([np.full(len(s), f) for _, s, _, f in lerp_parts]),
        "range_lo": np.array(range_lo, dtype=int),
        "range_hi": np.array(range_hi, dtype=int),
    }
    q0 = np.array([r[1] / np.linalg.norm(r[1]) for r in slerp_rows])
    q1 = np.array([r[2] / np.linalg.norm(r[2]) for r in slerp_rows])
    dot = np.sum(q0 * q1, axis=1)
    q1[dot < 0] *= -1
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1, 1))
    slerp_tab = {"param": np.array([r[0] for r in slerp_rows]), "q0": q0, "q1": q1, "theta": theta,
                 "sin": np.where(dot > 0.9995, 1.0, np.sin(theta)), "linear": dot > 0.9995}
    zto_tab = {"param": np.array([r[0] for r in zto_rows]), "source": np.array([r[1] for r in zto_rows]),
               "delta": np.array([r[2] - r[1] for r in zto_rows])}
    hn_tab = {"param": np.array([r[0] for r in hn_rows]), "source": np.array([r[1] for r in hn_rows]),
              "delta": np.array([r[2] - r[1] for r in hn_rows]), "floor": np.array([r[3] for r in hn_rows])}
    types = collision_geom_types(space)
    contact_geoms, size_index, owner = [], [], []
    for key in keys:
        kind, name, fld = key
        if kind == "geom" and fld in ("size", "radius"):
            contact_geoms.append(name)
            _, a, b = slices[key]
            n = 1 if fld == "radius" else min(b - a, THICKNESS_ENTRIES[types[name]])
            size_index += list(range(a, a + n))
            owner += [len(contact_geoms) - 1] * n
    size_index, owner = np.array(size_index), np.array(owner)
    # A geom's full thickness: on the hand (alpha = 0) or on the stock gripper (alpha = 1).
    full = np.zeros(len(contact_geoms))
    for ends in (lerp["source"], lerp["source"] + lerp["delta"]):
        thick = np.full(len(contact_geoms), np.inf)
        np.minimum.at(thick, owner, np.maximum(ends, lerp["floor"])[size_index])
        full = np.maximum(full, thick)
    # Each geom's fade window (see CONTACT_MIN_SIZE): full force from fade_to, none below fade_from.
    fade_to = np.minimum(full, CONTACT_FADE_SIZE)
    contact = {"geoms": contact_geoms, "size_index": size_index, "owner": owner,
               "fade_from": fade_to * (CONTACT_MIN_SIZE / CONTACT_FADE_SIZE), "fade_to": fade_to}
    slot = {g: i for i, g in enumerate(contact_geoms)}
    pair_list = hand_base().pairs
    pairs = {"names": [f"P_{a}_{b}" for a, b in pair_list],
             "geom1": np.array([slot.get(a, len(contact_geoms)) for a, _ in pair_list], dtype=int),
             "geom2": np.array([slot.get(b, len(contact_geoms)) for _, b in pair_list], dtype=int)}
    return MorphTable(keys, slices, lerp, slerp_tab, zto_tab, hn_tab, contact, pairs)


def collision_geom_types(space: ParameterSpace) -> dict[str, str]:
    """MuJoCo type of every collision geom whose size morphs: the hand's (``C_``) and the stock gripper's (``G_``)."""
    types = {g.get("name"): g.get("type", "sphere") for g in adroit.hand_parts()["wrist"].iter("geom")}
    types["C_forearm1"] = "capsule"
    for spec in [*space.fingers.values(), space.palm]:
        types.update({f"G_{geom['name']}": geom["type"] for geom in spec["geoms"]})
    return types


def morph(space: ParameterSpace, alpha) -> dict[Key, np.ndarray]:
    """Every α-dependent value of the evolving robot (hand side and confinement), by key."""
    alpha = space.validate(alpha)
    table = morph_table(space)
    values = table.evaluate(alpha)
    out = {key: values[kind][a:b].reshape(-1) if kind == "lerp" else values[kind][a].reshape(-1)
           for key, (kind, a, b) in table.slices.items()}
    for name, active, solimp in zip(table.contact["geoms"], values["contact"], values["solimp"]):
        out[("geom", name, "contact")] = np.array([active])
        out[("geom", name, "solimp")] = solimp
    out[("confinement", "weld", "active")] = values["weld"]
    for name, margin, solimp in zip(table.pairs["names"], values["pair_margin"], values["pair_solimp"]):
        out[("pair", name, "margin")] = np.array([margin])
        out[("pair", name, "solimp")] = solimp
    return out

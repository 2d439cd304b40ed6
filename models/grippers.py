"""The evolving hand as robosuite grippers: ``HerdHandSawyer`` and ``HerdHandJaco``.

Each is the Adroit hand on its six elbow joints plus the target gripper's
synchronised finger joints, at the alpha the robot is built for. The action
layout is the same for every alpha (see ``HerdHandGripper.action_names``):
6 elbow servos, 24 hand servos, then one synchronised grip command in [-1, 1]
(+1 closes) that drives every synchronised joint like the commercial gripper.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np
from lxml import etree
from robosuite.models.grippers import register_gripper
from robosuite.models.grippers.gripper_model import GripperModel

from herd_robosuite.models import adroit, build_context
from herd_robosuite.models.hand_builder import apply_to_xml, superset_xml
from herd_robosuite.models.morph import actuated_syncs, morph, sync_specs
from herd_robosuite.models.space import load_space

_CACHE = Path(tempfile.gettempdir()) / f"herd_robosuite_{os.getuid() if hasattr(os, 'getuid') else 'user'}"


def hand_xml_file(target: str, alpha) -> str:
    """Write the hand MJCF of ``target`` at ``alpha`` to a cache file and return its path.

    robosuite's ``MujocoXML`` reads a file; the name is a hash of the content,
    so concurrent processes never see a half-written file of another alpha.
    """
    space = load_space(target)
    root = superset_xml(space)
    apply_to_xml(root, morph(space, alpha))
    text = etree.tostring(root, pretty_print=True)
    _CACHE.mkdir(parents=True, exist_ok=True)
    path = _CACHE / f"hand_{target}_{hashlib.sha1(text).hexdigest()[:16]}.xml"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(text)
        os.replace(tmp, path)
    return str(path)


class HerdHandGripper(GripperModel):
    """The evolving hand of one target; ``alpha`` is taken from the build context."""

    target: str = ""

    def __init__(self, idn=0):
        self.space = load_space(self.target)
        self.alpha = build_context.current_alpha(self.target)
        super().__init__(hand_xml_file(self.target, self.alpha), idn=idn)
        self._syncs = sync_specs(self.space)
        self._actuated_syncs = actuated_syncs(self.space)
        self._ranges = {}
        self.set_alpha(self.alpha)

    def set_alpha(self, alpha) -> None:
        """Record the alpha this gripper now has (its initial joint positions follow it)."""
        self.alpha = self.space.validate(alpha)
        self._ranges = None

    def _joint_ranges(self) -> dict:
        if self._ranges is None:
            values = morph(self.space, self.alpha)
            self._ranges = {name: values[("joint", name, "range")] for (k, name, f) in values if k == "joint" and f == "range"}
        return self._ranges

    @property
    def neutral_grip(self) -> float:
        """The grip command that holds every synchronised joint at its frozen value, whatever alpha.

        A synchronised joint's range and its servo's control range both open from
        ``[frozen, frozen]`` with the same progress, and robosuite's gripper controller
        maps the command linearly onto the control range. So the command whose target
        is ``frozen`` on the stock range is ``frozen`` on every intermediate range too:
        the grip command that does nothing while the joints are frozen, and keeps doing
        nothing as they open.
        """
        commands = []
        for sync in self._actuated_syncs:
            lo, hi = sync["ctrlrange"]
            commands.append(sync["command_sign"] * (2.0 * (sync["frozen"] - lo) / (hi - lo) - 1.0))
        if np.ptp(commands) > 1e-9:
            raise ValueError(f"{self.target}: the synchronised servos have no common neutral command ({commands})")
        return float(commands[0])

    @property
    def action_names(self) -> list[str]:
        return [f"elbow_{j}" for j in adroit.ELBOW_JOINTS] + [f"hand_{j}" for j in adroit.HAND_JOINTS] + ["grip"]

    def format_action(self, action):
        """Hand actions pass through; the grip command is shared by all synchronised servos."""
        action = np.asarray(action, dtype=float)
        if action.shape != (self.dof,):
            raise ValueError(f"{type(self).__name__} expects {self.dof} gripper actions ({self.action_names}), got {action.shape}")
        grip = float(np.clip(action[-1], -1.0, 1.0))
        sync = [s["command_sign"] * grip for s in self._actuated_syncs]
        return np.concatenate([np.clip(action[:-1], -1.0, 1.0), sync])

    # 6 elbow + 24 hand servos + 1 grip command (robosuite reads this ~150 times per step).
    _DOF = len(adroit.ELBOW_JOINTS) + len(adroit.HAND_JOINTS) + 1

    @property
    def dof(self):
        return self._DOF

    @property
    def init_qpos(self):
        """Every joint at rest (0, or its frozen value), the gripper open as robosuite's, within the current ranges."""
        qpos = []
        for joint in self.joints:
            name = joint[len(self.naming_prefix):]
            rest = self._syncs[name]["init"] if name in self._syncs else 0.0
            lo, hi = self._joint_ranges().get(name, (-np.inf, np.inf))
            qpos.append(float(np.clip(rest, lo, hi)))
        return np.array(qpos)

    @property
    def _important_geoms(self):
        def finger_geoms(finger):
            spec = self.space.fingers[finger]
            capsules = [g.get("name") for g in self.worldbody.iter("geom")
                        if g.get("name", "").startswith(self.naming_prefix + f"C_{finger}")]
            stock = [f"G_{g['name']}" for g in spec["geoms"]]
            return [c[len(self.naming_prefix):] for c in capsules] + stock

        def pads(finger):
            return [f"G_{g['name']}" for g in self.space.fingers[finger]["geoms"] if "pad" in g["name"]]

        left = "ff"
        return {
            "left_finger": finger_geoms(left),
            "right_finger": finger_geoms("th"),
            "left_fingerpad": pads(left),
            "right_fingerpad": pads("th"),
        }


@register_gripper
class HerdHandSawyer(HerdHandGripper):
    """Adroit hand that evolves into the Rethink two-finger gripper (Sawyer)."""

    target = "sawyer"


@register_gripper
class HerdHandJaco(HerdHandGripper):
    """Adroit hand that evolves into the Jaco three-finger gripper."""

    target = "jaco"

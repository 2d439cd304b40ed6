"""Parameter spaces of the evolution, declared as data in ``models/spaces/*.yaml``.

A space lists the D parameters of one target robot (HERD Tables 1 and 2), each
with its physical value on the human hand (``source``) and on the commercial
robot (``target``). A normalised vector alpha in [0, 1]^D maps every parameter
linearly: ``value = source + alpha_i * (target - source)``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

SPACES_DIR = Path(__file__).parent / "spaces"
TARGETS = ("sawyer", "jaco")


@dataclass(frozen=True)
class Parameter:
    """One evolution parameter: its Table id, name, kind and physical end values."""

    id: int
    name: str
    kind: str
    spec: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class ParameterSpace:
    """The evolution space of one target robot, read from its YAML file."""

    target: str
    title: str
    robot: str
    gripper: str
    parameters: tuple[Parameter, ...]
    fingers: dict[str, Any] = field(repr=False)
    palm: dict[str, Any] = field(repr=False)
    meshes: dict[str, str] = field(repr=False)
    arm_control_site: str = "control_site"  # the hand's site the arm's controller tracks (the space file says why)
    arm_readings_idle_when_confined: bool = True  # the arm's readings never change while it is confined

    @property
    def dim(self) -> int:
        return len(self.parameters)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in alpha."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"{self.target} space has no parameter {name!r}; names are {self.names}") from None

    def validate(self, alpha) -> np.ndarray:
        """Return alpha as a float array, or raise ValueError naming what is wrong."""
        arr = np.asarray(alpha, dtype=float)
        if arr.ndim == 0:
            arr = np.full(self.dim, float(arr))
        if arr.shape != (self.dim,):
            raise ValueError(
                f"alpha for target {self.target!r} must have {self.dim} values (one per parameter of "
                f"{SPACES_DIR / (self.target + '.yaml')}), got shape {arr.shape}"
            )
        bad = ~(np.isfinite(arr) & (arr >= 0.0) & (arr <= 1.0))
        if bad.any():  # checked at once (this runs on every in-place update); named one by one
            i = int(np.flatnonzero(bad)[0])
            value = arr[i]
            if not np.isfinite(value):
                raise ValueError(f"alpha[{i}] ({self.names[i]}) is {value}; it must be a finite number in [0, 1]")
            raise ValueError(f"alpha[{i}] ({self.names[i]}) = {value} lies outside [0, 1]")
        return arr

    def alpha_of(self, values: dict[str, float], default: float = 0.0) -> np.ndarray:
        """Build alpha from a {parameter name: value} dict (others at ``default``)."""
        arr = np.full(self.dim, float(default))
        for name, value in values.items():
            arr[self.index(name)] = value
        return self.validate(arr)

    def groups(self) -> dict[str, list[int]]:
        """Parameter indices grouped by kind (lengths, joint ranges, shapes, ...)."""
        out: dict[str, list[int]] = {}
        for i, p in enumerate(self.parameters):
            out.setdefault(p.kind, []).append(i)
        return out

    @property
    def sync_joints(self) -> set[str]:
        """Names of the gripper's synchronised joints (frozen on the hand, the stock fingers' joints at alpha = 1)."""
        return {sync["name"] for finger in self.fingers.values() for sync in finger["sync"]}

    def parameter_groups(self) -> dict[str, list[int]]:
        """Parameter indices by the part of the robot they change, in the order a reader meets them.

        Finer than :meth:`groups`: joint ranges split into the fingers', the
        synchronised joints' (the stock gripper's slides) and the wrist's. These are
        the rows of the sensitivity table (``benchmarks/bench_sensitivity.py``) and the
        group names ``parse_alpha`` accepts.
        """
        sync = self.sync_joints
        out: dict[str, list[int]] = {name: [] for name in PARAMETER_GROUPS}
        for i, p in enumerate(self.parameters):
            if p.kind == "joint_range":
                joints = set(p.spec["joints"])
                group = ("synchronised_joints" if joints <= sync else "wrist" if all(j.startswith("WR") for j in joints)
                         else "finger_joint_ranges")
            else:
                group = _KIND_GROUP[p.kind]
            out[group].append(i)
        return {name: idx for name, idx in out.items() if idx}

    def idle(self, alpha) -> dict[str, bool]:
        """Which parts of the robot at ``alpha`` move nothing.

        ``arm``: the arm is welded in its confinement while the elbow parameter is 0;
        ``grip``: the synchronised joints are frozen while every parameter that opens
        them (their own ranges, or finger ranges they grow with) is 0.
        """
        alpha = self.validate(alpha)
        sync = self.sync_joints
        opens = [i for i, p in enumerate(self.parameters)
                 if p.kind == "joint_range" and (set(p.spec["joints"]) <= sync or p.spec.get("grows"))]
        elbow = [i for i, p in enumerate(self.parameters) if p.kind == "elbow"]
        return {"arm": bool(np.all(alpha[elbow] == 0.0)), "grip": bool(np.all(alpha[opens] == 0.0))}

    def parse_alpha(self, text: str) -> np.ndarray:
        """Alpha from a command line: ``V`` (every parameter), ``V1,...,VD``, or ``NAME=V,...``.

        ``NAME`` is a parameter or a group of :meth:`parameter_groups`; parameters not
        named stay at 0 (the hand). Raises ValueError saying what was expected.
        """
        parts = [part.strip() for part in str(text).split(",") if part.strip()]
        expected = (f"one number, {self.dim} comma-separated numbers, or NAME=VALUE pairs with NAME a parameter "
                    f"or one of the groups {sorted(self.parameter_groups())}")
        if not parts:
            raise ValueError(f"empty alpha; expected {expected}")
        if all("=" in part for part in parts):
            alpha = np.zeros(self.dim)
            groups = self.parameter_groups()
            for part in parts:
                name, _, value = part.partition("=")
                name = name.strip()
                if name in groups:
                    where = groups[name]
                elif name in self.names:
                    where = [self.index(name)]
                else:
                    raise ValueError(f"alpha names {name!r}, which is neither a parameter of target {self.target!r} "
                                     f"nor a group; expected {expected}")
                alpha[where] = _number(value, expected)
            return self.validate(alpha)
        if any("=" in part for part in parts):
            raise ValueError(f"alpha {text!r} mixes numbers and NAME=VALUE pairs; expected {expected}")
        values = [_number(part, expected) for part in parts]
        if len(values) not in (1, self.dim):
            raise ValueError(f"alpha has {len(values)} values; expected {expected}")
        return self.validate(values[0] if len(values) == 1 else values)


# Row order of ``parameter_groups``; parameter kinds other than joint ranges map onto one group each.
PARAMETER_GROUPS = ("finger_lengths", "finger_joint_ranges", "synchronised_joints", "finger_shapes", "knuckles",
                    "palm", "wrist", "arm_length", "elbow")
_KIND_GROUP = {"segment": "finger_lengths", "shape": "finger_shapes", "knuckle": "knuckles", "palm": "palm",
               "arm_length": "arm_length", "elbow": "elbow"}


ARM_CONTROL_SITES = ("control_site", "grip_site")


def _control_site(name: str, path: Path) -> str:
    if name not in ARM_CONTROL_SITES:
        raise ValueError(f"{path}: arm_control_site is {name!r}; expected one of {ARM_CONTROL_SITES}")
    return name


def _number(text: str, expected: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"alpha value {text.strip()!r} is not a number; expected {expected}") from None


@functools.lru_cache(maxsize=None)
def load_space(target: str) -> ParameterSpace:
    """The parameter space of ``target`` ("sawyer" or "jaco")."""
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; expected one of {TARGETS}")
    path = SPACES_DIR / f"{target}.yaml"
    data = yaml.safe_load(path.read_text())
    params = []
    for i, entry in enumerate(data["parameters"]):
        if entry.get("id") != i + 1:
            raise ValueError(f"{path}: parameter {entry.get('name')} has id {entry.get('id')}, expected {i + 1}")
        params.append(Parameter(id=entry["id"], name=entry["name"], kind=entry["kind"], spec=entry))
    return ParameterSpace(
        target=data["target"],
        title=data["title"],
        robot=data["robot"],
        gripper=data["gripper"],
        parameters=tuple(params),
        fingers=data["fingers"],
        palm=data["palm"],
        meshes=data["meshes"],
        arm_control_site=_control_site(data.get("arm_control_site", "control_site"), path),
        arm_readings_idle_when_confined=bool(data.get("arm_readings_idle_when_confined", True)),
    )

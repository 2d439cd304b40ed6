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
    )

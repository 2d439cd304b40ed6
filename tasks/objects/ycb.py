"""YCB objects of DexYCB: embedded primitive defaults and mesh-based objects.

The embedded defaults need no download. Their dimensions and masses are the
published ones of the YCB object set (Calli et al., "Benchmarking in
Manipulation Research: The YCB Object and Model Set", IEEE RAM 2015, Table 1 —
the physical items the DexYCB scans are of); boxes are boxes, cans cylinders,
and the density of each primitive is mass / volume so the simulated mass is the
published one. Axes: z is the height the object stands at on the table in its
embedded scene (boxes lie on their largest face as in DexYCB's captures; cans
stand upright), x the longer horizontal side. The potted-meat can's rounded
corners are not modelled.

The public reimplementation (NOTES §2) gives 008_pudding_box half-sizes
0.035 x 0.042 x 0.0175 m — 70 x 84 x 35 mm, smaller than the published
110 x 89 x 35 mm; we use the published size.

With a DexYCB copy, :func:`make_ycb_object` with ``mesh_path`` builds the object
from its ``textured_simple.obj`` instead (convex-hull collision, inertia from
the mesh at the published mass when known).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from robosuite.models.objects import BoxObject, CylinderObject

from herd_robosuite.tasks.objects.mesh_object import MeshObject

# Friction: sliding 1.0 (cardboard/paper and painted tin on a hand's rubbery
# pads), MuJoCo's default torsional/rolling terms.
DEFAULT_FRICTION = (1.0, 0.005, 0.0001)


@dataclass(frozen=True)
class YCBSpec:
    """Published size and mass of one YCB object and the primitive that stands for it."""

    ycb_class: str
    shape: str  # "box" (size = x, y, z) or "cylinder" (size = diameter, height)
    size_m: tuple
    mass_kg: float
    rgba: tuple

    @property
    def half_extents(self) -> np.ndarray:
        """Half of the axis-aligned bounding box (x, y, z)."""
        if self.shape == "box":
            return np.asarray(self.size_m, dtype=float) / 2
        diameter, height = self.size_m
        return np.array([diameter / 2, diameter / 2, height / 2])

    @property
    def volume_m3(self) -> float:
        if self.shape == "box":
            return float(np.prod(self.size_m))
        diameter, height = self.size_m
        return float(np.pi * (diameter / 2) ** 2 * height)

    @property
    def density(self) -> float:
        return self.mass_kg / self.volume_m3


# Calli et al. 2015, Table 1 (dimensions in mm there; mass in g).
EMBEDDED_YCB = {
    spec.ycb_class: spec
    for spec in (
        YCBSpec("005_tomato_soup_can", "cylinder", (0.066, 0.101), 0.349, (0.80, 0.15, 0.10, 1.0)),
        YCBSpec("008_pudding_box", "box", (0.110, 0.089, 0.035), 0.187, (0.45, 0.25, 0.12, 1.0)),
        YCBSpec("009_gelatin_box", "box", (0.085, 0.073, 0.028), 0.097, (0.85, 0.15, 0.25, 1.0)),
        YCBSpec("010_potted_meat_can", "box", (0.097, 0.050, 0.082), 0.370, (0.15, 0.25, 0.60, 1.0)),
        YCBSpec("061_foam_brick", "box", (0.075, 0.050, 0.050), 0.028, (0.80, 0.20, 0.20, 1.0)),
    )
}
CYLINDER_SECTIONS = 48  # facets of a can's generated mesh


def embedded_spec(ycb_class: str) -> YCBSpec:
    if ycb_class not in EMBEDDED_YCB:
        raise ValueError(f"no embedded YCB object {ycb_class!r}; embedded are {sorted(EMBEDDED_YCB)}")
    return EMBEDDED_YCB[ycb_class]


def primitive_mesh(ycb_class: str) -> trimesh.Trimesh:
    """Watertight mesh of an embedded object's primitive, centred, in metres.

    The synthetic demonstrations ship it as ``models/<class>/textured_simple.obj``
    and the retargeting measures penetration against it.
    """
    spec = embedded_spec(ycb_class)
    if spec.shape == "box":
        return trimesh.creation.box(extents=spec.size_m)
    diameter, height = spec.size_m
    return trimesh.creation.cylinder(radius=diameter / 2, height=height, sections=CYLINDER_SECTIONS)


def make_ycb_object(
    ycb_class: str,
    name: str | None = None,
    *,
    mesh_path=None,
    joints="default",
    friction=DEFAULT_FRICTION,
    **mesh_kwargs,
):
    """A robosuite object for a YCB class.

    Without ``mesh_path`` the embedded primitive (robosuite ``BoxObject`` /
    ``CylinderObject`` at the published size and mass); with it, a
    :class:`MeshObject` from that mesh (a file, or a ``trimesh.Trimesh`` in metres), at the published mass where the class is
    embedded (else ``density``/``mass`` from ``mesh_kwargs`` or the default density).
    """
    name = name or ycb_class
    if mesh_path is not None:
        if ycb_class in EMBEDDED_YCB and "mass" not in mesh_kwargs and "density" not in mesh_kwargs:
            mesh_kwargs["mass"] = EMBEDDED_YCB[ycb_class].mass_kg
        return MeshObject(name, mesh_path, joints=joints, friction=friction, **mesh_kwargs)
    if mesh_kwargs:
        raise ValueError(f"options {sorted(mesh_kwargs)} apply only with mesh_path")
    spec = embedded_spec(ycb_class)
    common = dict(name=name, density=spec.density, friction=list(friction), rgba=list(spec.rgba), joints=joints)
    if spec.shape == "box":
        return BoxObject(size=list(spec.half_extents), **common)
    diameter, height = spec.size_m
    return CylinderObject(size=[diameter / 2, height / 2], **common)

"""Volume of intersection between the hand's collision geoms and an object mesh.

This is the penalty of the HERD IK (seed C.1: "the volume of the intersection
between the robot body mesh and the object mesh"). Each hand collision geom
(capsules and boxes of Adroit) becomes a closed triangle mesh in its own frame;
the volume is the exact boolean intersection of meshes, computed by manifold3d —
the backend of ``trimesh.boolean`` — on meshes converted once and moved by a
rigid transform per query (``trimesh.boolean.intersection(..., engine="manifold")``
converts both meshes on every call, 10x slower; :func:`intersection_volume_trimesh`
is that reference and the tests check both agree).

Only geoms MuJoCo reports in contact with the object (signed distance < 0
against the object's convex hull, a superset of true intersections) are
intersected, and each geom's volume is cached by its pose relative to the
object, so a Powell line search that moves one finger recomputes only that
finger's geoms.
"""
from __future__ import annotations

import manifold3d
import mujoco
import numpy as np
import trimesh

CAPSULE_SEGMENTS = (8, 8)  # trimesh capsule resolution: (latitude, longitude) counts
M3_PER_CM3 = 1e-6


def _to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    shape = manifold3d.Manifold(
        manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32), tri_verts=np.asarray(mesh.faces, np.uint32))
    )
    if shape.status() != manifold3d.Error.NoError:
        raise ValueError(f"mesh is not a closed manifold ({shape.status()}); repair it (trimesh: fill_holes, merge_vertices)")
    return shape


def geom_mesh(model: mujoco.MjModel, geom: int) -> trimesh.Trimesh:
    """A MuJoCo collision geom as a closed trimesh in the geom's frame."""
    kind, size = model.geom_type[geom], model.geom_size[geom]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=list(CAPSULE_SEGMENTS))
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size[:3])
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=16)
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh_id = model.geom_dataid[geom]
        start, count = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
        return trimesh.Trimesh(model.mesh_vert[start : start + count]).convex_hull  # MuJoCo collides mesh hulls
    raise ValueError(f"geom {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom)} has a type with no mesh here ({kind})")


class PenetrationMeter:
    """Intersection volume of a :class:`~herd_robosuite.demos.handscene.HandScene`'s hand with its object, m^3."""

    def __init__(self, scene, cache_size: int = 20000):
        if not scene.object_mesh.is_watertight:
            raise ValueError("the object mesh must be watertight for an intersection volume")
        self.scene = scene
        self.object = _to_manifold(scene.object_mesh)
        self.geoms = {int(g): _to_manifold(geom_mesh(scene.model, int(g))) for g in scene.hand_geoms}
        self._cache: dict[tuple, float] = {}
        self.cache_size = cache_size
        self.booleans = 0  # how many boolean intersections were computed (for profiling)

    def _relative(self, geom: int, object_inv: np.ndarray) -> np.ndarray:
        return object_inv @ self.scene.geom_pose_matrix(geom)

    def geom_volume(self, geom: int, object_inv: np.ndarray) -> float:
        rel = self._relative(geom, object_inv)[:3]
        key = (geom, np.round(rel, 7).tobytes())
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if len(self._cache) >= self.cache_size:
            self._cache.clear()
        volume = float((self.geoms[geom].transform(rel.astype(np.float64)) ^ self.object).volume())
        self.booleans += 1
        self._cache[key] = volume
        return volume

    def volume(self, per_geom: bool = False, object_inv: np.ndarray | None = None):
        """Total intersection volume (m^3) at the scene's current kinematics (call after ``set_qpos``).

        ``object_inv`` (the inverse object pose) may be passed when many queries share one object pose.
        """
        if object_inv is None:
            object_inv = np.linalg.inv(self.scene.object_pose_matrix())
        volumes = {int(g): self.geom_volume(int(g), object_inv) for g in self.scene.touching(self.scene.object_geom)}
        return volumes if per_geom else float(sum(volumes.values()))


def intersection_volume_trimesh(scene) -> float:
    """Reference: every hand collision geom intersected with the object by ``trimesh.boolean`` (manifold engine)."""
    obj = scene.object_mesh.copy()
    obj.apply_transform(scene.object_pose_matrix())
    total = 0.0
    for geom in scene.hand_geoms:
        part = geom_mesh(scene.model, int(geom))
        part.apply_transform(scene.geom_pose_matrix(int(geom)))
        inter = trimesh.boolean.intersection([part, obj], engine="manifold")
        total += float(inter.volume) if len(inter.faces) else 0.0
    return total

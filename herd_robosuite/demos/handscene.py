"""A kinematic scene of the Adroit hand and one object, for retargeting and demo synthesis.

The scene is MuJoCo's own model of the hand (``herd_robosuite.models.adroit``),
its forearm at a *mount* pose that can be moved in place, plus the object as a
mocap body whose pose is set per frame. Only kinematics are used
(``mj_kinematics`` + ``mj_collision``): collision filtering is set so that
MuJoCo reports hand-object (and optionally hand-table) contacts only, which the
penetration measure uses to find which hand geoms can intersect the object.

Keypoint and joint naming follow MANO's finger order (thumb, index, middle,
ring, little) so that ``keypoints()`` lines up with the human joints
``herd_robosuite.demos.dexycb.schema.MANO_TIPS`` / ``MANO_KNUCKLES``.
"""
from __future__ import annotations

import mujoco
import numpy as np
import trimesh
from lxml import etree

from herd_robosuite.models import adroit

# Adroit body (or site) standing for each of MANO's 21 joints, in MANO order.
MANO_FROM_ADROIT = (
    ("body", "wrist"),
    ("body", "thbase"), ("body", "thhub"), ("body", "thdistal"), ("site", "S_thtip"),
    ("body", "ffknuckle"), ("body", "ffmiddle"), ("body", "ffdistal"), ("site", "S_fftip"),
    ("body", "mfknuckle"), ("body", "mfmiddle"), ("body", "mfdistal"), ("site", "S_mftip"),
    ("body", "rfknuckle"), ("body", "rfmiddle"), ("body", "rfdistal"), ("site", "S_rftip"),
    ("body", "lfknuckle"), ("body", "lfmiddle"), ("body", "lfdistal"), ("site", "S_lftip"),
)
# Points fixed to the palm (wrist and the five knuckles), used for the rigid first guess.
PALM_POINTS = ("wrist", "thbase", "ffknuckle", "mfknuckle", "rfknuckle", "lfknuckle")
QPOS_NAMES = adroit.ELBOW_JOINTS + adroit.HAND_JOINTS
OBJECT_BODY = "ik_object"
HAND_CONTYPE, OBJECT_CONAFFINITY = 2, 2  # only hand -> object pairs collide in this scene


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def pose_matrix(pos, quat_wxyz) -> np.ndarray:
    """4x4 homogeneous transform of a position and a (w, x, y, z) quaternion."""
    T = np.eye(4)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=float))
    T[:3, :3], T[:3, 3] = mat.reshape(3, 3), pos
    return T


class HandScene:
    """The Adroit hand on its elbow joints and one mocap object (a watertight trimesh, metres).

    Args:
        object_mesh: the object's mesh in its own frame (also its collision shape: MuJoCo
            uses its convex hull, so contacts are a conservative pre-filter).
        mount_pos, mount_quat: forearm mount pose (w, x, y, z); change later with :meth:`set_mount`.
        table_height: if given, a table plane at this z is added (contacts reported too).
    """

    def __init__(self, object_mesh: trimesh.Trimesh, mount_pos=(0, 0, 0), mount_quat=(1, 0, 0, 0), table_height=None):
        self.object_mesh = object_mesh
        root = etree.fromstring(adroit.standalone_hand_xml(mount_pos, mount_quat).encode())
        etree.SubElement(root, "option", timestep="0.002")
        asset = root.find("asset")
        etree.SubElement(asset, "mesh", name="ik_object_mesh", vertex=_fmt(object_mesh.vertices), face=" ".join(map(str, object_mesh.faces.reshape(-1))))
        world = root.find("worldbody")
        body = etree.SubElement(world, "body", name=OBJECT_BODY, mocap="true")
        etree.SubElement(body, "geom", name="ik_object_geom", type="mesh", mesh="ik_object_mesh", contype="0",
                         conaffinity=str(OBJECT_CONAFFINITY), rgba="0.9 0.75 0.3 1", group="0")
        if table_height is not None:
            etree.SubElement(world, "geom", name="ik_table", type="plane", size="1 1 0.01", pos=f"0 0 {table_height}",
                             contype="0", conaffinity=str(OBJECT_CONAFFINITY), rgba="0.6 0.6 0.6 1")
        # Only hand collision geoms (group 0 with contacts enabled) may touch the object.
        for geom in root.iter("geom"):
            name = geom.get("name", "")
            if name.startswith("ik_"):
                continue
            is_collision = geom.get("group", "0") == "0" and geom.get("contype", "1") != "0"
            geom.set("contype", str(HAND_CONTYPE) if is_collision else "0")
            geom.set("conaffinity", "0")
        self.xml = etree.tostring(root).decode()
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.qpos_adr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in QPOS_NAMES])
        self.qpos_range = np.array([m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in QPOS_NAMES])
        self.forearm_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "forearm")
        self.object_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ik_object_geom")
        self.table_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ik_table") if table_height is not None else -1
        self.hand_geoms = np.flatnonzero(m.geom_contype == HAND_CONTYPE)
        kind = {"body": mujoco.mjtObj.mjOBJ_BODY, "site": mujoco.mjtObj.mjOBJ_SITE}
        self._points = [(k, mujoco.mj_name2id(m, kind[k], n)) for k, n in MANO_FROM_ADROIT]
        self._keypoint_ids = [
            ("site", mujoco.mj_name2id(m, kind["site"], n)) if n in adroit.TIP_SITES else ("body", mujoco.mj_name2id(m, kind["body"], n))
            for n in adroit.KEYPOINTS
        ]
        self._tip_sites = np.array([i for k, i in self._keypoint_ids if k == "site"])
        self._knuckle_bodies = np.array([i for k, i in self._keypoint_ids if k == "body"])
        assert len(self._tip_sites) == 5 and [k for k, _ in self._keypoint_ids] == ["site"] * 5 + ["body"] * 5
        self.set_object_pose(np.zeros(3), np.array([1.0, 0, 0, 0]))

    # --- state -----------------------------------------------------------
    def set_mount(self, pos, quat_wxyz) -> None:
        self.model.body_pos[self.forearm_id] = pos
        self.model.body_quat[self.forearm_id] = np.asarray(quat_wxyz) / np.linalg.norm(quat_wxyz)

    @property
    def mount(self) -> tuple[np.ndarray, np.ndarray]:
        return self.model.body_pos[self.forearm_id].copy(), self.model.body_quat[self.forearm_id].copy()

    def set_object_pose(self, pos, quat_wxyz) -> None:
        self.data.mocap_pos[0] = pos
        self.data.mocap_quat[0] = quat_wxyz

    def object_pose_matrix(self) -> np.ndarray:
        return pose_matrix(self.data.mocap_pos[0], self.data.mocap_quat[0])

    def set_qpos(self, qpos: np.ndarray) -> None:
        """Hand qpos in ``QPOS_NAMES`` order (6 elbow + 24 hand joints); runs kinematics."""
        self.data.qpos[self.qpos_adr] = qpos
        mujoco.mj_kinematics(self.model, self.data)

    def clip(self, qpos: np.ndarray) -> np.ndarray:
        return np.clip(qpos, self.qpos_range[:, 0], self.qpos_range[:, 1])

    # --- points ----------------------------------------------------------
    def _positions(self, ids) -> np.ndarray:
        d = self.data
        return np.array([d.xpos[i] if k == "body" else d.site_xpos[i] for k, i in ids])

    def keypoints(self) -> np.ndarray:
        """[10, 3]: fingertips then knuckles, thumb..little (``adroit.KEYPOINTS``)."""
        return np.concatenate([self.data.site_xpos[self._tip_sites], self.data.xpos[self._knuckle_bodies]])

    def mano_joints(self) -> np.ndarray:
        """[21, 3]: the hand's points standing for MANO's 21 joints, MANO order."""
        return self._positions(self._points)

    def body_ids(self, names) -> np.ndarray:
        return np.array([mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names])

    def body_positions(self, names) -> np.ndarray:
        return np.array([self.data.xpos[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)] for n in names])

    # --- contacts --------------------------------------------------------
    def touching(self, other_geom: int) -> np.ndarray:
        """Hand geoms whose signed distance to ``other_geom`` is negative (after ``set_qpos``)."""
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        if n == 0:
            return np.zeros(0, int)
        contact = self.data.contact
        g1, g2, dist = contact.geom1[:n], contact.geom2[:n], contact.dist[:n]
        hit = (dist < 0) & ((g1 == other_geom) | (g2 == other_geom))
        return np.unique(np.where(g1[hit] == other_geom, g2[hit], g1[hit]))

    def geom_pose_matrix(self, geom: int) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.data.geom_xmat[geom].reshape(3, 3)
        T[:3, 3] = self.data.geom_xpos[geom]
        return T

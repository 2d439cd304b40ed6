"""Constants of the DexYCB layout (NVlabs dex-ycb-toolkit) and a writer for it.

The writer exists so that tests and the synthetic-demonstration generator
produce sequences in exactly the layout the loader reads from a real copy of
the dataset::

    <root>/<subject>/<YYYYMMDD_HHMMSS>/meta.yml
    <root>/<subject>/<YYYYMMDD_HHMMSS>/pose.npz
    <root>/<subject>/<YYYYMMDD_HHMMSS>/<serial>/labels_%06d.npz
    <root>/calibration/extrinsics_<id>/extrinsics.yml
    <root>/models/<class>/textured_simple.obj
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

# YCB classes in DexYCB's order; ``ycb_ids`` in meta.yml are 1-based into this list.
YCB_CLASSES = (
    "002_master_chef_can",
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "007_tuna_fish_can",
    "008_pudding_box",
    "009_gelatin_box",
    "010_potted_meat_can",
    "011_banana",
    "019_pitcher_base",
    "021_bleach_cleanser",
    "024_bowl",
    "025_mug",
    "035_power_drill",
    "036_wood_block",
    "037_scissors",
    "040_large_marker",
    "051_large_clamp",
    "052_extra_large_clamp",
    "061_foam_brick",
)

# MANO's 21 joints in DexYCB's order: wrist, then per finger mcp, pip, dip, tip.
FINGERS = ("thumb", "index", "middle", "ring", "little")
MANO_JOINTS = ("wrist",) + tuple(f"{finger}_{part}" for finger in FINGERS for part in ("mcp", "pip", "dip", "tip"))
# The 10 keypoints the HERD IK fits (seed C.1): five knuckles (mcp) then five tips.
MANO_KNUCKLES = tuple(MANO_JOINTS.index(f"{finger}_mcp") for finger in FINGERS)
MANO_TIPS = tuple(MANO_JOINTS.index(f"{finger}_tip") for finger in FINGERS)

LABEL_FILE = "labels_{:06d}.npz"
MISSING_JOINT = -1.0  # DexYCB fills joint_3d with -1 where the hand is not annotated
IDENTITY_POSE_Y = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # quaternion xyzw + translation


def ycb_class_of_id(ycb_id: int) -> str:
    """Class name of a 1-based DexYCB ``ycb_ids`` entry."""
    if not 1 <= int(ycb_id) <= len(YCB_CLASSES):
        raise ValueError(f"YCB id {ycb_id} is outside DexYCB's 1..{len(YCB_CLASSES)}")
    return YCB_CLASSES[int(ycb_id) - 1]


def ycb_id_of_class(name: str) -> int:
    """1-based DexYCB id of a YCB class name such as ``008_pudding_box``."""
    if name not in YCB_CLASSES:
        raise ValueError(f"{name!r} is not one of DexYCB's YCB classes {YCB_CLASSES}")
    return YCB_CLASSES.index(name) + 1


def extrinsics_to_list(transform: np.ndarray) -> list[float]:
    """A 4x4 (or 3x4) camera->world transform as DexYCB's 12 row-major floats."""
    return [float(v) for v in np.asarray(transform, dtype=float)[:3, :4].reshape(12)]


def write_sequence(
    root: Path,
    subject: str,
    sequence: str,
    *,
    serials: list[str],
    cam_to_world: dict[str, np.ndarray],
    apriltag_to_world: np.ndarray,
    extrinsics_id: str,
    ycb_ids: list[int],
    grasp_index: int,
    mano_side: str,
    mano_calib: str,
    pose_y: np.ndarray,
    joint_3d_cam: dict[str, np.ndarray],
    extra_meta: dict | None = None,
) -> Path:
    """Write one sequence in DexYCB's layout; returns the sequence folder.

    ``pose_y`` is [F, n_obj, 7] (quaternion xyzw + translation, world frame);
    ``joint_3d_cam[serial]`` is [F, 21, 3] in that camera's frame, -1 where missing.
    Labels hold ``joint_3d`` [1, 21, 3], ``joint_2d`` [1, 21, 2] (-1: no
    intrinsics here), ``pose_y`` [n_obj, 3, 4] in the camera frame and
    ``pose_m`` [1, 51] (zeros: no MANO fit), like the real files.
    """
    root = Path(root)
    seq_dir = root / subject / sequence
    seq_dir.mkdir(parents=True, exist_ok=True)
    pose_y = np.asarray(pose_y, dtype=np.float32)
    num_frames = pose_y.shape[0]
    meta = {
        "serials": [str(s) for s in serials],
        "num_frames": int(num_frames),
        "extrinsics": str(extrinsics_id),
        "ycb_ids": [int(i) for i in ycb_ids],
        "ycb_grasp_ind": int(grasp_index),
        "mano_sides": [mano_side],
        "mano_calib": [mano_calib],
    }
    meta.update(extra_meta or {})
    with open(seq_dir / "meta.yml", "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False)
    np.savez_compressed(seq_dir / "pose.npz", pose_y=pose_y, pose_m=np.zeros((num_frames, 1, 51), np.float32))

    from scipy.spatial.transform import Rotation

    rot_world = Rotation.from_quat(pose_y[..., :4].reshape(-1, 4)).as_matrix().reshape(num_frames, -1, 3, 3)
    for serial in serials:
        cam_dir = seq_dir / str(serial)
        cam_dir.mkdir(exist_ok=True)
        T = np.asarray(cam_to_world[serial], dtype=float)
        R_inv, t = T[:3, :3].T, T[:3, 3]
        for frame in range(num_frames):
            joints = np.asarray(joint_3d_cam[serial][frame], dtype=np.float32).reshape(1, 21, 3)
            obj_cam = np.zeros((pose_y.shape[1], 3, 4), np.float32)
            obj_cam[:, :, :3] = R_inv @ rot_world[frame]
            obj_cam[:, :, 3] = (pose_y[frame, :, 4:] - t) @ R_inv.T
            np.savez_compressed(
                cam_dir / LABEL_FILE.format(frame),
                seg=np.zeros((480, 640), np.uint8),
                pose_y=obj_cam,
                pose_m=np.zeros((1, 51), np.float32),
                joint_3d=joints,
                joint_2d=np.full((1, 21, 2), -1.0, np.float32),
            )
    calib = root / "calibration" / f"extrinsics_{extrinsics_id}"
    calib.mkdir(parents=True, exist_ok=True)
    extr = {"extrinsics": {str(s): extrinsics_to_list(cam_to_world[s]) for s in serials}, "master": str(serials[0])}
    extr["extrinsics"]["apriltag"] = extrinsics_to_list(apriltag_to_world)
    with open(calib / "extrinsics.yml", "w") as f:
        yaml.safe_dump(extr, f, sort_keys=False)
    return seq_dir

"""Left hands, mirrored: a left-hand DexYCB sequence as the right-hand one the Adroit hand can perform.

The Adroit hand is a right hand. A left-hand recording is reflected through the
table frame's x-z plane (y -> -y in the AprilTag frame; the world's x-z plane
when a sequence has no AprilTag): the hand's joints, the object's poses and so
the goal, and the object's mesh. MANO's joint order is anatomical, the same for
both hands, so a reflected left hand is a right hand, joint for joint.

A reflection is not a rotation. The object's pose ``(R, t)`` becomes
``(M R S, M t)`` with ``M`` the reflection in the world and ``S`` = diag(1, -1, 1)
in the object's frame, a proper rotation again, and the object's mesh is
reflected by ``S`` (:func:`mirror_mesh`). The embedded objects are boxes and
cylinders, symmetric under ``S``; a real DexYCB mesh is reflected.

:func:`write_mirrored_sequence` makes the other direction: the exact mirror image
of a sequence folder, in DexYCB's own layout, as a left-hand recording (every
camera's joints reflected in the camera's frame, the extrinsics reflected on both
sides so they stay proper rotations, object poses and mesh reflected,
``mano_sides: [left]``). Mirroring that back gives the original exactly.
"""
from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.dexycb.loader import IDENTITY_POSE_Y, DexYCBSequence

FLIP_Y = np.diag([1.0, -1.0, 1.0])  # the reflection in a frame's own coordinates (S above)
FLIP_Y_4 = np.diag([1.0, -1.0, 1.0, 1.0])  # the same, as a 4x4 transform


def world_mirror(seq: DexYCBSequence) -> np.ndarray:
    """The 4x4 reflection of the world through the table frame's x-z plane (the world's without an AprilTag)."""
    table = np.eye(4) if seq.apriltag_to_world is None else seq.apriltag_to_world
    return table @ FLIP_Y_4 @ np.linalg.inv(table)


def _mirror_poses(M4: np.ndarray, pos: np.ndarray, quat_xyzw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Object poses ``(t, R)`` reflected by the world reflection M4: ``(M t, M R S)``, proper rotations again."""
    M, t = M4[:3, :3], M4[:3, 3]
    R = Rotation.from_quat(quat_xyzw).as_matrix()
    return pos @ M.T + t, Rotation.from_matrix(M @ R @ FLIP_Y).as_quat()


def _mirror_frame(M4: np.ndarray, T: np.ndarray) -> np.ndarray:
    """A 4x4 frame-to-world transform reflected in the world (M4) and in its own coordinates: proper again."""
    return M4 @ T @ FLIP_Y_4


def mirror_sequence(seq: DexYCBSequence) -> DexYCBSequence:
    """The sequence reflected through the table's x-z plane, with the other hand's side.

    Used on left-hand sequences (:func:`as_right_hand`); applied twice it is the identity.
    """
    M4 = world_mirror(seq)
    other = "right" if seq.mano_side == "left" else "left"
    object_pos, object_quat = _mirror_poses(M4, seq.object_pos, seq.object_quat_xyzw)
    return replace(
        seq,
        mano_side=other,
        object_pos=object_pos,
        object_quat_xyzw=object_quat,
        hand_joints=seq.hand_joints @ M4[:3, :3].T + M4[:3, 3],
        cam_to_world={s: _mirror_frame(M4, T) for s, T in seq.cam_to_world.items()},
        apriltag_to_world=None if seq.apriltag_to_world is None else _mirror_frame(M4, seq.apriltag_to_world),
        meta=dict(seq.meta, mano_sides=[other], mirrored_from=seq.mano_side),
    )


def as_right_hand(seq: DexYCBSequence) -> tuple[DexYCBSequence, bool]:
    """``(seq, False)`` for a right hand; the mirrored sequence and True for a left one."""
    if seq.mano_side == "right":
        return seq, False
    if seq.mano_side != "left":
        raise ValueError(f"{seq.sequence_dir}: mano_side must be 'right' or 'left', got {seq.mano_side!r}")
    return mirror_sequence(seq), True


def mirror_mesh(mesh):
    """A ``trimesh.Trimesh`` reflected by S in its own frame (trimesh flips the faces' winding with it)."""
    mirrored = mesh.copy()
    mirrored.apply_transform(FLIP_Y_4)
    return mirrored


def write_mirrored_sequence(sequence_dir: str | Path, out_root: str | Path, dataset_root: str | Path | None = None) -> Path:
    """Write the mirror image of a DexYCB sequence folder as a left-hand recording (module docstring).

    ``out_root`` receives the same layout (``<subject>/<sequence>``, ``calibration/``,
    ``models/``); returns the new sequence folder. The 3-D joints and object poses
    are mirrored; what a reflection cannot carry without the cameras' intrinsics
    or MANO's left-hand model (``joint_2d``, ``seg``, ``pose_m``) is left out, and
    the loader reads none of it.
    """
    import trimesh
    import yaml

    from herd_robosuite.demos.dexycb.loader import load_sequence

    seq_dir = Path(sequence_dir)
    root = Path(dataset_root) if dataset_root is not None else seq_dir.parent.parent
    seq = load_sequence(seq_dir, root, fill="nan")
    if seq.mano_side != "right":
        raise ValueError(f"{seq_dir}: expected a right-hand sequence to mirror, got {seq.mano_side!r}")
    M4 = world_mirror(seq)
    out_seq = Path(out_root) / seq_dir.parent.name / seq_dir.name
    out_seq.mkdir(parents=True, exist_ok=True)

    meta = dict(seq.meta, mano_sides=["left"], mirrored_from=str(seq_dir))
    (out_seq / "meta.yml").write_text(yaml.safe_dump(meta, sort_keys=False))

    extrinsics_id = str(seq.meta["extrinsics"])
    with open(root / "calibration" / f"extrinsics_{extrinsics_id}" / "extrinsics.yml") as handle:
        extrinsics = yaml.safe_load(handle)
    frames = {str(k): np.asarray(v, dtype=float).reshape(3, 4) for k, v in extrinsics["extrinsics"].items()}
    mirrored = {}
    for name, T34 in frames.items():
        T = np.vstack([T34, [0.0, 0.0, 0.0, 1.0]])
        mirrored[name] = [float(v) for v in _mirror_frame(M4, T)[:3].ravel()]
    out_calib = Path(out_root) / "calibration" / f"extrinsics_{extrinsics_id}"
    out_calib.mkdir(parents=True, exist_ok=True)
    (out_calib / "extrinsics.yml").write_text(yaml.safe_dump({"extrinsics": mirrored}, sort_keys=False))

    with np.load(seq_dir / "pose.npz", allow_pickle=False) as data:
        pose_y = data["pose_y"].copy()
    for k in range(pose_y.shape[1]):
        annotated = ~np.all(np.abs(pose_y[:, k] - IDENTITY_POSE_Y) < 1e-9, axis=1)
        pos, quat = _mirror_poses(M4, pose_y[annotated, k, 4:], pose_y[annotated, k, :4])
        pose_y[annotated, k, 4:], pose_y[annotated, k, :4] = pos, quat
    np.savez_compressed(out_seq / "pose.npz", pose_y=pose_y)

    for serial in seq.serials:
        (out_seq / serial).mkdir(exist_ok=True)
        for label in sorted((seq_dir / serial).glob("labels_*.npz")):
            with np.load(label, allow_pickle=False) as data:
                joints = data["joint_3d"].copy()
                camera_poses = data["pose_y"].copy() if "pose_y" in data.files else None
            seen = ~np.all(joints == -1, axis=-1)
            joints[seen] = joints[seen] @ FLIP_Y.T  # in the camera's frame: the extrinsics carry the other side
            arrays = {"joint_3d": joints}
            if camera_poses is not None:  # [objects, 3, 4] object poses in the camera frame: S R S, S t
                arrays["pose_y"] = np.concatenate([FLIP_Y @ camera_poses[..., :3] @ FLIP_Y,
                                                   FLIP_Y @ camera_poses[..., 3:]], axis=-1)
            np.savez_compressed(out_seq / serial / label.name, **arrays)

    for mesh_dir in (root / "models").iterdir() if (root / "models").is_dir() else []:
        out_mesh = Path(out_root) / "models" / mesh_dir.name
        out_mesh.mkdir(parents=True, exist_ok=True)
        source = mesh_dir / "textured_simple.obj"
        if source.is_file():
            mirror_mesh(trimesh.load(source, force="mesh", process=False)).export(out_mesh / source.name)
        for extra in mesh_dir.iterdir():
            if extra.name != source.name and extra.is_file():
                shutil.copy2(extra, out_mesh / extra.name)
    return out_seq

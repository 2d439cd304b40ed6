"""Read one DexYCB sequence into world-frame arrays a simulator can use.

DexYCB (NVlabs dex-ycb-toolkit layout, see ``schema``) stores the object poses
in ``pose.npz`` in the world frame (the master camera's frame, the frame of the
calibration extrinsics) and the 21 MANO hand joints per camera in
``<serial>/labels_%06d.npz`` (``joint_3d``, camera frame, -1 where the hand is
not annotated). This loader maps every camera's joints to the world with that
camera's extrinsics (camera -> world, 3x4 row-major) and fuses them by the mean
over the cameras that have the frame.

Missing data is never used silently:

* a frame where no camera has the hand, or where the grasped object's pose is
  the identity DexYCB writes for "not annotated", is marked invalid in
  ``hand_valid`` / ``object_valid``;
* the arrays are then filled in (``fill="interpolate"``, the default) by linear
  interpolation of positions and spherical-linear interpolation of rotations
  between the nearest valid frames, holding the first/last valid value at the
  ends; ``fill="nan"`` puts NaN there instead;
* a sequence with no valid frame at all raises :class:`DexYCBFormatError`.

Every malformed or missing file raises :class:`DexYCBFormatError` naming the
file and the field.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation, Slerp

from herd_robosuite.demos.dexycb.schema import IDENTITY_POSE_Y, LABEL_FILE, MISSING_JOINT, ycb_class_of_id

# HandOver-Sim plays DexYCB back at 0.04 s per frame (NOTES §3). DexYCB's
# cameras capture at 30 fps: pass ``fps=30`` to keep capture time instead.
DEFAULT_FPS = 25.0
MANO_SIDES = ("right", "left")


class DexYCBFormatError(ValueError):
    """A DexYCB file is missing or does not hold what the layout says."""

    def __init__(self, path: Path | str, field_name: str | None, problem: str):
        self.path, self.field = Path(path), field_name
        where = f"{path}" + (f", field {field_name!r}" if field_name else "")
        super().__init__(f"{where}: {problem}")


@dataclass
class DexYCBSequence:
    """One DexYCB sequence, world frame, one row per frame.

    Positions are metres. Quaternions are scipy's ``xyzw`` order (as in
    ``pose.npz``); MuJoCo's free joints want ``wxyz``: use :meth:`object_qpos`.
    """

    sequence_dir: Path
    fps: float
    mano_side: str  # "right" or "left"
    ycb_id: int  # 1-based DexYCB id of the grasped object
    ycb_class: str  # e.g. "008_pudding_box"
    mesh_path: Path | None  # models/<class>/textured_simple.obj (None if absent and not required)
    serials: list[str]
    object_pos: np.ndarray  # [F, 3] grasped object's position
    object_quat_xyzw: np.ndarray  # [F, 4] grasped object's orientation
    object_valid: np.ndarray  # [F] bool: pose annotated in pose.npz
    hand_joints: np.ndarray  # [F, 21, 3] MANO-order joints, fused over cameras
    hand_valid: np.ndarray  # [F] bool: at least one camera has the hand
    camera_valid: np.ndarray  # [F, n_cameras] bool: which cameras had the hand
    cam_to_world: dict[str, np.ndarray] = field(default_factory=dict)  # serial -> 4x4
    apriltag_to_world: np.ndarray | None = None  # 4x4 table (AprilTag) frame -> world
    all_ycb_ids: list[int] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.object_pos.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Time stamp of each frame in seconds at ``fps``."""
        return np.arange(self.num_frames) / self.fps

    def object_qpos(self) -> np.ndarray:
        """[F, 7] MuJoCo free-joint qpos (position, quaternion wxyz)."""
        return np.concatenate([self.object_pos, self.object_quat_xyzw[:, [3, 0, 1, 2]]], axis=1)

    def transformed(self, world_to_new: np.ndarray) -> "DexYCBSequence":
        """A copy with every pose and joint expressed through a 4x4 transform.

        E.g. ``seq.transformed(np.linalg.inv(seq.apriltag_to_world))`` gives
        the table (AprilTag) frame, whose z axis points up from the table.
        """
        T = np.asarray(world_to_new, dtype=float)
        R, t = T[:3, :3], T[:3, 3]
        rot = Rotation.from_matrix(R) * Rotation.from_quat(self.object_quat_xyzw)
        new = DexYCBSequence(**{k: getattr(self, k) for k in self.__dataclass_fields__})
        new.object_pos = self.object_pos @ R.T + t
        new.object_quat_xyzw = rot.as_quat()
        new.hand_joints = self.hand_joints @ R.T + t
        new.cam_to_world = {s: T @ m for s, m in self.cam_to_world.items()}
        new.apriltag_to_world = None if self.apriltag_to_world is None else T @ self.apriltag_to_world
        return new


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise DexYCBFormatError(path, None, "file not found")
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except yaml.YAMLError as err:
        raise DexYCBFormatError(path, None, f"not valid YAML ({err})") from err
    if not isinstance(data, dict):
        raise DexYCBFormatError(path, None, f"expected a mapping at the top level, got {type(data).__name__}")
    return data


def _field(data: dict, path: Path, name: str, kind: type | tuple):
    if name not in data:
        raise DexYCBFormatError(path, name, "missing")
    value = data[name]
    if not isinstance(value, kind):
        raise DexYCBFormatError(path, name, f"expected {kind}, got {type(value).__name__} {value!r}")
    return value


def _read_npz_array(path: Path, name: str, shape: tuple) -> np.ndarray:
    """One array of an .npz (never unpickled), shape-checked (-1 = any length)."""
    if not path.is_file():
        raise DexYCBFormatError(path, name, "file not found")
    try:
        with np.load(path, allow_pickle=False) as data:
            if name not in data.files:
                raise DexYCBFormatError(path, name, f"missing (has {sorted(data.files)})")
            array = np.asarray(data[name], dtype=float)
    except DexYCBFormatError:
        raise
    except Exception as err:  # zipfile.BadZipFile, ValueError for object arrays, OSError
        raise DexYCBFormatError(path, name, f"cannot be read as an .npz array ({err})") from err
    if array.ndim != len(shape) or any(want not in (-1, got) for want, got in zip(shape, array.shape)):
        want = "x".join("N" if s == -1 else str(s) for s in shape)
        raise DexYCBFormatError(path, name, f"expected shape {want}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise DexYCBFormatError(path, name, "contains NaN or infinite values")
    return array


def _transform(values, path: Path, name: str) -> np.ndarray:
    flat = np.asarray(values, dtype=float).reshape(-1) if isinstance(values, list) else None
    if flat is None or flat.size != 12:
        raise DexYCBFormatError(path, name, f"expected 12 floats (3x4 row-major camera->world), got {values!r}")
    T = np.eye(4)
    T[:3, :4] = flat.reshape(3, 4)
    if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-3):
        raise DexYCBFormatError(path, name, "rotation part is not orthonormal")
    return T


def _fill_positions(values: np.ndarray, valid: np.ndarray, fill: str) -> np.ndarray:
    """Fill invalid rows of [F, ...] by per-coordinate linear interpolation in time."""
    out = values.copy()
    if fill == "nan":
        out[~valid] = np.nan
        return out
    frames, good = np.arange(len(valid)), np.flatnonzero(valid)
    flat = out.reshape(len(valid), -1)
    for col in range(flat.shape[1]):
        flat[~valid, col] = np.interp(frames[~valid], good, flat[good, col])
    return flat.reshape(values.shape)


def _fill_rotations(quat_xyzw: np.ndarray, valid: np.ndarray, fill: str) -> np.ndarray:
    out = quat_xyzw.copy()
    if fill == "nan":
        out[~valid] = np.nan
        return out
    good = np.flatnonzero(valid)
    if len(good) == 1:
        out[:] = quat_xyzw[good[0]]
        return out
    times = np.clip(np.arange(len(valid)), good[0], good[-1])
    out[~valid] = Slerp(good, Rotation.from_quat(quat_xyzw[good]))(times[~valid]).as_quat()
    return out


def load_sequence(
    sequence_dir: str | Path,
    dataset_root: str | Path | None = None,
    *,
    fps: float = DEFAULT_FPS,
    require_mesh: bool = True,
    fill: str = "interpolate",
) -> DexYCBSequence:
    """Load ``<root>/<subject>/<sequence>`` of DexYCB, world frame.

    ``dataset_root`` holds ``calibration/`` and ``models/``; by default it is two
    levels above the sequence, as in the dataset. ``require_mesh=False`` allows a
    copy without ``models/`` (``mesh_path`` is then None when absent).
    ``fill`` is ``"interpolate"`` or ``"nan"`` for frames with missing data.
    """
    if fill not in ("interpolate", "nan"):
        raise ValueError(f"fill must be 'interpolate' or 'nan', got {fill!r}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    seq_dir = Path(sequence_dir)
    if not seq_dir.is_dir():
        raise DexYCBFormatError(seq_dir, None, "sequence folder not found")
    root = Path(dataset_root) if dataset_root is not None else seq_dir.parent.parent

    meta_path = seq_dir / "meta.yml"
    meta = _read_yaml(meta_path)
    serials = [str(s) for s in _field(meta, meta_path, "serials", list)]
    if not serials:
        raise DexYCBFormatError(meta_path, "serials", "empty: at least one camera is needed")
    num_frames = _field(meta, meta_path, "num_frames", int)
    if num_frames < 1:
        raise DexYCBFormatError(meta_path, "num_frames", f"must be >= 1, got {num_frames}")
    extrinsics_id = str(_field(meta, meta_path, "extrinsics", (str, int)))
    ycb_ids = _field(meta, meta_path, "ycb_ids", list)
    grasp_ind = _field(meta, meta_path, "ycb_grasp_ind", int)
    if not 0 <= grasp_ind < len(ycb_ids):
        raise DexYCBFormatError(meta_path, "ycb_grasp_ind", f"{grasp_ind} is not an index into ycb_ids {ycb_ids}")
    try:
        ycb_class = ycb_class_of_id(ycb_ids[grasp_ind])
    except (ValueError, TypeError) as err:
        raise DexYCBFormatError(meta_path, "ycb_ids", str(err)) from err
    sides = _field(meta, meta_path, "mano_sides", list)
    if len(sides) != 1 or sides[0] not in MANO_SIDES:
        raise DexYCBFormatError(meta_path, "mano_sides", f"expected one of {MANO_SIDES} in a 1-item list, got {sides!r}")

    extr_path = root / "calibration" / f"extrinsics_{extrinsics_id}" / "extrinsics.yml"
    extr = _read_yaml(extr_path)
    table = _field(extr, extr_path, "extrinsics", dict)
    table = {str(k): v for k, v in table.items()}
    cam_to_world = {}
    for serial in serials:
        if serial not in table:
            raise DexYCBFormatError(extr_path, f"extrinsics.{serial}", "missing for a camera listed in meta.yml serials")
        cam_to_world[serial] = _transform(table[serial], extr_path, f"extrinsics.{serial}")
    apriltag = _transform(table["apriltag"], extr_path, "extrinsics.apriltag") if "apriltag" in table else None

    pose_path = seq_dir / "pose.npz"
    pose_y = _read_npz_array(pose_path, "pose_y", (num_frames, len(ycb_ids), 7))
    obj = pose_y[:, grasp_ind, :]
    quat = obj[:, :4]
    norms = np.linalg.norm(quat, axis=1)
    object_valid = ~np.all(np.abs(obj - IDENTITY_POSE_Y) < 1e-9, axis=1)
    if np.any(object_valid & (np.abs(norms - 1.0) > 1e-3)):
        bad = int(np.flatnonzero(object_valid & (np.abs(norms - 1.0) > 1e-3))[0])
        raise DexYCBFormatError(pose_path, "pose_y", f"frame {bad}: quaternion norm {norms[bad]:.4f} is not 1")
    if not object_valid.any():
        raise DexYCBFormatError(pose_path, "pose_y", f"the grasped object ({ycb_class}) is unannotated in every frame")
    quat = quat / np.where(norms > 0, norms, 1.0)[:, None]

    joints_sum = np.zeros((num_frames, 21, 3))
    camera_valid = np.zeros((num_frames, len(serials)), bool)
    for c, serial in enumerate(serials):
        cam_dir = seq_dir / serial
        if not cam_dir.is_dir():
            raise DexYCBFormatError(cam_dir, None, f"camera folder for serial {serial} (meta.yml serials) not found")
        R, t = cam_to_world[serial][:3, :3], cam_to_world[serial][:3, 3]
        for frame in range(num_frames):
            label = cam_dir / LABEL_FILE.format(frame)
            joints = _read_npz_array(label, "joint_3d", (1, 21, 3))[0]
            missing = np.all(joints == MISSING_JOINT, axis=1)
            if missing.all():
                continue
            if missing.any():
                raise DexYCBFormatError(label, "joint_3d", f"joints {np.flatnonzero(missing).tolist()} are -1 but others are not")
            camera_valid[frame, c] = True
            joints_sum[frame] += joints @ R.T + t
    hand_valid = camera_valid.any(axis=1)
    if not hand_valid.any():
        raise DexYCBFormatError(seq_dir, "joint_3d", "the hand is missing (-1) in every frame of every camera")
    hand_joints = joints_sum / np.maximum(camera_valid.sum(axis=1), 1)[:, None, None]

    mesh = root / "models" / ycb_class / "textured_simple.obj"
    if not mesh.is_file():
        if require_mesh:
            raise DexYCBFormatError(mesh, None, f"mesh of {ycb_class} not found (require_mesh=False to load without it)")
        mesh = None

    return DexYCBSequence(
        sequence_dir=seq_dir,
        fps=float(fps),
        mano_side=sides[0],
        ycb_id=int(ycb_ids[grasp_ind]),
        ycb_class=ycb_class,
        mesh_path=mesh,
        serials=serials,
        object_pos=_fill_positions(obj[:, 4:], object_valid, fill),
        object_quat_xyzw=_fill_rotations(quat, object_valid, fill),
        object_valid=object_valid,
        hand_joints=_fill_positions(hand_joints, hand_valid, fill),
        hand_valid=hand_valid,
        camera_valid=camera_valid,
        cam_to_world=cam_to_world,
        apriltag_to_world=apriltag,
        all_ycb_ids=[int(i) for i in ycb_ids],
        meta=meta,
    )

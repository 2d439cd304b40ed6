"""Hands of other proportions: a DexYCB sequence whose hand has a human's segment lengths, not Adroit's.

The synthetic demonstrations record the Adroit hand's own points, so the
retargeting has only ever fitted a hand of exactly its own shape. A human hand
is not one: its palm, and each phalanx, is longer or shorter than Adroit's.
:func:`rescale_joints` rebuilds MANO's 21 joints from the wrist outward with every
bone (wrist to knuckle, knuckle to knuckle, last knuckle to tip) scaled by its own
factor (``HandProportions``), so the knuckles move with the palm and each finger
keeps its bend. :func:`write_rescaled_sequence` writes a sequence folder whose every
camera sees that hand; the object and its motion are the original's, so the
retargeting meets fingertips that no Adroit pose reaches exactly, as it would on
a real recording. ``PROPORTIONS`` are two such hands, within 0.85-1.2 of Adroit
per segment.

The other direction is a retargeting option (``RetargetConfig.calibrate_bones``,
``herd retarget --calibrate-bones``): :func:`calibration_factors` measures the
recorded hand's bones (median over the frames) and rescales them to the Adroit
hand's before the fit, so the fit matches the human's joint angles and bone
directions with the robot's own lengths instead of stretching for fingertips
it cannot reach.
"""
from __future__ import annotations

import shutil
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

# MANO's joint order: 0 wrist, then per finger (thumb, index, middle, ring, little) four joints from the
# palm outward, the last the tip.
FINGERS = ("thumb", "index", "middle", "ring", "little")
FINGER_JOINTS = {name: tuple(range(1 + 4 * i, 5 + 4 * i)) for i, name in enumerate(FINGERS)}
PARENT = {j: (0 if k == 0 else joints[k - 1]) for joints in FINGER_JOINTS.values() for k, j in enumerate(joints)}
BONES = ("palm", "proximal", "middle", "distal")  # the bone ending at a finger's 1st, 2nd, 3rd and 4th joint


@dataclass(frozen=True)
class HandProportions:
    """Length factors, against the recorded hand, of each bone; the thumb has its own."""

    palm: float = 1.0  # wrist -> knuckles (the knuckles' positions)
    proximal: float = 1.0
    middle: float = 1.0
    distal: float = 1.0
    thumb: float = 1.0  # every thumb bone

    def factor(self, joint: int) -> float:
        """The factor of the bone ending at MANO joint ``joint``."""
        finger = FINGERS[(joint - 1) // 4]
        return self.thumb if finger == "thumb" else getattr(self, BONES[(joint - 1) % 4])

    def factors(self) -> np.ndarray:
        """The 21 factors, one per MANO joint for the bone ending there (1 for the wrist)."""
        return np.array([1.0] + [self.factor(j) for j in range(1, 21)])


PROPORTIONS = {
    "long_fingers": HandProportions(palm=1.05, proximal=1.15, middle=1.2, distal=1.1, thumb=1.1),
    "short_fingers": HandProportions(palm=0.9, proximal=0.85, middle=0.9, distal=0.95, thumb=0.9),
}


def rescale_joints(joints, proportions) -> np.ndarray:
    """MANO joints ``[..., 21, 3]`` with every bone scaled (module docstring); the wrist stays.

    ``proportions``: a ``HandProportions``, or 21 factors, one per joint for the bone ending there.
    """
    joints = np.asarray(joints, dtype=float)
    factors = proportions.factors() if isinstance(proportions, HandProportions) else np.asarray(proportions, float)
    out = joints.copy()
    for j in sorted(PARENT):  # parents come first in MANO's order
        p = PARENT[j]
        out[..., j, :] = out[..., p, :] + factors[j] * (joints[..., j, :] - joints[..., p, :])
    return out


def bone_lengths(joints) -> np.ndarray:
    """Length of the bone ending at each MANO joint, ``[..., 21]`` (0 for the wrist)."""
    joints = np.asarray(joints, dtype=float)
    out = np.zeros(joints.shape[:-1])
    for j, p in PARENT.items():
        out[..., j] = np.linalg.norm(joints[..., j, :] - joints[..., p, :], axis=-1)
    return out


def calibration_factors(human_joints, robot_bones) -> np.ndarray:
    """Per-bone factors that give a recorded hand the robot hand's bone lengths (``rescale_joints``).

    The human's lengths are the median over the frames where the hand was seen
    (``human_joints`` [F, 21, 3], NaN where missed), so noise and missed frames
    barely move them.
    """
    human = np.asarray(human_joints, dtype=float)
    seen = np.all(np.isfinite(human), axis=(1, 2))
    if not seen.any():
        raise ValueError("no frame sees the whole hand: its bone lengths cannot be measured")
    lengths = np.median(bone_lengths(human[seen]), axis=0)
    factors = np.ones(21)
    factors[1:] = np.asarray(robot_bones, dtype=float)[1:] / np.maximum(lengths[1:], 1e-6)
    return factors


def write_rescaled_sequence(sequence_dir: str | Path, out_root: str | Path, proportions: HandProportions,
                            dataset_root: str | Path | None = None) -> Path:
    """Write a DexYCB sequence folder whose hand has ``proportions``; returns the new sequence folder.

    ``out_root`` receives the same layout (``<subject>/<sequence>``, ``calibration/``,
    ``models/``). Each camera's 3-D joints are rescaled in the camera's frame (a rigid
    change of frame does not change bone lengths); frames a camera missed (all -1)
    stay missed. Calibration, object poses and meshes are copied; what belonged to the
    recorded hand alone (``joint_2d``, ``seg``, ``pose_m``) is left out, and the loader
    reads none of it.
    """
    import yaml

    seq_dir = Path(sequence_dir)
    root = Path(dataset_root) if dataset_root is not None else seq_dir.parent.parent
    out_seq = Path(out_root) / seq_dir.parent.name / seq_dir.name
    out_seq.mkdir(parents=True, exist_ok=True)
    meta = yaml.safe_load((seq_dir / "meta.yml").read_text())
    meta["hand_proportions"] = asdict(proportions)
    meta["rescaled_from"] = str(seq_dir)
    (out_seq / "meta.yml").write_text(yaml.safe_dump(meta, sort_keys=False))
    shutil.copy2(seq_dir / "pose.npz", out_seq / "pose.npz")
    for serial in meta["serials"]:
        (out_seq / serial).mkdir(exist_ok=True)
        for label in sorted((seq_dir / serial).glob("labels_*.npz")):
            with np.load(label, allow_pickle=False) as data:
                joints = data["joint_3d"].copy()
                arrays = {k: data[k].copy() for k in ("pose_y",) if k in data.files}
            seen = ~np.all(joints == -1, axis=(-2, -1))  # a frame's hand is seen (all 21 joints) or missed (all -1)
            joints[seen] = rescale_joints(joints[seen], proportions)
            np.savez_compressed(out_seq / serial / label.name, joint_3d=joints, **arrays)
    for folder in ("calibration", "models"):
        if (root / folder).is_dir():
            shutil.copytree(root / folder, Path(out_root) / folder, dirs_exist_ok=True)
    return out_seq

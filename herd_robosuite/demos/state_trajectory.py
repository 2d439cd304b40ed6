"""The simulation-state trajectory of a demonstration: hand qpos, forearm mount, object pose.

One ``.npz`` (``np.savez_compressed``, no pickled objects) holds, for F frames:

=====================  ===========  ====================================================
key                    shape        meaning
=====================  ===========  ====================================================
``joint_names``        [30] str     ``ELBOW_JOINTS`` (ARTx..ARRz) then ``HAND_JOINTS``
``hand_qpos``          [F, 30]      joint positions in that order (m for slides, rad)
``mount_pos``          [3]          forearm mount (origin of the elbow joints), frame below
``mount_quat_wxyz``    [4]          its orientation (w, x, y, z)
``object_pos``         [F, 3]       object position
``object_quat_wxyz``   [F, 4]       object orientation (MuJoCo order)
``keypoints``          [F, 10, 3]   the hand's 10 IK keypoints (tips, knuckles; MANO finger order)
``fps``                []           frames per second
``frame``              [] str       "table" (AprilTag frame, z up) or "world" (DexYCB world)
``world_to_frame``     [4, 4]       DexYCB world -> this frame
``ycb_class``          [] str       grasped object's YCB class
``source``             [] str       "retargeted", or "synthetic-truth" for a generator's true states
=====================  ===========  ====================================================

Retargeted files add ``human_keypoints`` [F, 10, 3] (the fitted targets),
``keypoint_err_m`` [F] (mean distance fitted keypoints to targets),
``penetration_m3`` [F] (hand-object intersection volume), ``seconds`` [F]
(solver time), ``evaluations`` [F] (cost evaluations), ``hand_valid`` /
``object_valid`` [F] (the loader's masks) and ``object_mesh_kind`` (what the
penetration term intersected: the mesh, or its convex hull if not watertight),
``mano_side`` (the recorded hand) and ``mirrored`` (True where a left hand was
mirrored into a right-hand scene, :mod:`herd_robosuite.demos.dexycb.mirror`).

**Fit quality.** A retargeted trajectory is *poor* when its mean keypoint fit
exceeds ``MAX_KEYPOINT_FIT_M`` (10 mm) or any frame's hand-object intersection
exceeds ``MAX_PENETRATION_M3`` (1 cm^3): the hand then does something else than
the human did, or holds the object from inside it. The verdict is computed from
the stored per-frame figures (:meth:`StateTrajectory.fit_quality`), so every
file carries it and no flag can disagree with its numbers; ``HerdDexYCB``
refuses poor states unless told ``accept_poor_fit=True``.
"""
from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from herd_robosuite.demos.handscene import QPOS_NAMES

MAX_KEYPOINT_FIT_M = 0.010  # mean distance of the fitted keypoints to the human's
MAX_PENETRATION_M3 = 1e-6  # 1 cm^3 of hand inside the object, in the worst frame
REQUIRED = {
    "joint_names": (len(QPOS_NAMES),),
    "hand_qpos": (-1, len(QPOS_NAMES)),
    "mount_pos": (3,),
    "mount_quat_wxyz": (4,),
    "object_pos": (-1, 3),
    "object_quat_wxyz": (-1, 4),
    "keypoints": (-1, 10, 3),
    "fps": (),
    "frame": (),
    "world_to_frame": (4, 4),
    "ycb_class": (),
    "source": (),
}
OPTIONAL = {
    "human_keypoints": (-1, 10, 3),
    "keypoint_err_m": (-1,),
    "penetration_m3": (-1,),
    "seconds": (-1,),
    "hand_valid": (-1,),
    "object_valid": (-1,),
    "evaluations": (-1,),
    "object_mesh_kind": (),
    "mano_side": (),
    "mirrored": (),
}


@dataclass
class StateTrajectory:
    """States of a hand-object demonstration, one row per frame (see module docstring)."""

    hand_qpos: np.ndarray
    mount_pos: np.ndarray
    mount_quat_wxyz: np.ndarray
    object_pos: np.ndarray
    object_quat_wxyz: np.ndarray
    keypoints: np.ndarray
    fps: float
    frame: str
    world_to_frame: np.ndarray
    ycb_class: str
    source: str
    extras: dict = field(default_factory=dict)  # the OPTIONAL arrays present

    @property
    def num_frames(self) -> int:
        return int(self.hand_qpos.shape[0])

    @property
    def joint_names(self) -> tuple[str, ...]:
        return QPOS_NAMES

    def fit_quality(self) -> dict | None:
        """``{"quality": "good" | "poor", "keypoint_fit_mm", "penetration_max_cm3", "problems"}``, None without fit figures.

        Only retargeted files have the figures; a generator's true states have nothing to judge.
        """
        if "keypoint_err_m" not in self.extras or "penetration_m3" not in self.extras:
            return None
        fit, worst = float(np.mean(self.extras["keypoint_err_m"])), float(np.max(self.extras["penetration_m3"]))
        problems = []
        if fit > MAX_KEYPOINT_FIT_M:
            problems.append(f"mean keypoint fit {1000 * fit:.1f} mm > {1000 * MAX_KEYPOINT_FIT_M:.0f} mm")
        if worst > MAX_PENETRATION_M3:
            problems.append(f"hand-object penetration {1e6 * worst:.2f} cm^3 > {1e6 * MAX_PENETRATION_M3:.0f} cm^3")
        return {"quality": "poor" if problems else "good", "keypoint_fit_mm": round(1000 * fit, 3),
                "penetration_max_cm3": round(1e6 * worst, 4), "problems": problems}

    def object_qpos(self, frame: int) -> np.ndarray:
        """Free-joint qpos (pos, quat wxyz) of the object at ``frame``."""
        return np.concatenate([self.object_pos[frame], self.object_quat_wxyz[frame]])

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = dict(
            joint_names=np.array(QPOS_NAMES), hand_qpos=self.hand_qpos, mount_pos=self.mount_pos,
            mount_quat_wxyz=self.mount_quat_wxyz, object_pos=self.object_pos, object_quat_wxyz=self.object_quat_wxyz,
            keypoints=self.keypoints, fps=np.array(float(self.fps)), frame=np.array(self.frame),
            world_to_frame=self.world_to_frame, ycb_class=np.array(self.ycb_class), source=np.array(self.source),
        )
        arrays.update(self.extras)
        np.savez_compressed(path, **arrays)
        return path


def load_state_trajectory(path: str | Path) -> StateTrajectory:
    """Read and check a state-trajectory ``.npz``; errors name the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: state trajectory not found")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as err:  # cut short, not an .npz, or pickled objects
        raise ValueError(f"{path} is not a readable state trajectory (.npz): {err}") from None
    frames = None
    for key, shape in {**REQUIRED, **OPTIONAL}.items():
        if key not in arrays:
            if key in REQUIRED:
                raise ValueError(f"{path}: key {key!r} missing (has {sorted(arrays)})")
            continue
        got = arrays[key].shape
        if len(got) != len(shape) or any(w not in (-1, g) for w, g in zip(shape, got)):
            raise ValueError(f"{path}: key {key!r} has shape {got}, expected {shape} (-1: number of frames)")
        if shape and shape[0] == -1:
            frames = got[0] if frames is None else frames
            if got[0] != frames:
                raise ValueError(f"{path}: key {key!r} has {got[0]} frames, others have {frames}")
    names = tuple(str(n) for n in arrays["joint_names"])
    if names != QPOS_NAMES:
        raise ValueError(f"{path}: joint_names {names} differ from this version's {QPOS_NAMES}")
    return StateTrajectory(
        hand_qpos=arrays["hand_qpos"].astype(float), mount_pos=arrays["mount_pos"].astype(float),
        mount_quat_wxyz=arrays["mount_quat_wxyz"].astype(float), object_pos=arrays["object_pos"].astype(float),
        object_quat_wxyz=arrays["object_quat_wxyz"].astype(float), keypoints=arrays["keypoints"].astype(float),
        fps=float(arrays["fps"]), frame=str(arrays["frame"]), world_to_frame=arrays["world_to_frame"].astype(float),
        ycb_class=str(arrays["ycb_class"]), source=str(arrays["source"]),
        extras={k: arrays[k] for k in OPTIONAL if k in arrays},
    )

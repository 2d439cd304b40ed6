"""Retargeting (IK): human hand joints -> Adroit hand states, as the HERD supplementary C.1.

For every frame, minimise over the hand's 30 joint positions (6 elbow + 24 hand)

    cost(q) = mean_k |p_k(q) - h_k|  +  w_pen * V(q)  +  w_wrist * |q_wrist|^2  +  w_smooth * mean((q - q_prev) / s)^2

* ``p_k``: the hand's 10 keypoints (fingertip sites and knuckle bodies,
  ``adroit.KEYPOINTS``), ``h_k``: the human's tips and knuckles (MANO joints
  ``MANO_TIPS`` + ``MANO_KNUCKLES``), so the first term is the mean 3-D distance;
* ``V``: the volume of intersection of the hand's collision geoms with the
  object mesh at the frame's object pose (:mod:`herd_robosuite.demos.penetration`,
  manifold3d booleans), in cm^3 — C.1's penetration penalty;
* ``w_wrist * (WRJ1^2 + WRJ0^2)`` (small): the 6 elbow joints already place
  the forearm anywhere, so the 2 wrist joints are redundant for the palm pose;
  this keeps the forearm in line with the palm instead of drifting along that
  null space until an elbow slide hits its range;
* ``w_joint * mean_j |m_j(q) - h_j|`` over the 11 other MANO joints (wrist,
  thumb and finger PIP/DIP points, ``handscene.MANO_FROM_ADROIT``; DexYCB gives
  all 21): an addition to C.1's 10 keypoints, which leave each finger's split
  between proximal and distal flexion and the thumb's middle joints free — and a
  replay of the states in physics depends on them (``herd bench tasks``);
* ``w_abd * |finger abduction|^2`` (small): sideways finger spread is weakly
  seen by the points of a closed hand and trades off against the elbow's null
  space; this keeps it near neutral unless the points ask for it;
* Adroit's coupling tendons (each finger's middle and distal flexion) as a
  range penalty, as the simulated hand obeys them;
* the smoothness term (small) breaks the ties the 10 keypoints leave (a finger's
  middle and distal flexion trade off at fixed tip) in favour of the previous
  frame; ``s`` is each variable's scale (0.1 m for positions, 1 rad for hinges).

The elbow's hinges turn the forearm about the mount, 0.4 m behind the palm, so
in joint coordinates a small turn of the hand couples all six elbow joints and
coordinate-wise Powell crawls. The solver therefore works in *pivot*
coordinates: the palm centre's position in the mount frame plus the three hinge
angles; the slides follow as ``slides = pivot - R(hinges) @ palm_centre_in_forearm``
(MuJoCo composes one body's hinges intrinsically, x then y then z, about the
body origin). Slides outside their range are clipped and the excess penalised.

scipy's Powell method (bounded by the joint ranges) solves it in two stages —
first the elbow and wrist alone on the palm-fixed points (wrist, knuckles), then
all 30 joints on the full cost — warm-started from
the previous frame's solution shifted by the palm's rigid motion between the
frames. The first frame starts from a rigid (Kabsch) fit of the palm points
(wrist and five knuckles). The forearm mount (the origin of the elbow joints,
whose ranges are Adroit's) is chosen once per sequence from the rigid fits so
that the whole trajectory's elbow slides sit inside their ranges; its
orientation is the fits' mean, or fixed (``RetargetConfig.mount_quat_wxyz``,
e.g. ``ROBOT_MOUNT_QUAT``, the orientation ``HerdDexYCB`` requires), the mount
position then coming from palm-stage fits (:meth:`Retargeter.place_mount`).
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.dexycb.loader import DexYCBSequence
from herd_robosuite.demos.dexycb.mirror import as_right_hand, mirror_mesh
from herd_robosuite.demos.dexycb.proportions import bone_lengths, calibration_factors, rescale_joints
from herd_robosuite.demos.dexycb.schema import MANO_JOINTS, MANO_KNUCKLES, MANO_TIPS
from herd_robosuite.demos.handscene import PALM_POINTS, QPOS_NAMES, HandScene
from herd_robosuite.models import adroit
from herd_robosuite.demos.penetration import M3_PER_CM3, PenetrationMeter
from herd_robosuite.demos.state_trajectory import StateTrajectory

HUMAN_KEYPOINTS = tuple(MANO_TIPS) + tuple(MANO_KNUCKLES)  # same order as adroit.KEYPOINTS
HUMAN_OTHER = tuple(i for i in range(len(MANO_JOINTS)) if i not in HUMAN_KEYPOINTS)  # wrist, PIPs, DIPs
HUMAN_PALM = tuple(MANO_JOINTS.index(n) for n in ("wrist", "thumb_mcp", "index_mcp", "middle_mcp", "ring_mcp", "little_mcp"))
N_ELBOW = len(adroit.ELBOW_JOINTS)
ABDUCTION = [QPOS_NAMES.index(f"{f}J3") for f in ("FF", "MF", "RF", "LF")]
SLIDE_SCALE = 0.1  # metres per optimisation unit for the elbow slides (hinges: 1 rad per unit)


@dataclass
class RetargetConfig:
    """Weights and solver settings of the IK (defaults meet the figures on the shipped demos)."""

    penetration_weight: float = 0.01  # metres of mean keypoint error that 1 cm^3 of intersection costs
    smooth_weight: float = 1e-4  # metres per squared scaled unit of change from the previous frame
    wrist_weight: float = 2e-3  # metres per rad^2 of wrist flexion/deviation (WRJ1, WRJ0)
    abduction_weight: float = 0.02  # metres per rad^2 of finger abduction (FFJ3, MFJ3, RFJ3, LFJ3)
    joint_weight: float = 1.0  # weight of the mean distance of the 11 other MANO joints (wrist, PIPs, DIPs)
    xtol: float = 1e-3  # Powell line-search tolerance, scaled units (0.1 mm / 1 mrad)
    ftol: float = 1e-2  # Powell relative cost tolerance
    maxfev: int = 2500  # evaluations per frame (full fit)
    first_maxfev: int = 30000  # evaluations for the first frame (cold start)
    palm_maxfev: int = 600  # evaluations of the palm stage (elbow + wrist, 8 variables)
    step_position: float = 0.03  # trust region per frame (m) around the warm start for the palm position
    step_angle: float = 0.35  # trust region per frame (rad) around the warm start for every hinge
    refine_position: float = 0.006  # full-fit trust region (m) for the palm position after the palm stage
    refine_angle: float = 0.06  # full-fit trust region (rad) for the elbow hinges and wrist after the palm stage
    frame: str = "auto"  # "table" (AprilTag frame), "world", or "auto" (table when calibrated)
    # Fixed orientation (w, x, y, z, in the retargeting frame) of the forearm mount, e.g. the robot's, which
    # ``HerdDexYCB`` requires (``ROBOT_MOUNT_QUAT``); None: the mean of the palm fits (hinges near zero).
    mount_quat_wxyz: tuple | None = None
    mount_stride: int = 4  # with a fixed mount orientation: every this many frames a palm fit places the mount
    # Give the recorded hand the Adroit hand's bone lengths before the fit (``dexycb.proportions``): for hands
    # of other proportions than Adroit's; the fit then follows the human's joint angles, not its fingertips.
    calibrate_bones: bool = False


# The herd robots' forearm mount in a table frame (z up): forearm vertical, fingers down at zero joints.
ROBOT_MOUNT_QUAT = (0.0, 1.0, 0.0, 0.0)


def load_object_mesh(path) -> tuple[trimesh.Trimesh, str]:
    """The object's mesh for the penetration term; its convex hull if the mesh is not watertight."""
    mesh = trimesh.load(path, force="mesh", process=True)
    if mesh.is_watertight:
        return mesh, "mesh"
    mesh.fill_holes()
    if mesh.is_watertight:
        return mesh, "mesh (holes filled)"
    return mesh.convex_hull, "convex hull (mesh not watertight)"


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """4x4 rigid transform T minimising |T source - target| (rows are points)."""
    cs, ct = source.mean(0), target.mean(0)
    u, _, vt = np.linalg.svd((source - cs).T @ (target - ct))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1, 1, d]) @ u.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, ct - R @ cs
    return T


def _forearm_palm_points(scene: HandScene) -> np.ndarray:
    """Palm points (``PALM_POINTS``) in the forearm frame at zero joints."""
    pos, quat = scene.mount
    scene.set_mount(np.zeros(3), np.array([1.0, 0, 0, 0]))
    scene.set_qpos(np.zeros(len(QPOS_NAMES)))
    points = scene.body_positions(PALM_POINTS)
    scene.set_mount(pos, quat)
    return points


def choose_mount(palm_fits: list[np.ndarray], scene: HandScene, pivot_local: np.ndarray, smooth_frames: int = 7):
    """Mount pose and per-frame elbow slides from rigid forearm fits.

    A fit's orientation error of a few degrees moves the forearm origin, 0.45 m
    behind the palm, by centimetres, so: orientation = the mean rotation of all
    fits (the elbow hinges then stay near zero); the forearm positions are
    recomputed from each fit's palm centre and a rotation averaged over
    ``smooth_frames`` neighbouring frames; the mount position centres the slides
    those positions need in Adroit's slide ranges. Returns
    (mount_pos, mount_quat_wxyz, slides [F, 3]); ``pivot_local`` is the palm centre
    in the forearm frame.
    """
    rotations = Rotation.from_matrix(np.array([T[:3, :3] for T in palm_fits]))
    R_m = rotations.mean().as_matrix()
    half = smooth_frames // 2
    pivots = np.array([T[:3, :3] @ pivot_local + T[:3, 3] for T in palm_fits])
    origins = []
    for t in range(len(palm_fits)):
        R_t = rotations[max(0, t - half) : t + half + 1].mean().as_matrix()
        origins.append(pivots[t] - R_t @ pivot_local)
    u = np.array(origins) @ R_m  # R_m.T @ origin, per row
    ranges = scene.qpos_range[:3]
    centre = (u.min(0) + u.max(0)) / 2 - ranges.mean(1)
    x, y, z, w = Rotation.from_matrix(R_m).as_quat()
    return R_m @ centre, np.array([w, x, y, z]), u - centre


def elbow_rotation(hinges) -> np.ndarray:
    """Rotation of the forearm relative to the mount for hinge angles (ARRx, ARRy, ARRz): Rx @ Ry @ Rz.

    Written out (not scipy's ``from_euler("XYZ")``, same result) because the IK calls it per evaluation.
    """
    a, b, c = hinges
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    return np.array([
        [cb * cc, -cb * sc, sb],
        [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
        [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb],
    ])


RANGE_PENALTY = 10.0  # metres of cost per metre a slide (or a coupling tendon) would have to leave its range


def _coupling_tendons(scene: HandScene):
    """(A [T, 30], lo [T], hi [T]): the hand's limited fixed tendons that can bind, length = A @ qpos.

    Adroit couples each finger's middle and distal flexion by such a tendon (``T_FFJ1c``: 0.00705 J0 -
    0.00805 J1 within ±1 mm); the simulated hand obeys it, so the IK's states must too, or a replay's
    servo targets fight the tendon. Tendons that cannot bind within the joint ranges are left out.
    """
    m = scene.model
    column = {int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]): i for i, n in enumerate(QPOS_NAMES)}
    rows, lo, hi = [], [], []
    for t in range(m.ntendon):
        if not m.tendon_limited[t]:
            continue
        row = np.zeros(len(QPOS_NAMES))
        for k in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t]):
            if m.wrap_type[k] != mujoco.mjtWrap.mjWRAP_JOINT:
                break
            row[column[int(m.jnt_qposadr[m.wrap_objid[k]])]] = m.wrap_prm[k]
        else:
            reach = np.where(row > 0, row * scene.qpos_range[:, 1], row * scene.qpos_range[:, 0])
            reach_lo = np.where(row > 0, row * scene.qpos_range[:, 0], row * scene.qpos_range[:, 1])
            if m.tendon_range[t, 0] > reach_lo.sum() or m.tendon_range[t, 1] < reach.sum():
                rows.append(row)
                lo.append(m.tendon_range[t, 0])
                hi.append(m.tendon_range[t, 1])
    return np.array(rows).reshape(-1, len(QPOS_NAMES)), np.array(lo), np.array(hi)


class Retargeter:
    """IK of one sequence's frames onto the Adroit hand (see the module docstring)."""

    def __init__(self, object_mesh: trimesh.Trimesh, config: RetargetConfig | None = None):
        self.config = config or RetargetConfig()
        self.scene = HandScene(object_mesh)
        self.meter = PenetrationMeter(self.scene)
        self.scale = np.array([SLIDE_SCALE] * 3 + [1.0] * (len(QPOS_NAMES) - 3))
        self._palm_local = _forearm_palm_points(self.scene)
        self.pivot_local = self._palm_local.mean(0)  # palm centre in the forearm frame
        lo, hi = self.scene.qpos_range.T
        self._slide_lo, self._slide_hi = lo[:3].copy(), hi[:3].copy()
        self.bounds = [(None, None)] * 3 + [(l / s, h / s) for l, h, s in zip(lo[3:], hi[3:], self.scale[3:])]
        self._tendon_matrix, self._tendon_lo, self._tendon_hi = _coupling_tendons(self.scene)
        self._other_points = [self.scene._points[i] for i in HUMAN_OTHER]  # (kind, id) of the 11 other MANO joints

    # pivot coordinates <-> joint positions
    def to_qpos(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Joint positions of optimisation variables ``x``, and how far (m) the slides were clipped."""
        q = x * self.scale
        hinges = q[3:N_ELBOW]
        slides = q[:3] - elbow_rotation(hinges) @ self.pivot_local
        clipped = np.minimum(np.maximum(slides, self._slide_lo), self._slide_hi)
        q[:3] = clipped
        return q, float(np.abs(slides - clipped).sum())

    def to_variables(self, qpos: np.ndarray) -> np.ndarray:
        q = np.asarray(qpos, float).copy()
        q[:3] = q[:3] + elbow_rotation(q[3:N_ELBOW]) @ self.pivot_local
        return q / self.scale

    def tendon_excess(self, qpos) -> float:
        """How far (m) the hand's limited fixed tendons would have to leave their ranges at ``qpos``."""
        length = self._tendon_matrix @ qpos
        return float(np.maximum(length - self._tendon_hi, 0.0).sum() + np.maximum(self._tendon_lo - length, 0.0).sum())

    def cost_terms(self, qpos, targets, object_inv) -> tuple[float, float]:
        """(mean keypoint distance m, intersection volume m^3) at ``qpos``."""
        self.scene.set_qpos(qpos)
        diff = self.scene.keypoints() - targets
        err = float(np.sqrt((diff * diff).sum(axis=1)).mean())
        return err, self.meter.volume(object_inv=object_inv)

    def solve_palm(self, palm_targets, q_init, maxfev) -> np.ndarray:
        """Stage 1: elbow and wrist only, fitting the palm-fixed points (wrist, five knuckles).

        Getting the palm right first keeps the full fit out of the local minima
        where bent fingers make up for a misplaced palm.
        """
        n = N_ELBOW + 2  # elbow + WRJ1, WRJ0
        x_full = self.to_variables(q_init)
        palm_bodies = self.scene.body_ids(PALM_POINTS)
        w_wrist = self.config.wrist_weight

        def cost(x):
            x_full[:n] = x
            q, excess = self.to_qpos(x_full)
            self.scene.set_qpos(q)
            diff = self.scene.data.xpos[palm_bodies] - palm_targets
            wrist = q[N_ELBOW : N_ELBOW + 2]
            return float(np.sqrt((diff * diff).sum(axis=1)).mean()) + w_wrist * float(wrist @ wrist) + RANGE_PENALTY * excess

        x0 = x_full[:n].copy()
        bounds = self.bounds[:n]
        result = minimize(cost, x0, method="Powell", bounds=bounds,
                          options={"xtol": self.config.xtol, "ftol": self.config.ftol, "maxfev": maxfev})
        x_full[:n] = result.x
        return self.to_qpos(x_full)[0]

    def solve_frame(self, targets, object_pos, object_quat_wxyz, q_init, q_prev, maxfev, trust=True, other_targets=None):
        cfg = self.config
        self.scene.set_object_pose(object_pos, object_quat_wxyz)
        object_inv = np.linalg.inv(self.scene.object_pose_matrix())
        w_pen = cfg.penetration_weight / M3_PER_CM3
        x_prev = self.to_variables(q_prev)
        smooth = cfg.smooth_weight / len(x_prev)  # times the sum of squares = weight times the mean
        w_wrist, w_abd = cfg.wrist_weight, cfg.abduction_weight

        w_joint = cfg.joint_weight
        other = self._other_points

        def cost(x):
            q, excess = self.to_qpos(x)
            err, vol = self.cost_terms(q, targets, object_inv)
            if w_joint:
                diff = self.scene._positions(other) - other_targets
                err += w_joint * float(np.sqrt((diff * diff).sum(axis=1)).mean())
            dx, wrist = x - x_prev, q[N_ELBOW : N_ELBOW + 2]
            excess += self.tendon_excess(q)
            abd = q[ABDUCTION]
            return (err + w_pen * vol + w_wrist * float(wrist @ wrist) + w_abd * float(abd @ abd) + smooth * float(dx @ dx)
                    + RANGE_PENALTY * excess)

        lo = np.array([b[0] if b[0] is not None else -np.inf for b in self.bounds])
        hi = np.array([b[1] if b[1] is not None else np.inf for b in self.bounds])
        x0 = np.clip(self.to_variables(q_init), lo, hi)
        bounds = self.bounds
        if trust:
            # Consecutive frames are close: searching near the warm start keeps Powell's line searches
            # short and out of far-away local minima.
            # The palm stage has placed the elbow and wrist: the full fit only adjusts them a little.
            reach = np.r_[[cfg.refine_position / SLIDE_SCALE] * 3, [cfg.refine_angle] * 5, [cfg.step_angle] * (len(x0) - 8)]
            bounds = list(zip(np.maximum(lo, x0 - reach), np.minimum(hi, x0 + reach)))
        result = minimize(cost, x0, method="Powell", bounds=bounds,
                          options={"xtol": cfg.xtol, "ftol": cfg.ftol, "maxfev": maxfev})
        q, _ = self.to_qpos(result.x)
        err, vol = self.cost_terms(q, targets, object_inv)
        return q, err, vol, int(result.nfev)

    def place_mount(self, palm_all, fits, mount_quat):
        """Mount position for a fixed mount orientation, and per-frame elbow slides.

        With the mount's orientation fixed, the hand's turn is split between the elbow hinges and
        the wrist (each within its range), so the forearm is not where a rigid palm fit puts it:
        every ``mount_stride``-th frame the palm stage (:meth:`solve_palm`) fits the palm points with
        the slides unbounded, the mount centres the slides those fits need in their ranges (as
        :func:`choose_mount`), and the slides of the frames between are interpolated. Returns
        (mount_pos, mount_quat, slides [F, 3], the first frame's palm-stage qpos).
        """
        mount_quat = np.asarray(mount_quat, float)
        R_m = Rotation.from_quat(np.r_[mount_quat[1:], mount_quat[0]]).as_matrix()
        self.scene.set_mount(np.zeros(3), mount_quat)
        q = np.zeros(len(QPOS_NAMES))
        hinges = Rotation.from_matrix(R_m.T @ fits[0][:3, :3]).as_euler("XYZ")
        q[3:N_ELBOW] = np.clip(hinges, *self.scene.qpos_range[3:N_ELBOW].T)
        q[:3] = R_m.T @ (fits[0][:3, :3] @ self.pivot_local + fits[0][:3, 3]) - elbow_rotation(q[3:N_ELBOW]) @ self.pivot_local
        bounds = (self._slide_lo, self._slide_hi)
        self._slide_lo, self._slide_hi = np.full(3, -np.inf), np.full(3, np.inf)
        F = len(palm_all)
        frames = sorted(set(range(0, F, max(1, int(self.config.mount_stride)))) | {F - 1})
        solved = []
        try:
            for i, t in enumerate(frames):
                q = self.solve_palm(palm_all[t], q, self.config.first_maxfev if i == 0 else self.config.palm_maxfev)
                solved.append(q.copy())
        finally:
            self._slide_lo, self._slide_hi = bounds
        u = np.array([s[:3] for s in solved])
        centre = (u.min(0) + u.max(0)) / 2 - self.scene.qpos_range[:3].mean(1)
        slides = np.stack([np.interp(np.arange(F), frames, u[:, j] - centre[j]) for j in range(3)], axis=1)
        start = solved[0].copy()
        start[:3] -= centre
        return R_m @ centre, mount_quat, slides, start

    def run(self, human_joints, object_pos, object_quat_wxyz, progress: bool = False, mount=None):
        """Fit every frame. ``human_joints`` [F, 21, 3]; object pose [F, 3] / [F, 4] (wxyz).

        Returns (mount_pos, mount_quat, hand_qpos [F, 30], keypoints [F, 10, 3],
        keypoint_err [F], penetration [F] m^3, seconds [F], evaluations [F]).
        """
        targets_all = human_joints[:, HUMAN_KEYPOINTS]
        palm_all = human_joints[:, HUMAN_PALM]
        fits = [kabsch(self._palm_local, frame[list(HUMAN_PALM)]) for frame in human_joints]
        palm_start = None
        if mount is None and self.config.mount_quat_wxyz is not None:
            mount_pos, mount_quat, slides, palm_start = self.place_mount(palm_all, fits, self.config.mount_quat_wxyz)
        elif mount is None:
            mount_pos, mount_quat, slides = choose_mount(fits, self.scene, self.pivot_local)
        else:
            mount_pos, mount_quat = (np.asarray(m, float) for m in mount)
            R_given = Rotation.from_quat(np.r_[mount_quat[1:], mount_quat[0]]).as_matrix()
            slides = np.array([R_given.T @ (T[:3, 3] - mount_pos) for T in fits])
        self.scene.set_mount(mount_pos, mount_quat)
        F = len(human_joints)
        qpos = np.zeros((F, len(QPOS_NAMES)))
        keypoints = np.zeros((F, 10, 3))
        err, vol, secs, nfev = (np.zeros(F) for _ in range(4))
        frames = range(F)
        if progress:
            from tqdm import tqdm

            frames = tqdm(frames, desc="retarget", unit="frame")
        q_prev = np.zeros(len(QPOS_NAMES))
        R_m = Rotation.from_quat(np.r_[mount_quat[1:], mount_quat[0]]).as_matrix()
        q_prev[:3] = slides[0]
        q_prev[3:N_ELBOW] = Rotation.from_matrix(R_m.T @ fits[0][:3, :3]).as_euler("XYZ")
        if palm_start is not None:
            q_prev = palm_start
        for t in frames:
            start = time.perf_counter()
            q_init = q_prev.copy()
            if t > 0:
                q_init[:3] += slides[t] - slides[t - 1]  # follow the palm's rigid motion
            q_init = self.solve_palm(palm_all[t], q_init, self.config.palm_maxfev)
            q, err[t], vol[t], nfev[t] = self.solve_frame(
                targets_all[t], object_pos[t], object_quat_wxyz[t], q_init, q_prev,
                self.config.first_maxfev if t == 0 else self.config.maxfev, trust=t > 0,
                other_targets=human_joints[t, list(HUMAN_OTHER)],
            )
            secs[t] = time.perf_counter() - start
            qpos[t], keypoints[t], q_prev = q, self.scene.keypoints(), q
            if progress:
                frames.set_postfix(err_mm=f"{1000 * err[t]:.2f}", pen_cm3=f"{vol[t] / M3_PER_CM3:.3f}")
        return mount_pos, mount_quat, qpos, keypoints, err, vol, secs, nfev


def sequence_frame(seq: DexYCBSequence, frame: str) -> tuple[str, np.ndarray]:
    """Resolve ``frame`` ("auto", "table", "world") to a name and the world -> frame transform."""
    if frame == "auto":
        frame = "table" if seq.apriltag_to_world is not None else "world"
    if frame == "table":
        if seq.apriltag_to_world is None:
            raise ValueError(f"{seq.sequence_dir}: no 'apriltag' extrinsics, so no table frame; use frame='world'")
        return "table", np.linalg.inv(seq.apriltag_to_world)
    if frame == "world":
        return "world", np.eye(4)
    raise ValueError(f"frame must be 'auto', 'table' or 'world', got {frame!r}")


@functools.lru_cache(maxsize=1)
def _adroit_bones() -> tuple:
    scene = HandScene(trimesh.creation.box(extents=(0.01, 0.01, 0.01)))
    scene.set_qpos(np.zeros(len(QPOS_NAMES)))
    return tuple(bone_lengths(scene.mano_joints()))


def adroit_bone_lengths() -> np.ndarray:
    """The Adroit hand's bone lengths at MANO's 21 joints (rigid links: the same in every pose)."""
    return np.array(_adroit_bones())


def retarget_sequence(
    seq: DexYCBSequence,
    object_mesh: trimesh.Trimesh | None = None,
    config: RetargetConfig | None = None,
    *,
    progress: bool = False,
    frames: slice | None = None,
) -> StateTrajectory:
    """Retarget a loaded DexYCB sequence to an Adroit state trajectory.

    A left hand is mirrored into a right-hand scene first (:mod:`herd_robosuite.demos.dexycb.mirror`:
    joints, object poses and mesh); the states say so (``extras["mirrored"]``, ``extras["mano_side"]``).

    ``object_mesh`` defaults to the sequence's ``textured_simple.obj``.
    ``frames`` restricts to a slice of frames (e.g. ``slice(0, 20)``).
    """
    config = config or RetargetConfig()
    mesh_kind = "given"
    if object_mesh is None:
        if seq.mesh_path is None:
            raise ValueError(f"{seq.sequence_dir}: the sequence has no object mesh; pass object_mesh")
        object_mesh, mesh_kind = load_object_mesh(seq.mesh_path)
    recorded_side = seq.mano_side
    seq, mirrored = as_right_hand(seq)  # the Adroit hand is a right hand: a left hand's scene is mirrored
    if mirrored:
        object_mesh = mirror_mesh(object_mesh)
    name, world_to_frame = sequence_frame(seq, config.frame)
    local = seq.transformed(world_to_frame)
    sel = frames if frames is not None else slice(None)
    joints, obj_pos, obj_quat = local.hand_joints[sel], local.object_pos[sel], local.object_qpos()[sel, 3:]
    if len(joints) == 0:
        raise ValueError(f"frames {frames} select no frame of {seq.num_frames}")
    recorded = joints
    factors = np.ones(21)
    if config.calibrate_bones:
        factors = calibration_factors(joints, adroit_bone_lengths())
        joints = rescale_joints(joints, factors)
    retargeter = Retargeter(object_mesh, config)
    mount_pos, mount_quat, qpos, keypoints, err, vol, secs, nfev = retargeter.run(joints, obj_pos, obj_quat, progress=progress)
    return StateTrajectory(
        hand_qpos=qpos, mount_pos=mount_pos, mount_quat_wxyz=mount_quat, object_pos=obj_pos, object_quat_wxyz=obj_quat,
        keypoints=keypoints, fps=seq.fps, frame=name, world_to_frame=world_to_frame, ycb_class=seq.ycb_class,
        source="retargeted",
        extras=dict(
            human_keypoints=recorded[:, HUMAN_KEYPOINTS], keypoint_err_m=err, penetration_m3=vol, seconds=secs,
            bone_factors=factors,
            hand_valid=seq.hand_valid[sel], object_valid=seq.object_valid[sel], evaluations=nfev,
            object_mesh_kind=np.array(mesh_kind), mano_side=np.array(recorded_side), mirrored=np.array(mirrored),
        ),
    )

"""Synthetic DexYCB-format demonstrations of the Adroit hand grasping an embedded YCB object.

This is *not* human data. It exists so the whole pipeline (loader ->
retargeting -> task) runs on a fresh machine without the dataset, and so the
retargeting can be scored against known true states. For one embedded object:

1. **Placement** (kinematics): the hand as the alpha = 0 robots carry it (mount
   turned so the forearm is vertical), turned palm down by the elbow hinge and
   the wrist (``herd_robosuite.demos.scripted_grasp.PALM_DOWN``), fingers open and
   pointing to -y of the table frame; the object rests on the table in its
   ``Placement`` orientation with its near (-y) face ``y_gap`` from the finger
   knuckles and ``x_offset`` along x, and the mount is lowered until the hand
   is ``clearance`` above the object (at the grasp height), then raised by the
   approach (``scripted_grasp.DESCENT``): the first frame.
2. **Simulated grasp**: the α = 0 Sawyer-mounted hand in ``HerdDexYCB``'s own
   physics, with the table frame placed from this mount pose as the task does,
   starts at the first frame and plays the servo targets of
   ``scripted_grasp.grasp_plan`` open loop (descend, close past contact, lift
   ``scripted_grasp.LIFT``, hold); the hand joints and the object pose are
   recorded after every control step (20 Hz) and resampled to the demo's fps
   (linear; object rotation by slerp). Hand and object states are therefore
   what physics did: the object's last pose (the task's goal) is one the hand
   reached by grasping it, and the object is never moved kinematically. A
   grasp that lifts the object less than ``MIN_LIFT`` is an error (its goal
   would lie within the task's position tolerance of the start).
3. **Observations**: the hand's 21 MANO-order points (wrist, thumb and finger
   joints, tips; ``handscene.MANO_FROM_ADROIT``) seen by two virtual cameras,
   each adding its own i.i.d. Gaussian noise per coordinate in its frame and
   missing the hand (all -1, as DexYCB) in a random fraction of frames; the
   object pose in ``pose.npz`` gets Gaussian translation and rotation noise.
   World = camera 0's frame (DexYCB's world is the master camera); the table
   (AprilTag) frame, z up with the table top at z = 0, is the ``apriltag``
   extrinsic.

Files follow DexYCB's layout under one root per scene; the true states are
saved beside the sequence as a state trajectory (``true_states.npz``, frame
"table") so the IK error can be measured.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from herd_robosuite.demos import scripted_grasp
from herd_robosuite.demos.dexycb.schema import write_sequence, ycb_id_of_class
from herd_robosuite.demos.handscene import QPOS_NAMES, HandScene, pose_matrix
from herd_robosuite.demos.state_trajectory import StateTrajectory
from herd_robosuite.tasks.objects.ycb import EMBEDDED_YCB, embedded_spec, primitive_mesh

SUBJECT = "synthetic-subject"
SEQUENCE = "20260101_000000"
SERIALS = ("900000000000", "900000000001")  # virtual cameras; DexYCB serials are 12-digit strings
EXTRINSICS_ID = "synthetic"
MANO_CALIB = "synthetic"
TRUE_STATES = "true_states.npz"
# The hand as the alpha = 0 herd robots carry it (``PALM_HOME_QUAT``): at elbow joints 0 the forearm is
# vertical, fingers pointing down, palm facing +y of the table frame: Adroit's forearm frame turned 180 deg
# about x. The mount's slides are then ARTx = table +x, ARTy = table -y, ARTz = table -z (down).
MOUNT_ROTATION = Rotation.from_euler("x", np.pi)
GRASP_HEIGHT = 0.25  # ARTz (m, + is down) of the elbow at the grasp; the lift ends at GRASP_HEIGHT - LIFT
KNUCKLES = ("ffknuckle", "mfknuckle", "rfknuckle", "lfknuckle")
MIN_LIFT = 0.05  # m: the task's position tolerance; a demo whose object rises less is refused
APPROACHES = ("top", "side")
# Table-frame turn of the side grasp (``GraspScene(approach="side")``): the palm-down palm's axes x, y, z go to
# -z, -x, +y; the fingers then point along +x (away from the robot), the palm faces -y and the hand's width
# stands upright. The grasp closes across the same faces of the object, turned with it.
SIDE_TURN = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
ON_EDGE = (float(np.cos(np.pi / 4)), float(np.sin(np.pi / 4)), 0.0, 0.0)  # wxyz: 90 deg about x, the box's y and z swapped


@dataclass(frozen=True)
class Placement:
    """Where the object stands under the palm-down hand (``scripts/probe_grasp_placement.py``, 2026-12-13).

    ``quat_wxyz``: resting orientation (the flat boxes stand on a long edge, ``ON_EDGE``, so the grasp
    closes across their 2.8-3.5 cm thickness); ``x_offset``: object centre along x from the knuckles'
    mean (m); ``y_gap``: the near (-y) face's y minus the knuckles' mean y (m; < 0: under the fingers).
    """

    quat_wxyz: tuple = (1.0, 0.0, 0.0, 0.0)
    x_offset: float = 0.0
    y_gap: float = -0.005


PLACEMENTS = {
    "005_tomato_soup_can": Placement(),
    "008_pudding_box": Placement(quat_wxyz=ON_EDGE, x_offset=-0.01),
    "009_gelatin_box": Placement(quat_wxyz=ON_EDGE),
    "010_potted_meat_can": Placement(x_offset=-0.01),  # lifts here only, not 1 cm either side (probe)
    "061_foam_brick": Placement(x_offset=0.02, y_gap=-0.015),
}


@dataclass(frozen=True)
class NoiseModel:
    """What the virtual cameras add to the true hand and object."""

    joint_sigma_m: float = 0.003  # per coordinate, per camera, i.i.d. Gaussian
    camera_dropout: float = 0.05  # probability a camera misses the hand in a frame
    object_pos_sigma_m: float = 0.001  # Gaussian, per coordinate, on pose.npz
    object_rot_sigma_deg: float = 0.5  # Gaussian rotation vector, per axis


@dataclass(frozen=True)
class Timing:
    """Frame rate of the demo (DexYCB-like 25 fps) and the grasp's phases in control steps (20 Hz)."""

    fps: float = 25.0
    phases: dict = field(default_factory=lambda: dict(scripted_grasp.PHASES))

    @property
    def steps(self) -> int:
        return int(sum(self.phases.values()))

    def frames(self, control_freq: float = 20.0) -> int:
        return int(np.floor(self.steps / control_freq * self.fps + 1e-9)) + 1


def scene_name(ycb_class: str, approach: str = "top") -> str:
    return f"{ycb_class}_synthetic" + ("" if approach == "top" else f"_{approach}")


def _wxyz(rot: Rotation) -> np.ndarray:
    x, y, z, w = rot.as_quat()
    return np.array([w, x, y, z])


class GraspScene:
    """The placement (module docstring, step 1) of one embedded object; its hand scene for kinematics.

    ``approach="side"`` turns the palm-down grasp on its side (``SIDE_TURN``): the hand,
    object and grasp as in the top grasp, turned together and set down on the table, with
    the forearm in line with the hand (elbow hinge and wrist straight). The mount is then
    horizontal, as a human's forearm is when reaching from the side, which no fixed
    palm-down mount can fit.
    """

    def __init__(self, ycb_class: str, placement: Placement | None = None, clearance: float = 0.005,
                 approach: str = "top"):
        if approach not in APPROACHES:
            raise ValueError(f"unknown approach {approach!r}; expected one of {APPROACHES}")
        self.approach = approach
        self.ycb_class = ycb_class
        self.spec = embedded_spec(ycb_class)
        self.placement = placement or PLACEMENTS.get(ycb_class, Placement())
        self.mesh = primitive_mesh(ycb_class)
        self.mount_quat = _wxyz(MOUNT_ROTATION)
        self.object_quat = np.asarray(self.placement.quat_wxyz, dtype=float)
        rot = Rotation.from_quat(np.r_[self.object_quat[1:], self.object_quat[0]]).as_matrix()
        half = np.abs(rot) @ np.asarray(self.spec.half_extents)  # axis-aligned half extents as it rests
        self.object_pos = np.array([0.0, 0.0, half[2]])  # resting on the table, at the table origin
        self.scene = HandScene(self.mesh, mount_quat=self.mount_quat, table_height=0.0)
        s = self.scene
        grasp_q = scripted_grasp.open_hand([0.0, 0.0, GRASP_HEIGHT])
        s.set_mount(np.zeros(3), self.mount_quat)
        s.set_qpos(grasp_q)
        knuckles = s.body_positions(KNUCKLES).mean(0)
        # the object centre relative to the mount, then the mount relative to the object at the table origin
        centre = knuckles[:2] + [self.placement.x_offset, self.placement.y_gap + half[1]]
        above = 0.2  # m: start with the knuckles this far above the object's top, then lower
        base = np.r_[-centre, 2 * half[2] + above - knuckles[2]]
        s.set_object_pose(self.object_pos, self.object_quat)
        lo, hi = 0.0, above  # how far below the start: the lowest at which the hand is still clearance away
        for _ in range(40):
            mid = (lo + hi) / 2
            s.set_mount(base - [0, 0, mid], self.mount_quat)
            s.set_qpos(grasp_q)
            if self._distance() > clearance:
                lo = mid
            else:
                hi = mid
        self.mount_pos = base - [0, 0, lo]
        s.set_mount(self.mount_pos, self.mount_quat)
        self.start_qpos = grasp_q.copy()
        self.start_qpos[scripted_grasp.HEIGHT] -= scripted_grasp.DESCENT
        self.approach_move, self.lift_move = np.array(scripted_grasp.TOP_APPROACH), np.array(scripted_grasp.TOP_LIFT)
        if approach == "side":
            self._turn_to_side(grasp_q, clearance)

    def _palm_in_mount(self, qpos) -> np.ndarray:
        s = self.scene
        s.set_mount(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
        s.set_qpos(qpos)
        palm = s.body_ids(["palm"])[0]
        return pose_matrix(s.data.xpos[palm], s.data.xquat[palm])

    def _turn_to_side(self, grasp_q, clearance: float) -> None:
        """The side grasp from the top grasp at ``grasp_q`` (class docstring)."""
        s = self.scene
        palm_top = pose_matrix(self.mount_pos, self.mount_quat) @ self._palm_in_mount(grasp_q)
        object_rot = SIDE_TURN @ Rotation.from_quat(np.r_[self.object_quat[1:], self.object_quat[0]]).as_matrix()
        half = np.abs(object_rot) @ np.asarray(self.spec.half_extents)
        centre = np.array([0.0, 0.0, half[2]])  # resting on the table at its origin, as the top grasp's object
        turn = np.eye(4)
        turn[:3, :3], turn[:3, 3] = SIDE_TURN, centre - SIDE_TURN @ self.object_pos
        palm = turn @ palm_top
        straight = grasp_q.copy()
        for name in scripted_grasp.PALM_DOWN:
            straight[QPOS_NAMES.index(name)] = 0.0
        # The mount's orientation puts the straight hand's palm where the turned grasp has it; its slides
        # then point the approach (the top grasp's descent, turned) and the lift (up) into their ranges.
        mount_rot = palm[:3, :3] @ self._palm_in_mount(straight)[:3, :3].T
        approach = mount_rot.T @ (SIDE_TURN @ [0.0, 0.0, -scripted_grasp.DESCENT])
        lift = mount_rot.T @ [0.0, 0.0, scripted_grasp.LIFT]
        lo, hi = s.qpos_range[scripted_grasp.SLIDES].T
        straight[scripted_grasp.SLIDES] = (lo + hi) / 2 + (approach - lift) / 2  # the moves centred in the ranges
        mount = palm @ np.linalg.inv(self._palm_in_mount(straight))
        self.object_pos, self.object_quat = centre, _wxyz(Rotation.from_matrix(object_rot))
        s.set_object_pose(self.object_pos, self.object_quat)
        self.mount_pos, self.mount_quat = mount[:3, 3], _wxyz(Rotation.from_matrix(mount[:3, :3]))
        s.set_mount(self.mount_pos, self.mount_quat)
        s.set_qpos(straight)
        # The hand's width now stands upright: raise it (along the object's side) if its lowest finger meets the table.
        floor = min(mujoco.mj_geomDistance(s.model, s.data, int(g), s.table_geom, 0.5, None) for g in s.hand_geoms)
        if floor < clearance:
            self.mount_pos = self.mount_pos + [0.0, 0.0, clearance - floor]
            s.set_mount(self.mount_pos, self.mount_quat)
        self.start_qpos = straight.copy()
        self.start_qpos[scripted_grasp.SLIDES] -= approach
        self.approach_move, self.lift_move = approach, lift

    def _distance(self) -> float:
        s = self.scene
        return min(mujoco.mj_geomDistance(s.model, s.data, int(g), s.object_geom, 0.5, None) for g in s.hand_geoms)

    def placement_states(self, fps: float) -> StateTrajectory:
        """A one-frame state trajectory (hand at the start, object at rest): what ``HerdDexYCB`` places from."""
        return StateTrajectory(
            hand_qpos=self.start_qpos[None], mount_pos=self.mount_pos, mount_quat_wxyz=self.mount_quat,
            object_pos=self.object_pos[None], object_quat_wxyz=self.object_quat[None],
            keypoints=np.zeros((1, 10, 3)), fps=fps, frame="table", world_to_frame=np.eye(4),
            ycb_class=self.ycb_class, source="synthetic-placement",
        )

    def simulate(self, timing: Timing = Timing(), target: str = "sawyer", min_lift: float | None = MIN_LIFT) -> dict:
        """Step 2 of the module docstring: the true states at ``timing.fps`` (table frame) and the grasp's outcome.

        A grasp that lifts the object less than ``min_lift`` (m; None: no check) is an error.
        """
        from herd_robosuite.evolution.manager import make_env
        from herd_robosuite.tasks.scenes import DEMO_ROOT, Scene

        name = scene_name(self.ycb_class, self.approach)
        scene = Scene(name, self.ycb_class, DEMO_ROOT / name, DEMO_ROOT / name, True)  # only its object is used
        env = make_env("HerdDexYCB", target, 0.0, scene=scene, states=self.placement_states(timing.fps))
        try:
            env.reset_to_state(0)
            plan = scripted_grasp.grasp_plan(self.start_qpos, phases=timing.phases, approach=self.approach_move,
                                             lift=self.lift_move)
            run = scripted_grasp.run_plan(env, plan, record=True)
            world_to_table = np.linalg.inv(env.table_to_world)
            control_freq = float(env.control_freq)
        finally:
            env.close()
        R, p = world_to_table[:3, :3], world_to_table[:3, 3]
        t_sim = np.arange(len(run["hand_qpos"])) / control_freq
        t = np.arange(timing.frames(control_freq)) / timing.fps
        hand = np.stack([np.interp(t, t_sim, run["hand_qpos"][:, j]) for j in range(len(QPOS_NAMES))], axis=1)
        pos = np.stack([np.interp(t, t_sim, run["object_pos"][:, j]) for j in range(3)], axis=1) @ R.T + p
        rots = Rotation.from_matrix(R) * Rotation.from_quat(run["object_quat_wxyz"][:, [1, 2, 3, 0]])
        quat = Slerp(t_sim, rots)(t).as_quat()[:, [3, 0, 1, 2]]
        lift = float(pos[-1, 2] - pos[0, 2])
        if min_lift is not None and lift < min_lift:
            raise RuntimeError(f"{self.ycb_class}: the simulated grasp lifted the object {lift:.3f} m (< {min_lift} m)")
        return {"hand_qpos": hand, "object_pos": pos, "object_quat_wxyz": quat, "max_lift_m": run["max_lift_m"]}


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera -> table transform of an OpenCV camera (z forward, y down) at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


CAMERAS_IN_TABLE = (look_at((0.05, -0.55, 0.45), (0.0, 0.05, 0.08)), look_at((0.55, 0.35, 0.5), (0.0, 0.05, 0.08)))


def make_demo(root: str | Path, ycb_class: str, seed: int = 0, noise: NoiseModel = NoiseModel(),
              timing: Timing = Timing(), placement: Placement | None = None, approach: str = "top",
              min_lift: float | None = MIN_LIFT) -> dict:
    """Write one synthetic scene under ``root`` (a DexYCB-style root); returns paths and summary figures.

    ``approach="side"`` is the side grasp (``GraspScene``); turned from the top grasp, it
    closes on the object but does not hold it up (the fingers tip it over), so it is a
    fixture of fitting and placement (pass ``min_lift=None``), not a demonstration to replay.
    """
    root = Path(root)
    rng = np.random.default_rng(seed)
    grasp = GraspScene(ycb_class, placement, approach=approach)
    sim = grasp.simulate(timing, min_lift=min_lift)
    qs, obj_pos, obj_quat = sim["hand_qpos"], sim["object_pos"], sim["object_quat_wxyz"]
    scene = grasp.scene
    mano, keypoints, penetration = [], [], []
    for t, q in enumerate(qs):
        scene.set_object_pose(obj_pos[t], obj_quat[t])
        scene.set_qpos(q)
        mano.append(scene.mano_joints())
        keypoints.append(scene.keypoints())
        penetration.append(min(0.0, min(mujoco.mj_geomDistance(scene.model, scene.data, int(g), scene.object_geom, 0.1, None)
                                        for g in scene.hand_geoms)))
    mano, keypoints = np.array(mano), np.array(keypoints)
    F = len(qs)

    table_to_world = np.linalg.inv(CAMERAS_IN_TABLE[0])  # world = camera 0
    cam_to_world = {s: table_to_world @ T for s, T in zip(SERIALS, CAMERAS_IN_TABLE)}
    joint_cam = {}
    for serial in SERIALS:
        table_to_cam = np.linalg.inv(cam_to_world[serial]) @ table_to_world
        local = mano @ table_to_cam[:3, :3].T + table_to_cam[:3, 3]
        local = local + rng.normal(0.0, noise.joint_sigma_m, local.shape)
        local[rng.random(F) < noise.camera_dropout] = -1.0
        joint_cam[serial] = local
    rot_noise = Rotation.from_rotvec(np.deg2rad(rng.normal(0, noise.object_rot_sigma_deg, (F, 3))))
    world_rot = Rotation.from_matrix(table_to_world[:3, :3]) * rot_noise * Rotation.from_quat(obj_quat[:, [1, 2, 3, 0]])
    world_pos = (obj_pos + rng.normal(0, noise.object_pos_sigma_m, obj_pos.shape)) @ table_to_world[:3, :3].T + table_to_world[:3, 3]
    pose_y = np.concatenate([world_rot.as_quat(), world_pos], axis=1)[:, None, :]

    name = scene_name(ycb_class, approach)
    scene_root = root / name
    meta = {
        "synthetic": True,
        "generator": "scripts/make_synthetic_demos.py (herd_robosuite.demos.dexycb.synthetic)",
        "seed": int(seed),
        "description": "Adroit hand (not a human) grasping and lifting an embedded YCB primitive, simulated in "
                       "HerdDexYCB's physics; MANO-order joints are the hand's own points, seen by two virtual "
                       "cameras with noise.",
        "noise": asdict(noise),
        "timing": asdict(timing),
        "placement": asdict(grasp.placement),
        "approach": approach,
        "true_states": f"../{TRUE_STATES}",
    }
    seq_dir = write_sequence(
        scene_root, SUBJECT, SEQUENCE, serials=list(SERIALS), cam_to_world=cam_to_world,
        apriltag_to_world=table_to_world, extrinsics_id=EXTRINSICS_ID, ycb_ids=[ycb_id_of_class(ycb_class)],
        grasp_index=0, mano_side="right", mano_calib=MANO_CALIB, pose_y=pose_y, joint_3d_cam=joint_cam, extra_meta=meta,
    )
    model_dir = scene_root / "models" / ycb_class
    model_dir.mkdir(parents=True, exist_ok=True)
    grasp.mesh.export(model_dir / "textured_simple.obj")
    mount_pos, mount_quat = scene.mount
    truth = StateTrajectory(
        hand_qpos=qs, mount_pos=mount_pos, mount_quat_wxyz=mount_quat, object_pos=obj_pos, object_quat_wxyz=obj_quat,
        keypoints=keypoints, fps=timing.fps, frame="table", world_to_frame=np.linalg.inv(table_to_world),
        ycb_class=ycb_class, source="synthetic-truth",
    )
    truth.save(seq_dir / TRUE_STATES)
    return {
        "scene": name, "sequence_dir": str(seq_dir), "frames": F,
        "min_signed_distance_m": float(min(penetration)),
        "object_lift_m": round(float(obj_pos[-1, 2] - obj_pos[0, 2]), 4),
        "object_turn_deg": round(float(np.rad2deg((Rotation.from_quat(obj_quat[-1, [1, 2, 3, 0]])
                                                   * Rotation.from_quat(obj_quat[0, [1, 2, 3, 0]]).inv()).magnitude())), 2),
    }


def make_all(root: str | Path, seed: int = 0) -> list[dict]:
    """Every embedded object's scene, seeds ``seed``, ``seed + 1``, ... in sorted class order."""
    return [make_demo(root, c, seed=seed + i) for i, c in enumerate(sorted(EMBEDDED_YCB))]

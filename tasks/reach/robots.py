"""The two arms of the reach task and how their MuJoCo models are built.

Both arms are driven the same way: one joint-velocity servo per degree of
freedom (the ball shoulder of the 5-DoF arm gets three, about its local axes),
with gravity compensated on every link, as a real arm's on-board controller
does. The task (target and obstacle) is added to the robot's model with
``mujoco.MjSpec``, so the robot files stay the robot alone.

* ``arm5``: the human-arm-like model of this project (``arm5.xml``).
* ``kinova``: Kinova Gen3 7-DoF, taken from robosuite's ``Kinova3`` robot model
  (its meshes, inertias, joint ranges and damping), with robosuite's torque
  motors swapped for velocity servos limited to the same torques.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent

OBSTACLE_RGBA = (0.15, 0.35, 0.95, 0.55)  # blue, as in the paper's Fig. 1
TARGET_RGBA = (0.1, 0.85, 0.2, 0.9)  # green


@dataclass(frozen=True)
class Workspace:
    """Where goals are drawn: a spherical shell around the shoulder, cut by planes.

    ``plane_z`` is the height of sub-task 1's planar goals ("the z = 0 plane" of
    the paper, at shoulder height here). ``follow_centre``/``follow_half_extent``
    describe the box that a motion-capture recording is mapped onto; every point
    of that box is inside the shell.
    """

    shoulder: tuple[float, float, float]
    r_min: float
    r_max: float
    x_min: float
    z_min: float
    plane_z: float
    follow_centre: tuple[float, float, float]
    follow_half_extent: tuple[float, float, float]

    def contains(self, point: np.ndarray) -> bool:
        offset = np.asarray(point) - np.asarray(self.shoulder)
        r = float(np.linalg.norm(offset))
        return self.r_min <= r <= self.r_max and point[0] >= self.x_min and point[2] >= self.z_min


@dataclass(frozen=True)
class ArmSpec:
    """What the task needs to know about one arm."""

    name: str
    joints: tuple[str, ...]  # every joint of the arm, in qpos order
    fingertip_site: str
    link_geoms: tuple[str, ...]  # geoms whose distance to the obstacle is d_O
    home_qpos: tuple[float, ...]
    max_joint_speed: float  # rad/s; the policy's unit action moves a joint this fast
    workspace: Workspace
    obstacle_radius: float = 0.03
    control_dt: float = 0.05  # s, 20 Hz as the policy's control rate
    description: str = ""
    extra: dict = field(default_factory=dict)


ARM5 = ArmSpec(
    name="arm5",
    joints=("shoulder", "elbow", "wrist"),
    fingertip_site="fingertip",
    link_geoms=("upper_arm_link", "forearm_link", "hand_link"),
    # identity quaternion of the ball shoulder, elbow bent 60°, wrist straight:
    # the hand rests in front of the body.
    home_qpos=(1.0, 0.0, 0.0, 0.0, 1.05, 0.0),
    max_joint_speed=1.5,
    workspace=Workspace(
        shoulder=(0.0, 0.0, 0.0),
        r_min=0.2,
        r_max=0.55,
        x_min=0.05,
        z_min=-0.45,
        plane_z=0.0,
        follow_centre=(0.36, 0.0, 0.0),
        follow_half_extent=(0.1, 0.15, 0.12),
    ),
    description="5-DoF human-like arm: ball shoulder (3), elbow hinge, wrist hinge",
)

KINOVA = ArmSpec(
    name="kinova",
    joints=tuple(f"robot0_Actuator{i}" for i in range(1, 8)),
    fingertip_site="fingertip",
    link_geoms=tuple(
        f"robot0_{part}_collision" for part in ("ha1", "ha2", "f", "w1", "w2", "b")
    ),
    home_qpos=(0.0, 0.65, 0.0, 1.89, 0.0, 0.6, -np.pi / 2),  # robosuite's Kinova3 init_qpos
    max_joint_speed=1.2,  # the Gen3's actuators turn at up to ~1.2-1.4 rad/s
    workspace=Workspace(
        shoulder=(0.0, 0.0, 0.285),
        r_min=0.3,
        r_max=0.75,
        x_min=0.15,
        z_min=0.08,
        plane_z=0.285,
        follow_centre=(0.5, 0.0, 0.4),
        follow_half_extent=(0.12, 0.2, 0.15),
    ),
    description="Kinova Gen3 7-DoF (robosuite's Kinova3 model)",
)

ARMS = {spec.name: spec for spec in (ARM5, KINOVA)}


def arm_spec(name: str) -> ArmSpec:
    try:
        return ARMS[name]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}: expected one of {sorted(ARMS)}") from None


def _robot_spec(arm: ArmSpec) -> mujoco.MjSpec:
    if arm.name == "arm5":
        return mujoco.MjSpec.from_file(str(HERE / "arm5.xml"))
    return _kinova_spec()


def _kinova_spec() -> mujoco.MjSpec:
    """robosuite's Kinova3 MJCF with its torque motors replaced by velocity servos."""
    from herd_robosuite.utils.quiet import silence_robosuite

    silence_robosuite()
    from robosuite.models.robots import Kinova3

    spec = mujoco.MjSpec.from_string(Kinova3(idn=0).get_xml())
    spec.option.timestep = 0.005
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    torque_limits = {}
    for actuator in list(spec.actuators):
        torque_limits[actuator.target] = float(actuator.ctrlrange[1])
        spec.delete(actuator)
    for body in spec.bodies:
        if body.name.startswith("robot0_"):
            body.gravcomp = 1.0
    for joint_name in KINOVA.joints:
        limit = torque_limits[joint_name]
        gain = 60.0 if limit > 20 else 15.0
        actuator = spec.add_actuator(name=joint_name.replace("Actuator", "vel_j"), target=joint_name)
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_velocity(kv=gain)
        actuator.ctrlrange = [-3.0, 3.0]
        actuator.forcelimited = True
        actuator.forcerange = [-limit, limit]
    hand = spec.body("robot0_right_hand")
    hand.add_site(name="fingertip", pos=[0, 0, 0], size=[0.012, 0, 0], rgba=[0.9, 0.2, 0.2, 1])
    world = spec.worldbody
    world.add_light(name="key", pos=[0.6, -1.0, 2.0], dir=[-0.3, 0.5, -1.0])
    world.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.5, 1.5, 0.01],
        rgba=[0.85, 0.85, 0.82, 1], contype=0, conaffinity=0,
    )
    return spec


def build_model(arm: ArmSpec) -> mujoco.MjModel:
    """The arm with a green target site and a blue obstacle sphere, both mocap bodies.

    The obstacle touches the arm's collision geoms only (``contype`` 0,
    ``conaffinity`` 1); whether contacts are computed at all is switched per
    episode by the environment (off in training, as in the paper).
    """
    spec = _robot_spec(arm)
    world = spec.worldbody
    target = world.add_body(name="target", mocap=True, pos=[0.3, 0.0, 0.0])
    target.add_site(
        name="target", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.015, 0, 0], rgba=list(TARGET_RGBA)
    )
    obstacle = world.add_body(name="obstacle", mocap=True, pos=[0.3, 0.2, 0.0])
    obstacle.add_geom(
        name="obstacle", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[arm.obstacle_radius, 0, 0],
        rgba=list(OBSTACLE_RGBA), contype=0, conaffinity=1,
    )
    world.add_camera(name="overview", pos=_camera_pos(arm), xyaxes=_camera_axes(arm))
    return spec.compile()


def _camera_pos(arm: ArmSpec) -> list[float]:
    centre = np.asarray(arm.workspace.follow_centre)
    return list(centre + np.array([0.25, -1.1, 0.55]) * (arm.workspace.r_max / 0.55))


def _camera_axes(arm: ArmSpec) -> list[float]:
    # x to the right of the view, y up-ish: looking from the front-right, slightly above.
    return [1.0, 0.2, 0.0, -0.08, 0.4, 0.9]

"""A picture like the HERD supplementary's Figure 4: human keypoints as red spheres over the fitted hand.

Top row: the object and the human's 10 keypoints (red) alone; bottom row: the
same with the retargeted Adroit hand. Rendered offscreen with MuJoCo (set
``MUJOCO_GL=egl`` on a machine without a display).
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from lxml import etree

from herd_robosuite.demos.handscene import HandScene
from herd_robosuite.demos.state_trajectory import StateTrajectory

SPHERE_RADIUS = 0.006
FIGURE_GROUP = 2  # object and spheres; the hand's collision geoms (group 0) are hidden


def _figure_model(scene: HandScene) -> tuple[mujoco.MjModel, mujoco.MjData]:
    root = etree.fromstring(scene.xml.encode())
    world = root.find("worldbody")
    for geom in root.iter("geom"):
        if geom.get("name") == "ik_object_geom":
            geom.set("group", str(FIGURE_GROUP))
    etree.SubElement(world, "light", pos="0 0 1.5", dir="0 0 -1", diffuse="0.8 0.8 0.8")
    etree.SubElement(world, "geom", name="fig_table", type="plane", size="0.6 0.6 0.01", rgba="0.85 0.85 0.85 1",
                     contype="0", conaffinity="0", group=str(FIGURE_GROUP))
    for k in range(10):
        body = etree.SubElement(world, "body", name=f"fig_kp{k}", mocap="true")
        etree.SubElement(body, "geom", type="sphere", size=str(SPHERE_RADIUS), rgba="0.9 0.05 0.05 1",
                         contype="0", conaffinity="0", group=str(FIGURE_GROUP))
    model = mujoco.MjModel.from_xml_string(etree.tostring(root).decode())
    return model, mujoco.MjData(model)


def _caption(image: np.ndarray, text: str) -> np.ndarray:
    """The image with a line of text in a white band above it."""
    from PIL import Image, ImageDraw

    band = Image.new("RGB", (image.shape[1], 22), "white")
    ImageDraw.Draw(band).text((6, 5), text, fill="black")
    return np.concatenate([np.asarray(band), image], axis=0)


def render_figure(traj: StateTrajectory, object_mesh, path: str | Path, frames=None, size=(320, 320)) -> Path:
    """Save a 2 x N PNG for ``frames`` (default: 4 spread over the trajectory)."""
    from PIL import Image

    if "human_keypoints" not in traj.extras:
        raise ValueError("the trajectory has no human_keypoints (only retargeted trajectories can be drawn)")
    human = traj.extras["human_keypoints"]
    frames = list(frames) if frames is not None else list(np.linspace(0, traj.num_frames - 1, 4).round().astype(int))
    scene = HandScene(object_mesh, traj.mount_pos, traj.mount_quat_wxyz)
    model, data = _figure_model(scene)
    hand_qpos_adr = scene.qpos_adr
    object_mocap = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "ik_object")]
    kp_mocap = [model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"fig_kp{k}")] for k in range(10)]
    width, height = size
    renderer = mujoco.Renderer(model, height=height, width=width)
    camera = mujoco.MjvCamera()
    camera.azimuth, camera.elevation, camera.distance = 125.0, -30.0, 0.45
    rows = [[], []]
    for t in frames:
        data.qpos[hand_qpos_adr] = traj.hand_qpos[t]
        data.mocap_pos[object_mocap] = traj.object_pos[t]
        data.mocap_quat[object_mocap] = traj.object_quat_wxyz[t]
        for k, m in enumerate(kp_mocap):
            data.mocap_pos[m] = human[t, k]
        mujoco.mj_kinematics(model, data)
        camera.lookat[:] = human[t].mean(0)
        for row, show_hand in ((0, False), (1, True)):
            option = mujoco.MjvOption()
            option.geomgroup[:] = 0
            option.geomgroup[FIGURE_GROUP] = 1
            option.geomgroup[1] = 1 if show_hand else 0
            renderer.update_scene(data, camera=camera, scene_option=option)
            rows[row].append(renderer.render())
    renderer.close()
    image = np.concatenate([np.concatenate(r, axis=1) for r in rows], axis=0)
    if bool(traj.extras.get("mirrored", False)):
        image = _caption(image, "left hand, mirrored: the right Adroit hand performs the reflected scene")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path

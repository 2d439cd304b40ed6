"""Synthetic demonstrations: DexYCB layout the loader reads, true states from a simulated grasp that lifts."""
import json
import subprocess
import sys

import numpy as np
import pytest

from herd_robosuite.demos.dexycb import load_sequence
from herd_robosuite.demos.dexycb.synthetic import MIN_LIFT, NoiseModel, Placement, Timing, make_demo
from herd_robosuite.demos.handscene import HandScene
from herd_robosuite.demos.penetration import PenetrationMeter
from herd_robosuite.demos.state_trajectory import load_state_trajectory
from herd_robosuite.tasks.objects import EMBEDDED_YCB, primitive_mesh
from herd_robosuite.tasks.scenes import get_scene, list_scenes



def test_generated_demo_loads_with_its_noise_model(tmp_path):
    noise = NoiseModel(joint_sigma_m=0.003, camera_dropout=0.2)
    info = make_demo(tmp_path, "009_gelatin_box", seed=3, noise=noise)
    assert info["frames"] == Timing().frames() and info["min_signed_distance_m"] > -0.002
    seq = load_sequence(info["sequence_dir"])
    truth = load_state_trajectory(f"{info['sequence_dir']}/true_states.npz")
    assert seq.meta["synthetic"] is True and seq.meta["noise"]["joint_sigma_m"] == 0.003
    assert seq.ycb_class == "009_gelatin_box" and seq.mesh_path.is_file() and len(seq.serials) == 2
    table = seq.transformed(truth.world_to_frame)  # the true states are in the table frame
    scene = HandScene(primitive_mesh("009_gelatin_box"), truth.mount_pos, truth.mount_quat_wxyz)
    errors = []
    for t in np.flatnonzero(seq.hand_valid):
        scene.set_qpos(truth.hand_qpos[t])
        errors.append(np.linalg.norm(table.hand_joints[t] - scene.mano_joints(), axis=1))
    errors = np.concatenate(errors)
    # Fused noise of 1-2 cameras at 3 mm per coordinate: mean 3-D error about 3-5 mm, never a bias of cm.
    assert 0.0015 < errors.mean() < 0.006
    assert np.abs(table.object_pos - truth.object_pos).max() < 0.006
    lift = truth.object_pos[-1, 2] - truth.object_pos[0, 2]
    assert lift == pytest.approx(info["object_lift_m"], abs=1e-4) and lift > MIN_LIFT
    assert (~seq.camera_valid).any()  # the dropout happened and the loader saw it


@pytest.mark.parametrize("ycb_class", sorted(EMBEDDED_YCB))
def test_true_grasp_is_physical_and_lifts(ycb_class, tmp_path):
    """Simulated contacts: the true hand presses on the object (small penetration), closes, and lifts it."""
    info = make_demo(tmp_path, ycb_class, seed=0)
    truth = load_state_trajectory(f"{info['sequence_dir']}/true_states.npz")
    scene = HandScene(primitive_mesh(ycb_class), truth.mount_pos, truth.mount_quat_wxyz)
    meter = PenetrationMeter(scene)
    volumes = []
    for t in range(truth.num_frames):
        scene.set_object_pose(truth.object_pos[t], truth.object_quat_wxyz[t])
        scene.set_qpos(truth.hand_qpos[t])
        volumes.append(meter.volume())
    assert np.mean(volumes) < 1e-6 and info["min_signed_distance_m"] > -0.003  # < 1 cm³ per frame, < 3 mm deep
    assert truth.hand_qpos[-1, 6:].any() and not truth.hand_qpos[0, 8:].any()  # the fingers closed from open
    assert info["object_lift_m"] > MIN_LIFT and truth.object_pos[0, 2] > 0


def test_a_grasp_that_does_not_lift_is_refused(tmp_path):
    with pytest.raises(RuntimeError, match="lifted the object"):
        make_demo(tmp_path, "061_foam_brick", placement=Placement(x_offset=-0.02))  # the thumb misses it


def test_shipped_scenes_are_registered():
    scenes = list_scenes()
    assert sorted(s.ycb_class for s in scenes) == sorted(EMBEDDED_YCB)
    for scene in scenes:
        assert scene.synthetic and scene.states_path.is_file() and scene.true_states_path is not None
        states = scene.load_states()
        assert states.num_frames == scene.load_sequence().num_frames and states.frame == "table"
        obj = scene.make_object()
        assert obj.name == scene.ycb_class
    assert get_scene(scenes[0].name) == scenes[0]
    assert get_scene(scenes[0].sequence_dir).ycb_class == scenes[0].ycb_class
    with pytest.raises(ValueError, match="neither"):
        get_scene("no_such_scene")


def test_herd_scenes_json():
    out = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "scenes", "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    scenes = json.loads(out.stdout)["scenes"]
    assert len(scenes) >= 5 and all(s["states"] and s["object"]["mass_kg"] > 0 for s in scenes)


def _quat_angle_deg(q1, q2) -> np.ndarray:
    """Angles (deg) between rows of two arrays of unit quaternions (any component order, the same in both)."""
    return np.rad2deg(2 * np.arccos(np.clip(np.abs(np.sum(q1 * q2, axis=-1)), 0.0, 1.0)))


# How far a regenerated demo may lie from the shipped one. The grasp is simulated: another CPU, or
# a change of the robot's physics elsewhere (its arm controller, say), changes the last bits of a
# step and contact amplifies them over the 107 frames. Measured after such a change: object 2.8 mm
# and 3.5 deg, keypoints 7.6 mm, hand joints 0.09 rad; the same grasp (lift 0.113 m, turn 26 deg).
OBJECT_POS_TOL = 0.006  # m
OBJECT_ANGLE_TOL = 6.0  # deg
KEYPOINT_TOL = 0.015  # m
LIFT_TOL = 0.01  # m


def test_generator_is_deterministic_and_matches_the_shipped_demo(tmp_path):
    """Bitwise the same twice on one machine; within the physics' tolerance of the shipped demo anywhere."""
    from herd_robosuite.tasks.objects.ycb import EMBEDDED_YCB as ALL

    ycb_class = "061_foam_brick"
    seed = sorted(ALL).index(ycb_class)  # the script's seeds: 0, 1, ... in sorted class order
    first = make_demo(tmp_path / "a", ycb_class, seed=seed)
    second = make_demo(tmp_path / "b", ycb_class, seed=seed)
    for rel in ("pose.npz", "900000000001/labels_000040.npz", "true_states.npz"):
        with np.load(f"{first['sequence_dir']}/{rel}") as a, np.load(f"{second['sequence_dir']}/{rel}") as b:
            assert sorted(a.files) == sorted(b.files)
            for key in a.files:
                assert np.array_equal(a[key], b[key]), (rel, key)
    shipped = get_scene(f"{ycb_class}_synthetic").sequence_dir
    with np.load(f"{first['sequence_dir']}/true_states.npz") as new, np.load(shipped / "true_states.npz") as old:
        assert sorted(new.files) == sorted(old.files)
        assert new["hand_qpos"].shape == old["hand_qpos"].shape
        assert np.abs(new["object_pos"] - old["object_pos"]).max() < OBJECT_POS_TOL
        assert _quat_angle_deg(new["object_quat_wxyz"], old["object_quat_wxyz"]).max() < OBJECT_ANGLE_TOL
        assert np.linalg.norm(new["keypoints"] - old["keypoints"], axis=-1).max() < KEYPOINT_TOL
        lift = lambda z: z[:, 2].max() - z[0, 2]  # noqa: E731  (the grasp's outcome: how high the object went)
        assert abs(lift(new["object_pos"]) - lift(old["object_pos"])) < LIFT_TOL
        np.testing.assert_array_equal(new["mount_pos"], old["mount_pos"])  # placement is not simulated
    with np.load(f"{first['sequence_dir']}/pose.npz") as new, np.load(shipped / "pose.npz") as old:
        np.testing.assert_array_equal(new["pose_m"], old["pose_m"])  # the hand's pose parameters: not simulated
        assert np.abs(new["pose_y"][..., 4:] - old["pose_y"][..., 4:]).max() < OBJECT_POS_TOL


def test_herd_retarget_cli(tmp_path):
    out = tmp_path / "states.npz"
    run = subprocess.run(
        [sys.executable, "-m", "herd_robosuite.cli", "retarget", "061_foam_brick_synthetic", "--frames", "0:3",
         "--out", str(out), "--no-progress", "--json"],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["frames"] == 3 and result["ik_keypoint_err_mm"] < 5.0 and out.is_file()
    assert result["quality"] == "good" and "warning" not in run.stderr
    assert load_state_trajectory(out).num_frames == 3
    bad = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", "061_foam_brick_synthetic", "--frames", "a:b"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--frames" in bad.stderr

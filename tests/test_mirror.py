"""Left hands: the exact mirror image of a shipped demo, read as a left hand and performed by the right Adroit hand."""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.dexycb.loader import load_sequence
from herd_robosuite.demos.dexycb.mirror import as_right_hand, mirror_mesh, write_mirrored_sequence
from herd_robosuite.demos.state_trajectory import load_state_trajectory
from herd_robosuite.tasks.scenes import get_scene

SCENE = "008_pudding_box_synthetic"


@pytest.fixture(scope="module")
def mirrored(tmp_path_factory):
    """(original scene, the folder of its mirror image as a left-hand DexYCB recording)."""
    scene = get_scene(SCENE)
    return scene, write_mirrored_sequence(scene.sequence_dir, tmp_path_factory.mktemp("mirror"), scene.dataset_root)


def _retarget(sequence, out, frames="0:4"):
    run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", str(sequence), "--frames", frames,
                          "--out", str(out), "--no-progress", "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout)


def test_the_mirror_image_reads_as_a_left_hand_and_mirrors_back_exactly(mirrored):
    scene, folder = mirrored
    original = scene.load_sequence()
    left = load_sequence(folder)
    assert left.mano_side == "left" and get_scene(folder).mano_side == "left"
    for T in list(left.cam_to_world.values()) + [left.apriltag_to_world]:
        assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)  # extrinsics stay proper rotations
    np.testing.assert_allclose(left.apriltag_to_world, original.apriltag_to_world, atol=1e-12)  # the table stays
    table = np.linalg.inv(original.apriltag_to_world)
    flip = np.diag([1.0, -1.0, 1.0])
    to_table = lambda p: p @ table[:3, :3].T + table[:3, 3]  # noqa: E731
    np.testing.assert_allclose(to_table(left.hand_joints), to_table(original.hand_joints) @ flip, atol=1e-9)
    back, was_left = as_right_hand(left)
    assert was_left and back.mano_side == "right"
    np.testing.assert_allclose(back.hand_joints, original.hand_joints, atol=1e-9)
    np.testing.assert_allclose(back.object_pos, original.object_pos, atol=1e-6)  # pose.npz holds float32
    angle = (Rotation.from_quat(back.object_quat_xyzw).inv() * Rotation.from_quat(original.object_quat_xyzw)).magnitude()
    assert angle.max() < 1e-6


def test_a_mesh_mirrors_into_a_solid_of_the_same_volume():
    import trimesh

    mesh = trimesh.creation.box((0.1, 0.2, 0.3))
    mesh.apply_translation([0.0, 0.05, 0.0])
    mirrored = mirror_mesh(mesh)
    assert mirrored.is_volume and np.isclose(mirrored.volume, mesh.volume)
    np.testing.assert_allclose(mirrored.bounds[:, 1], -mesh.bounds[::-1, 1])


def test_a_left_hand_is_retargeted_as_its_mirror_image_and_says_so(mirrored, tmp_path):
    scene, folder = mirrored
    original = _retarget(scene.sequence_dir, tmp_path / "right.npz")
    left = _retarget(folder, tmp_path / "left.npz")
    assert original["mirrored"] is False and original["mano_side"] == "right"
    assert left["mirrored"] is True and left["mano_side"] == "left"
    assert left["ik_keypoint_fit_mm"] <= 1.5 * original["ik_keypoint_fit_mm"] + 1.0, (left, original)
    states = load_state_trajectory(tmp_path / "left.npz")
    assert bool(states.extras["mirrored"]) and str(states.extras["mano_side"]) == "left"
    right = load_state_trajectory(tmp_path / "right.npz")
    np.testing.assert_allclose(states.object_pos, right.object_pos, atol=1e-6)  # the right-hand scene again


@pytest.mark.slow
def test_the_mirrored_demo_replays_on_the_hand(mirrored):
    """The whole mirror image retargeted, then replayed open loop by the alpha = 0 robot, as the original is."""
    from herd_robosuite.bench.tasks import replay_demo
    from herd_robosuite.evolution.manager import make_env

    scene, folder = mirrored
    _retarget(folder, folder / "retargeted_states.npz", frames="0:107")
    outcome = {}
    for name in (SCENE, str(folder)):
        env = make_env("HerdDexYCB", "sawyer", 0.0, scene=name)
        outcome[name] = replay_demo(env)
        env.close()
    assert outcome[str(folder)]["success"] == outcome[SCENE]["success"] is True, outcome

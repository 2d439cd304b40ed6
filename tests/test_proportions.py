"""Hands of other proportions: bones rescaled from the wrist out, written as a DexYCB sequence, fitted."""
import json
import subprocess
import sys

import numpy as np

from herd_robosuite.demos.dexycb.loader import load_sequence
from herd_robosuite.demos.dexycb.proportions import (FINGER_JOINTS, PARENT, PROPORTIONS, HandProportions, rescale_joints,
                                              write_rescaled_sequence)
from herd_robosuite.tasks.scenes import get_scene

SCENE = "008_pudding_box_synthetic"


def test_every_bone_takes_its_own_factor_and_keeps_its_direction():
    rng = np.random.default_rng(0)
    joints = rng.normal(size=(3, 21, 3))
    hand = HandProportions(palm=1.1, proximal=0.85, middle=1.2, distal=0.9, thumb=1.05)
    out = rescale_joints(joints, hand)
    np.testing.assert_array_equal(out[:, 0], joints[:, 0])  # the wrist stays
    for j, p in PARENT.items():
        before, after = joints[:, j] - joints[:, p], out[:, j] - out[:, p]
        np.testing.assert_allclose(after, hand.factor(j) * before, atol=1e-12)
    assert hand.factor(FINGER_JOINTS["index"][0]) == 1.1 and hand.factor(FINGER_JOINTS["little"][3]) == 0.9
    assert all(hand.factor(j) == 1.05 for j in FINGER_JOINTS["thumb"])
    np.testing.assert_allclose(rescale_joints(joints, HandProportions()), joints, atol=1e-12)


def test_a_rescaled_sequence_reads_back_with_the_new_hand_and_fits(tmp_path):
    scene = get_scene(SCENE)
    hand = PROPORTIONS["long_fingers"]
    folder = write_rescaled_sequence(scene.sequence_dir, tmp_path, hand, scene.dataset_root)
    original, rescaled = scene.load_sequence(), load_sequence(folder)
    np.testing.assert_allclose(rescaled.object_pos, original.object_pos)
    assert rescaled.meta["hand_proportions"]["middle"] == hand.middle
    seen = np.all(np.isfinite(original.hand_joints), axis=(1, 2)) & np.all(np.isfinite(rescaled.hand_joints), axis=(1, 2))
    # the loader fuses the cameras; bone lengths scale whatever the fusion (within the cameras' noise)
    j, p = FINGER_JOINTS["middle"][2], FINGER_JOINTS["middle"][1]
    ratio = (np.linalg.norm(rescaled.hand_joints[seen, j] - rescaled.hand_joints[seen, p], axis=1).mean()
             / np.linalg.norm(original.hand_joints[seen, j] - original.hand_joints[seen, p], axis=1).mean())
    assert abs(ratio - hand.middle) < 0.05
    run = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "retarget", str(folder), "--frames", "0:4",
                          "--out", str(tmp_path / "states.npz"), "--no-progress", "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    fitted = json.loads(run.stdout)
    original_fit = scene.load_states().fit_quality()["keypoint_fit_mm"]
    assert original_fit < fitted["ik_keypoint_fit_mm"] < 10.0  # harder than Adroit's own hand, still a good fit


def test_bone_calibration_measures_the_recorded_hand_and_undoes_its_proportions():
    from herd_robosuite.demos.dexycb.proportions import bone_lengths, calibration_factors
    from herd_robosuite.demos.retarget import adroit_bone_lengths

    rng = np.random.default_rng(1)
    adroit = adroit_bone_lengths()
    assert adroit[0] == 0 and np.all(adroit[1:] > 0.005)
    hand = PROPORTIONS["short_fingers"]
    joints = rng.normal(size=(40, 21, 3)) * 0.05
    for j, p in sorted(PARENT.items()):  # a hand with Adroit's bones in random poses, then given other proportions
        direction = joints[:, j] - joints[:, p]
        joints[:, j] = joints[:, p] + adroit[j] * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    human = rescale_joints(joints, hand)
    human[5] = np.nan  # a frame where the hand was missed
    factors = calibration_factors(human, adroit)
    np.testing.assert_allclose(factors[1:], [1 / hand.factor(j) for j in range(1, 21)], rtol=1e-9)
    np.testing.assert_allclose(bone_lengths(rescale_joints(human[:5], factors)), bone_lengths(joints[:5]), atol=1e-12)

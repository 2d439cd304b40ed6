"""Retargeting: IK recovers a known hand pose; the penetration penalty pushes the hand out of the object."""
import numpy as np
import pytest

from herd_robosuite.demos.handscene import QPOS_NAMES, HandScene
from herd_robosuite.demos.penetration import PenetrationMeter, intersection_volume_trimesh
from herd_robosuite.demos.retarget import HUMAN_KEYPOINTS, RetargetConfig, Retargeter
from herd_robosuite.demos.state_trajectory import StateTrajectory, load_state_trajectory
from herd_robosuite.tasks.objects import primitive_mesh

MOUNT = (np.array([0.0, -0.55, 0.12]), np.array([0.0, 0.0, 0.70710678, 0.70710678]))  # forearm +y, palm down


def _known_poses(scene, frames, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = scene.qpos_range.T
    q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, len(QPOS_NAMES))
    poses = np.array([q0 + t * 0.004 * (hi - lo) for t in range(frames)])
    joints, keypoints = [], []
    for q in poses:
        scene.set_qpos(q)
        joints.append(scene.mano_joints())
        keypoints.append(scene.keypoints())
    return poses, np.array(joints), np.array(keypoints)


def test_ik_recovers_a_known_hand_pose():
    mesh = primitive_mesh("061_foam_brick")
    truth = HandScene(mesh, *MOUNT)
    _, joints, keypoints = _known_poses(truth, frames=3)
    far = np.tile([3.0, 3.0, 3.0], (3, 1))  # object out of the way: keypoints only
    out = Retargeter(mesh).run(joints, far, np.tile([1.0, 0, 0, 0], (3, 1)))
    fitted_keypoints, fit_err = out[3], out[4]
    recovery = np.linalg.norm(fitted_keypoints - keypoints, axis=2)
    assert recovery.mean() < 0.002 and fit_err.max() < 0.003, (recovery.mean(), fit_err)
    # The human keypoints the IK fits are the MANO tips and knuckles, in the hand's keypoint order.
    assert np.allclose(joints[:, HUMAN_KEYPOINTS], keypoints)


def _penetrating_case():
    mesh = primitive_mesh("008_pudding_box")
    scene = HandScene(mesh, *MOUNT)
    q = np.zeros(len(QPOS_NAMES))
    q[:3] = (0.0, 0.1, 0.1)
    scene.set_qpos(q)
    palm = scene.body_positions(["palm"])[0]
    # Box top 6 mm above the palm's underside: the hand as the "human" shows it is inside the box.
    obj_pos = palm + np.array([0.0, 0.04, -0.0111 - 0.0175 + 0.006])
    scene.set_object_pose(obj_pos, [1.0, 0, 0, 0])
    scene.set_qpos(q)
    return mesh, scene, q, obj_pos


def test_intersection_volume_matches_trimesh_boolean():
    _, scene, q, _ = _penetrating_case()
    meter = PenetrationMeter(scene)
    per_geom = meter.volume(per_geom=True)
    assert len(per_geom) >= 2 and sum(per_geom.values()) > 5e-6  # more than 5 cm^3 inside
    assert sum(per_geom.values()) == pytest.approx(intersection_volume_trimesh(scene), rel=1e-5)


def test_penetration_penalty_pushes_the_hand_out():
    mesh, scene, q, obj_pos = _penetrating_case()
    joints = scene.mano_joints()[None]
    before = PenetrationMeter(scene).volume()
    results = {}
    for weight in (0.0, RetargetConfig().penetration_weight):
        r = Retargeter(mesh, RetargetConfig(penetration_weight=weight, first_maxfev=6000))
        out = r.run(joints, obj_pos[None], np.array([[1.0, 0, 0, 0]]), mount=MOUNT)
        r.scene.set_qpos(out[2][0])
        results[weight] = (out[4][0], out[5][0], r.scene.body_positions(["palm"])[0])
    palm_before = scene.body_positions(["palm"])[0]
    (err_free, vol_free, _), (err_pen, vol_pen, palm_pen) = results[0.0], results[RetargetConfig().penetration_weight]
    assert vol_free > 0.5 * before  # without the penalty the IK reproduces the penetrating pose
    assert vol_pen < 0.05 * before and vol_pen < 0.2e-6, (before, vol_free, vol_pen)  # < 0.2 cm^3
    assert palm_pen[2] > palm_before[2] + 0.004  # out through the top: the palm rose (the box top is 6 mm deep)
    assert err_free < 0.002 and err_pen < 0.03  # at the price of keypoint error


def test_state_trajectory_roundtrip_and_errors(tmp_path):
    F = 4
    traj = StateTrajectory(
        hand_qpos=np.zeros((F, 30)), mount_pos=np.zeros(3), mount_quat_wxyz=np.array([1.0, 0, 0, 0]),
        object_pos=np.ones((F, 3)), object_quat_wxyz=np.tile([1.0, 0, 0, 0], (F, 1)), keypoints=np.zeros((F, 10, 3)),
        fps=25.0, frame="table", world_to_frame=np.eye(4), ycb_class="061_foam_brick", source="synthetic-truth",
        extras={"penetration_m3": np.zeros(F)},
    )
    path = traj.save(tmp_path / "s.npz")
    back = load_state_trajectory(path)
    assert back.num_frames == F and back.frame == "table" and back.ycb_class == "061_foam_brick"
    assert np.allclose(back.object_qpos(2), [1, 1, 1, 1, 0, 0, 0]) and "penetration_m3" in back.extras
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k != "hand_qpos"}
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ValueError, match="hand_qpos"):
        load_state_trajectory(tmp_path / "bad.npz")
    arrays["hand_qpos"] = np.zeros((F + 1, 30))
    np.savez(tmp_path / "bad2.npz", **arrays)
    with pytest.raises(ValueError, match="frames"):
        load_state_trajectory(tmp_path / "bad2.npz")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # a copy cut short
    with pytest.raises(ValueError, match="cut.npz is not a readable state trajectory"):
        load_state_trajectory(cut)


@pytest.mark.slow
def test_figures_on_a_shipped_scene():
    """Issue 3's figures on one shipped synthetic demonstration (all five: scripts/make_synthetic_demos.py)."""
    from herd_robosuite.demos.retarget import ROBOT_MOUNT_QUAT, RetargetConfig, retarget_sequence
    from herd_robosuite.tasks.scenes import get_scene

    scene = get_scene("061_foam_brick_synthetic")
    traj = retarget_sequence(scene.load_sequence(), config=RetargetConfig(mount_quat_wxyz=ROBOT_MOUNT_QUAT))  # as shipped
    truth = scene.load_states("true")
    err = np.linalg.norm(traj.keypoints - truth.keypoints, axis=2).mean()
    assert err <= 0.005 and traj.extras["penetration_m3"].mean() <= 1e-6
    # The time per frame is a figure, not a test: scripts/make_synthetic_demos.py reports it (ik_s_per_frame).

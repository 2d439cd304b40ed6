"""The DexYCB loader on tiny sequences written in the dataset's exact layout."""
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from herd_robosuite.demos.dexycb import DexYCBFormatError, load_sequence
from herd_robosuite.demos.dexycb.schema import MANO_JOINTS, write_sequence, ycb_id_of_class

SERIALS = ["836212060125", "839512060362"]
F = 5


def _pose(rotvec, t):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = t
    return T


def _make(tmp_path: Path, *, hand_missing=(), cam0_missing=(), obj_missing=(), cam1_offset=0.0):
    rng = np.random.default_rng(0)
    cams = {SERIALS[0]: _pose([0.1, -0.2, 0.3], [0.5, 0.1, 0.9]), SERIALS[1]: _pose([-0.4, 0.2, 1.0], [-0.3, 0.6, 0.8])}
    joints_world = rng.normal(0, 0.05, (F, 21, 3)) + np.array([0.0, 0.0, 0.7])
    ids = [ycb_id_of_class("003_cracker_box"), ycb_id_of_class("008_pudding_box")]
    quats = Rotation.from_rotvec(np.linspace([0, 0, 0.1], [0.3, 0, 0.5], F)).as_quat()
    trans = np.linspace([0.1, 0.2, 0.6], [0.1, 0.2, 0.9], F)
    pose_y = np.zeros((F, 2, 7))
    pose_y[:, 0] = [0, 0, 0, 1, 0.3, 0.3, 0.7]
    pose_y[:, 1, :4], pose_y[:, 1, 4:] = quats, trans
    for f in obj_missing:
        pose_y[f, 1] = [0, 0, 0, 1, 0, 0, 0]
    joint_cam = {}
    for c, s in enumerate(SERIALS):
        T = cams[s]
        local = (joints_world + (cam1_offset if c == 1 else 0.0) - T[:3, 3]) @ T[:3, :3]
        for f in hand_missing:
            local[f] = -1
        if c == 0:
            for f in cam0_missing:
                local[f] = -1
        joint_cam[s] = local
    seq = write_sequence(
        tmp_path, "20200709-subject-01", "20200709_141754", serials=SERIALS, cam_to_world=cams,
        apriltag_to_world=_pose([0.0, 0.0, 0.2], [0.0, 0.0, 0.5]), extrinsics_id="20200702_151821",
        ycb_ids=ids, grasp_index=1, mano_side="right", mano_calib="20200709-subject-01",
        pose_y=pose_y, joint_3d_cam=joint_cam,
    )
    mesh = tmp_path / "models" / "008_pudding_box" / "textured_simple.obj"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return seq, joints_world, quats, trans, cams


def test_every_field_in_world_frame(tmp_path):
    seq_dir, joints, quats, trans, cams = _make(tmp_path)
    seq = load_sequence(seq_dir, fps=30.0)
    assert seq.num_frames == F and seq.fps == 30.0 and np.allclose(seq.times, np.arange(F) / 30.0)
    assert seq.mano_side == "right" and seq.ycb_class == "008_pudding_box" and seq.ycb_id == 7
    assert seq.all_ycb_ids == [2, 7] and seq.serials == SERIALS
    assert seq.mesh_path == tmp_path / "models" / "008_pudding_box" / "textured_simple.obj"
    assert np.allclose(seq.hand_joints, joints, atol=1e-5) and seq.hand_joints.shape == (F, len(MANO_JOINTS), 3)
    assert seq.hand_valid.all() and seq.camera_valid.all() and seq.object_valid.all()
    assert np.allclose(seq.object_pos, trans, atol=1e-6)
    assert np.allclose(np.abs(np.sum(seq.object_quat_xyzw * quats, axis=1)), 1.0, atol=1e-6)
    assert np.allclose(seq.object_qpos()[:, 3:], seq.object_quat_xyzw[:, [3, 0, 1, 2]])
    assert np.allclose(seq.cam_to_world[SERIALS[1]], cams[SERIALS[1]], atol=1e-6)
    table = seq.transformed(np.linalg.inv(seq.apriltag_to_world))
    assert np.allclose(table.apriltag_to_world, np.eye(4), atol=1e-6)
    back = table.hand_joints @ seq.apriltag_to_world[:3, :3].T + seq.apriltag_to_world[:3, 3]
    assert np.allclose(back, seq.hand_joints, atol=1e-6)


def test_cameras_are_fused_by_their_mean(tmp_path):
    seq_dir, joints, *_ = _make(tmp_path, cam1_offset=0.01, cam0_missing=(2,))
    seq = load_sequence(seq_dir)
    assert np.allclose(seq.hand_joints[0], joints[0] + 0.005, atol=1e-5)  # both cameras: mean
    assert np.allclose(seq.hand_joints[2], joints[2] + 0.01, atol=1e-5)  # only camera 1 has frame 2
    assert seq.camera_valid[2].tolist() == [False, True] and seq.hand_valid.all()


def test_missing_frames_are_masked_and_interpolated(tmp_path):
    seq_dir, joints, quats, trans, _ = _make(tmp_path, hand_missing=(1, 4), obj_missing=(2,))
    seq = load_sequence(seq_dir)
    assert seq.hand_valid.tolist() == [True, False, True, True, False]
    assert np.allclose(seq.hand_joints[1], (joints[0] + joints[2]) / 2, atol=1e-5)
    assert np.allclose(seq.hand_joints[4], joints[3], atol=1e-5)  # held at the end
    assert seq.object_valid.tolist() == [True, True, False, True, True]
    assert np.allclose(seq.object_pos[2], trans[2], atol=1e-6)  # linear path: interpolation is exact
    halfway = (Rotation.from_quat(quats[1]).inv() * Rotation.from_quat(seq.object_quat_xyzw[2])).magnitude()
    assert halfway == pytest.approx((Rotation.from_quat(quats[1]).inv() * Rotation.from_quat(quats[3])).magnitude() / 2, abs=1e-6)
    as_nan = load_sequence(seq_dir, fill="nan")
    assert np.isnan(as_nan.hand_joints[1]).all() and np.isnan(as_nan.object_pos[2]).all()
    assert np.isfinite(as_nan.hand_joints[0]).all()


def _edit_yaml(path, change):
    data = yaml.safe_load(path.read_text())
    change(data)
    path.write_text(yaml.safe_dump(data))


def _edit_npz(path, **arrays):
    with np.load(path) as d:
        data = {k: d[k] for k in d.files}
    data.update(arrays)
    for k in [k for k, v in arrays.items() if v is None]:
        data.pop(k)
    np.savez(path, **data)


EXTR = "calibration/extrinsics_20200702_151821/extrinsics.yml"
CASES = {
    "no_meta": (lambda s, r: (s / "meta.yml").unlink(), "meta.yml", None),
    "meta_no_serials": (lambda s, r: _edit_yaml(s / "meta.yml", lambda d: d.pop("serials")), "meta.yml", "serials"),
    "meta_bad_frames": (lambda s, r: _edit_yaml(s / "meta.yml", lambda d: d.update(num_frames="five")), "meta.yml", "num_frames"),
    "meta_bad_grasp": (lambda s, r: _edit_yaml(s / "meta.yml", lambda d: d.update(ycb_grasp_ind=2)), "meta.yml", "ycb_grasp_ind"),
    "meta_bad_id": (lambda s, r: _edit_yaml(s / "meta.yml", lambda d: d.update(ycb_ids=[3, 99])), "meta.yml", "ycb_ids"),
    "meta_bad_side": (lambda s, r: _edit_yaml(s / "meta.yml", lambda d: d.update(mano_sides=["middle"])), "meta.yml", "mano_sides"),
    "no_extrinsics": (lambda s, r: (r / EXTR).unlink(), "extrinsics.yml", None),
    "extr_missing_cam": (lambda s, r: _edit_yaml(r / EXTR, lambda d: d["extrinsics"].pop(SERIALS[1])), "extrinsics.yml", f"extrinsics.{SERIALS[1]}"),
    "extr_short": (lambda s, r: _edit_yaml(r / EXTR, lambda d: d["extrinsics"].update({SERIALS[0]: [1.0] * 9})), "extrinsics.yml", f"extrinsics.{SERIALS[0]}"),
    "no_pose": (lambda s, r: (s / "pose.npz").unlink(), "pose.npz", "pose_y"),
    "pose_shape": (lambda s, r: _edit_npz(s / "pose.npz", pose_y=np.zeros((F, 2, 6))), "pose.npz", "pose_y"),
    "pose_key": (lambda s, r: _edit_npz(s / "pose.npz", pose_y=None), "pose.npz", "pose_y"),
    "pose_all_identity": (lambda s, r: _edit_npz(s / "pose.npz", pose_y=np.tile([0, 0, 0, 1.0, 0, 0, 0], (F, 2, 1))), "pose.npz", "pose_y"),
    "pose_pickle": (lambda s, r: _edit_npz(s / "pose.npz", pose_y=np.array([{"a": 1}], dtype=object)), "pose.npz", "pose_y"),
    "no_camera_dir": (lambda s, r: [p.unlink() for p in (s / SERIALS[1]).iterdir()] and (s / SERIALS[1]).rmdir(), SERIALS[1], None),
    "no_label": (lambda s, r: (s / SERIALS[0] / "labels_000003.npz").unlink(), "labels_000003.npz", "joint_3d"),
    "label_shape": (lambda s, r: _edit_npz(s / SERIALS[0] / "labels_000001.npz", joint_3d=np.zeros((1, 20, 3))), "labels_000001.npz", "joint_3d"),
    "label_partial": (lambda s, r: _edit_npz(s / SERIALS[0] / "labels_000001.npz", joint_3d=np.r_[-np.ones((3, 3)), np.zeros((18, 3))][None]), "labels_000001.npz", "joint_3d"),
    "no_mesh": (lambda s, r: (r / "models/008_pudding_box/textured_simple.obj").unlink(), "textured_simple.obj", None),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_input_names_file_and_field(tmp_path, case):
    seq_dir, *_ = _make(tmp_path)
    breaker, file_part, field = CASES[case]
    breaker(seq_dir, tmp_path)
    with pytest.raises(DexYCBFormatError) as err:
        load_sequence(seq_dir)
    assert file_part in str(err.value.path) and err.value.field == field, str(err.value)
    assert file_part in str(err.value)


def test_hand_missing_everywhere_is_an_error(tmp_path):
    seq_dir, *_ = _make(tmp_path, hand_missing=range(F))
    with pytest.raises(DexYCBFormatError, match="joint_3d"):
        load_sequence(seq_dir)


def test_mesh_optional(tmp_path):
    seq_dir, *_ = _make(tmp_path)
    (tmp_path / "models/008_pudding_box/textured_simple.obj").unlink()
    assert load_sequence(seq_dir, require_mesh=False).mesh_path is None

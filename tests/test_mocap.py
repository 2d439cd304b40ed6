"""Reading real C3D recordings and CSV files; gap filling, resampling, workspace mapping."""
import numpy as np
import pytest

from herd_robosuite.reach import mocap


def test_vicon_upper_limb_recording(mocap_dir):
    rec = mocap.load_c3d(mocap_dir / "vicon_upper_limb_box.c3d")
    assert rec.rate == 100.0 and rec.n_frames == 580 and rec.units == "mm"
    assert len(rec.labels) == 51
    assert {"Daphnee:WRIST", "Daphnee:INDEX", "Daphnee:STYLr", "boite:gauche_ext"} <= set(rec.labels)
    wrist, valid = rec.marker("Daphnee:WRIST")
    assert valid.all()
    # millimetres converted to metres: the first wrist sample is at (591.0, 606.2, 167.7) mm
    assert np.allclose(wrist[0], [0.591008, 0.606235, 0.167738], atol=1e-5)
    # a box marker has frames with residual < 0: they become gaps (nan, not valid)
    box, box_valid = rec.marker("boite:gauche_ext")
    assert (~box_valid).sum() == 6 and np.isnan(box[~box_valid]).all()
    assert (~rec.valid).sum() == 305


def test_integer_c3d_gait_sample(mocap_dir):
    rec = mocap.load_c3d(mocap_dir / "c3d_org_sample01_gait.c3d")
    assert rec.rate == 50.0 and rec.n_frames == 450 and len(rec.labels) == 26
    assert rec.labels[:3] == ["RFT1", "RFT2", "RFT3"]
    assert (~rec.valid).sum() == 226
    seen = rec.positions[rec.valid]
    # a walking person's markers span metres, not millimetres, once converted
    assert 0.5 < np.ptp(seen[:, 0]) < 10.0


def test_unknown_marker_lists_the_labels(mocap_dir):
    rec = mocap.load_c3d(mocap_dir / "vicon_upper_limb_box.c3d")
    with pytest.raises(ValueError, match="did you mean.*Daphnee:WRIST"):
        rec.marker("WRIST")


def test_fill_gaps_interpolates_and_holds_ends():
    pos = np.array([[np.nan] * 3, [0, 0, 0], [np.nan] * 3, [np.nan] * 3, [3, 6, 9], [np.nan] * 3], dtype=float)
    valid = ~np.isnan(pos[:, 0])
    filled = mocap.fill_gaps(pos, valid)
    assert np.allclose(filled[:, 0], [0, 0, 1, 2, 3, 3])
    assert np.allclose(filled[2], [1, 2, 3])
    with pytest.raises(ValueError, match="missing in every frame"):
        mocap.fill_gaps(pos, np.zeros(6, bool))


def test_real_gaps_are_filled(mocap_dir):
    rec = mocap.load_c3d(mocap_dir / "vicon_upper_limb_box.c3d")
    box, valid = rec.marker("boite:gauche_ext")
    filled = mocap.fill_gaps(box, valid)
    assert np.isfinite(filled).all()
    assert np.allclose(filled[valid], box[valid])


def test_resample_to_control_rate():
    t = np.arange(101) / 100.0
    line = np.stack([t, 2 * t, np.zeros_like(t)], axis=1)
    out = mocap.resample(line, 100.0, 20.0)
    assert out.shape == (21, 3)
    assert np.allclose(out[:, 0], np.arange(21) / 20.0)
    assert np.allclose(out[:, 1], 2 * np.arange(21) / 20.0)


def test_workspace_mapping_normalises_each_axis():
    pts = np.array([[100.0, 0.0, -5.0], [300.0, 50.0, 5.0], [200.0, 25.0, 0.0]])
    mapped = mocap.map_to_workspace(pts, centre=[0.4, 0.0, 0.1], half_extent=[0.1, 0.2, 0.05])
    assert np.allclose(mapped.min(axis=0), [0.3, -0.2, 0.05])
    assert np.allclose(mapped.max(axis=0), [0.5, 0.2, 0.15])
    assert np.allclose(mapped[2], [0.4, 0.0, 0.1])
    uniform = mocap.map_to_workspace(pts, centre=[0, 0, 0], half_extent=[0.1, 0.2, 0.05], uniform=True)
    ratio = np.ptp(uniform, axis=0) / np.ptp(pts, axis=0)
    assert np.allclose(ratio, ratio[0])


def test_csv_recording(tmp_path):
    path = tmp_path / "hand.csv"
    path.write_text("time,hand_x,hand_y,hand_z\n0.00,10,20,30\n0.01,,,\n0.02,12,22,32\n")
    rec = mocap.load_csv(path, units="mm")
    assert rec.labels == ["hand"] and rec.rate == pytest.approx(100.0)
    pos, valid = rec.marker("hand")
    assert valid.tolist() == [True, False, True]
    assert np.allclose(mocap.fill_gaps(pos, valid)[1], [0.011, 0.021, 0.031])


def test_csv_errors_name_what_is_expected(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z\n0,1,2,3\n1,1,2,3\n")
    with pytest.raises(ValueError, match="'time'"):
        mocap.load_csv(bad)
    bad.write_text("time,a,b\n0,1,2\n1,1,2\n")
    with pytest.raises(ValueError, match="_x"):
        mocap.load_csv(bad)
    with pytest.raises(ValueError, match="units"):
        mocap.load_csv(bad, units="inch")
    with pytest.raises(ValueError, match=".c3d or .csv"):
        mocap.load_recording(tmp_path / "x.trc")


def test_not_a_c3d_file(tmp_path):
    junk = tmp_path / "junk.c3d"
    junk.write_bytes(b"\x00" * 600)
    with pytest.raises(ValueError, match="C3D"):
        mocap.load_c3d(junk)


def test_a_truncated_c3d_file_is_an_error_unless_allowed(mocap_dir, tmp_path):
    """A copy cut short (300 kB of 2.2 MB) names itself and how much of it could be read."""
    whole = mocap.load_c3d(mocap_dir / "vicon_upper_limb_box.c3d")
    assert not whole.truncated and whole.n_frames == whole.frames_expected
    cut = tmp_path / "cut.c3d"
    cut.write_bytes((mocap_dir / "vicon_upper_limb_box.c3d").read_bytes()[:300_000])
    with pytest.raises(ValueError, match=rf"cut.c3d is truncated: \d+ of the {whole.n_frames} frames"):
        mocap.load_c3d(cut)
    kept = mocap.load_recording(cut, allow_truncated=True)
    assert kept.truncated and 0 < kept.n_frames < whole.n_frames
    np.testing.assert_array_equal(kept.positions, whole.positions[: kept.n_frames])


def test_hand_trajectory_pipeline(mocap_dir):
    out = mocap.hand_trajectory(mocap_dir / "vicon_upper_limb_box.c3d", "Daphnee:WRIST", 20.0,
                                centre=[0.36, 0, 0], half_extent=[0.1, 0.15, 0.12])
    assert out["resampled"].shape == (116, 3)  # 5.79 s at 20 Hz
    assert np.allclose(out["mapped"].max(axis=0), [0.46, 0.15, 0.12])


def test_a_speed_limit_slows_the_mapped_recording_and_keeps_its_shape(mocap_dir):
    """Teleoperation within the arm's speed: time scaling, the path's extent and order unchanged."""
    args = (mocap_dir / "vicon_upper_limb_box.c3d", "Daphnee:WRIST", 20.0, (0.4, 0.0, 0.1), (0.1, 0.15, 0.1))
    free = mocap.hand_trajectory(*args)
    assert free["time_scale"] == 1.0 and free["peak_speed_m_s"] == free["recording_peak_speed_m_s"] > 0.3
    slow = mocap.hand_trajectory(*args, max_speed=0.3)
    assert slow["peak_speed_m_s"] <= 0.3 and slow["time_scale"] > 1.5
    assert slow["recording_peak_speed_m_s"] == free["peak_speed_m_s"]
    assert len(slow["mapped"]) == pytest.approx(slow["time_scale"] * len(free["mapped"]), rel=0.02)
    np.testing.assert_allclose(slow["mapped"].min(0), free["mapped"].min(0), atol=2e-3)
    np.testing.assert_allclose(slow["mapped"].max(0), free["mapped"].max(0), atol=2e-3)
    # same start (to 0.1 mm: the mapping normalises by the resampled extent, which moves with the samples)
    np.testing.assert_allclose(slow["mapped"][0], free["mapped"][0], atol=1e-4)
    assert np.linalg.norm(slow["mapped"][-1] - free["mapped"][-1]) < 0.01  # same end, to the last resampled frame
    with pytest.raises(ValueError, match="max_speed"):
        mocap.hand_trajectory(*args, max_speed=0.0)

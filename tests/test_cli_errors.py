"""A walk through the CLI's bad-input cases: each is one ``herd: error: ...`` line, exit code 2, no traceback.

Every case is a user's mistake that reaches the command (a value, a file, a
folder), run in-process through ``herd_robosuite.cli.main`` exactly as the
``herd`` entry point runs it.
"""
import pytest

from herd_robosuite.cli import main

SCENE = "008_pudding_box_synthetic"


def _files(tmp_path):
    """Damaged inputs: a text file posing as a policy, damaged checkpoints, a bad CSV, an empty scene folder,
    a comparison's results file cut short."""
    junk = tmp_path / "junk.safetensors"
    junk.write_text("not a policy\n")
    run = tmp_path / "run"
    run.mkdir()
    (run / "evolution.safetensors").write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{broken}")
    (run / "checkpoint.safetensors").write_bytes(b"\xff" * 40)
    csv = tmp_path / "hand.csv"
    csv.write_text("time,wrist_x,wrist_y,wrist_z\n0,1,2,3\n0,1,2,x\n")
    scene = tmp_path / "scene"
    scene.mkdir()
    (tmp_path / "observation.json").write_text('{"rows": [')  # a comparison's results, cut short
    return dict(junk=junk, run=run, csv=csv, scene=scene)


CASES = {
    "alpha out of range": lambda f: ["evaluate", "--scene", SCENE, "--robot", "herd", "--alpha", "1.2"],
    "alpha not a number": lambda f: ["evaluate", "--scene", SCENE, "--robot", "herd", "--alpha", "nan"],
    "alpha of an unknown parameter": lambda f: ["evaluate", "--scene", SCENE, "--robot", "herd", "--alpha", "toes=1"],
    "alpha with the wrong count": lambda f: ["evaluate", "--scene", SCENE, "--robot", "herd", "--alpha", "0.1,0.2"],
    "episodes not an integer": lambda f: ["evaluate", "--scene", SCENE, "--episodes", "many"],
    "unknown scene": lambda f: ["evaluate", "--scene", "no_such_scene"],
    "scene folder without a sequence": lambda f: ["evaluate", "--scene", str(f["scene"])],
    "missing policy": lambda f: ["evaluate", "--scene", SCENE, "--policy", str(f["junk"].with_name("none.safetensors"))],
    "policy that is not one": lambda f: ["evaluate", "--scene", SCENE, "--policy", str(f["junk"])],
    "retarget a missing folder": lambda f: ["retarget", str(f["scene"] / "missing")],
    "retarget an empty folder": lambda f: ["retarget", str(f["scene"])],
    "train-expert resuming a damaged checkpoint": lambda f: ["train-expert", "--scene", SCENE, "--iterations", "1",
                                                             "--run-dir", str(f["run"]), "--resume"],
    "evolve resuming a damaged checkpoint": lambda f: ["evolve", "--preset", "quick", "--json", "--run-dir", str(f["run"]),
                                                       "--resume", "--no-render"],
    "evolve with a negative step": lambda f: ["evolve", "--preset", "quick", "--json", "--step", "-1"],
    "evolve with no exploration": lambda f: ["evolve", "--preset", "quick", "--json", "--exploration-scale", "0"],
    "evolve from a policy that is not one": lambda f: ["evolve", "--preset", "quick", "--json", "--initial-policy",
                                                       str(f["junk"]), "--run-dir", str(f["run"] / "new")],
    "render alphas not numbers": lambda f: ["render", "--alphas", "0,half,1"],
    "follow a CSV with a non-numeric cell": lambda f: ["reach", "follow", "--csv", str(f["csv"]), "--marker", "wrist",
                                                       "--no-video"],
    "follow a missing recording": lambda f: ["reach", "follow", "--c3d", str(f["scene"] / "none.c3d"), "--no-video"],
    "compare with too few steps": lambda f: ["reach", "compare", "copy", "--steps", "10", "--json",
                                             "--results", str(f["scene"] / "compare")],
    "compare into a damaged results file": lambda f: ["reach", "compare", "observation", "--json",
                                                      "--results", str(f["junk"].parent)],
    "unknown command": lambda f: ["evolv"],
}


# What the line must name, where the case has one obvious thing to say.
SAYS = {
    "alpha out of range": "outside [0, 1]",
    "scene folder without a sequence": "meta.yml",
    "policy that is not one": "not a safetensors policy file",
    "evolve with a negative step": "step",
    "evolve with no exploration": "exploration_scale",
    "render alphas not numbers": "half",
    "compare with too few steps": "at least 1000",
    "compare into a damaged results file": "observation.json is not a comparison results file",
}


def _assert_one_error_line(capsys, argv) -> str:
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's own errors exit from inside parse_args
        code = stop.code
    out, err = capsys.readouterr()
    assert code == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("herd: error: "), err
    return lines[0]


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_error_line(case, tmp_path, capsys):
    line = _assert_one_error_line(capsys, CASES[case](_files(tmp_path)))
    assert SAYS.get(case, "") in line


def test_a_truncated_recording_is_named_with_the_frames_read(mocap_dir, tmp_path, capsys):
    cut = tmp_path / "cut.c3d"
    cut.write_bytes((mocap_dir / "vicon_upper_limb_box.c3d").read_bytes()[:300_000])
    line = _assert_one_error_line(capsys, ["reach", "follow", "--c3d", str(cut), "--no-video", "--json"])
    assert "cut.c3d is truncated" in line and "--allow-truncated" in line


def test_mujoco_warnings_go_to_stderr_and_are_still_counted(capfd):
    """A command's JSON is stdout; MuJoCo prints its warnings there unless told otherwise."""
    import mujoco

    from herd_robosuite.utils.quiet import mujoco_warnings_to_stderr

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint type='hinge'/><geom size='0.1'/></body></worldbody></mujoco>")
    data = mujoco.MjData(model)
    previous = mujoco.get_mju_user_warning()
    mujoco_warnings_to_stderr()
    try:
        data.qvel[0] = 1e30  # the step rejects the velocity: mjWARN_BADQVEL
        mujoco.mj_step(model, data)
    finally:
        mujoco.set_mju_user_warning(previous)
    out, err = capfd.readouterr()
    assert out == ""
    assert "MuJoCo warning: Nan, Inf or huge value in QVEL" in err
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1

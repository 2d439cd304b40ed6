"""Offscreen pictures of the evolution path (EGL; works without a GPU)."""
import numpy as np
import pytest
from matplotlib.image import imread

from herd_robosuite.cli import main
from herd_robosuite.models.space import load_space
from herd_robosuite.evolution.render import _render_alphas, render_confinement, render_strip


def _changed(first, second) -> float:
    """Share of pixels that differ clearly between two frames."""
    return float(np.any(np.abs(first.astype(int) - second.astype(int)) > 30, axis=2).mean())


def test_frames_show_the_robot_changing():
    dim = load_space("jaco").dim
    hand, robot = _render_alphas("jaco", [np.zeros(dim), np.ones(dim)], groups=(1,), width=96, height=96,
                                 camera="frontview", env_name="Lift", view="robot")
    assert _changed(hand, robot) > 0.005  # the forearm and hand disappear, the gripper appears


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_hand_view_fills_the_frame_with_the_hand(target):
    """From alpha = 0 to 1 the hand view changes in much more of the frame than the robot view:
    there the hand is a few pixels, here it is most of the picture."""
    dim = load_space(target).dim
    alphas = [np.zeros(dim), np.ones(dim)]
    near = _changed(*_render_alphas(target, alphas, groups=(1,), width=80, height=80, view="hand"))
    far = _changed(*_render_alphas(target, alphas, groups=(1,), width=80, height=80, view="robot"))
    assert near > 0.2 and near > 3 * far, (near, far)  # measured: sawyer 0.30 vs 0.075, jaco 0.25 vs 0.03


def test_unknown_view_is_refused():
    with pytest.raises(ValueError, match="view"):
        render_strip("jaco", "unused.png", alphas=(0.0,), width=64, height=64, view="side")


def test_strip_and_confinement_pictures(tmp_path):
    strip = imread(render_strip("jaco", str(tmp_path / "strip.png"), alphas=(0.0, 1.0), width=64, height=64))
    box = imread(render_confinement("sawyer", str(tmp_path / "box.png"), progress=(0.1, 0.3), width=64, height=64))
    assert strip.ndim == 3 and box.ndim == 3 and strip.shape[1] > strip.shape[0]


def test_render_command_robot_view(tmp_path, capsys):
    out = tmp_path / "robot.png"
    assert main(["render", "--target", "sawyer", "--view", "robot", "--alphas", "0,1", "--width", "64",
                 "--height", "64", "--out", str(out), "--json"]) == 0
    assert '"view": "robot"' in capsys.readouterr().out
    picture = imread(str(out))
    assert picture.ndim == 3 and picture.shape[1] > picture.shape[0]

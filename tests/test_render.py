"""Offscreen pictures of the evolution path (EGL; works without a GPU)."""
import numpy as np
from matplotlib.image import imread

from herd_robosuite.models.space import load_space
from herd_robosuite.evolution.render import _render_alphas, render_confinement, render_strip


def test_frames_show_the_robot_changing():
    dim = load_space("jaco").dim
    hand, robot = _render_alphas("jaco", [np.zeros(dim), np.ones(dim)], groups=(1,), width=96, height=96,
                                 camera="frontview", env_name="Lift")
    changed = np.any(np.abs(hand.astype(int) - robot.astype(int)) > 30, axis=2).mean()
    assert changed > 0.005  # the forearm and hand disappear, the gripper appears


def test_strip_and_confinement_pictures(tmp_path):
    strip = imread(render_strip("jaco", str(tmp_path / "strip.png"), alphas=(0.0, 1.0), width=64, height=64))
    box = imread(render_confinement("sawyer", str(tmp_path / "box.png"), progress=(0.1, 0.3), width=64, height=64))
    assert strip.ndim == 3 and box.ndim == 3 and strip.shape[1] > strip.shape[0]

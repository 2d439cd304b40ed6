"""alpha = 0 is Adroit's hand and alpha = 1 is robosuite's stock gripper (kinematics, joint dynamics)."""
import pytest

from herd_robosuite.evolution.checks import alpha0_fingertip_error, alpha1_gripper_match


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_alpha0_is_adroit(target):
    assert alpha0_fingertip_error(target, configurations=50) <= 1e-3


@pytest.mark.parametrize("target", ["sawyer", "jaco"])
def test_alpha1_is_stock_gripper(target):
    result = alpha1_gripper_match(target, stroke_samples=50)
    assert result["fingertip_max_err"] <= 2e-3
    assert result["joint_ranges_equal"]
    assert result["joint_dynamics_unequal"] == []

"""Parameter spaces: Table 1/2 names and order, validation at the boundary."""
import json
import subprocess
import sys

import numpy as np
import pytest

from herd_robosuite.models.space import load_space

SAWYER_HEAD = ["th_proximal_length", "th_middle_length", "th_distal_length", "ff_proximal_length"]


def test_sawyer_space_matches_table1():
    space = load_space("sawyer")
    assert space.dim == 40
    assert space.names[:4] == SAWYER_HEAD
    assert space.names[24:26] == ["th_slide_joint", "ff_slide_joint"]
    assert space.names[26:31] == ["th_shape", "ff_shape", "mf_shape", "rf_shape", "lf_shape"]
    assert space.names[-4:] == ["palm_shape", "wrist_joints", "arm_length", "elbow_joint_range"]


def test_jaco_space_matches_table2():
    space = load_space("jaco")
    assert space.dim == 42
    assert space.names[24:28] == ["rf_joint_3_range", "rf_joint_2_range", "rf_joint_1_range", "rf_joint_0_range"]
    assert space.names[28] == "th_shape" and space.names[38] == "palm_shape"
    assert space.names[-1] == "elbow_joint_range"


@pytest.mark.parametrize("bad, message", [
    (np.zeros(39), "must have 40 values"),
    (np.r_[np.zeros(39), np.nan], "elbow_joint_range"),
    (np.r_[1.5, np.zeros(39)], "th_proximal_length"),
    (np.r_[np.zeros(10), -0.1, np.zeros(29)], "rf_middle_length"),
])
def test_validation_names_the_parameter(bad, message):
    with pytest.raises(ValueError, match=message):
        load_space("sawyer").validate(bad)


def test_unknown_target():
    with pytest.raises(ValueError, match="unknown target"):
        load_space("panda")


def test_cli_space_json():
    out = subprocess.run([sys.executable, "-m", "herd_robosuite.cli", "space", "jaco", "--json"],
                         capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["target"] == "jaco" and data["dim"] == 42 and data["names"] == load_space("jaco").names


def test_parameter_groups_cover_every_parameter_once_and_parse_alpha_reads_them():
    from herd_robosuite.models.space import PARAMETER_GROUPS, load_space

    for target in ("sawyer", "jaco"):
        space = load_space(target)
        groups = space.parameter_groups()
        assert list(groups) == [g for g in PARAMETER_GROUPS if g in groups]
        assert sorted(i for idx in groups.values() for i in idx) == list(range(space.dim))
        alpha = space.parse_alpha("elbow=0.05,arm_length=0.1")
        assert alpha[space.index("elbow_joint_range")] == 0.05 and alpha[space.index("arm_length")] == 0.1
        assert np.count_nonzero(alpha) == 2
        np.testing.assert_array_equal(space.parse_alpha("0.2"), np.full(space.dim, 0.2))
        assert space.parse_alpha("th_shape=1")[space.index("th_shape")] == 1.0
    assert load_space("sawyer").parameter_groups()["synchronised_joints"] == [24, 25]
    assert "synchronised_joints" not in load_space("jaco").parameter_groups()  # they grow with finger ranges there
    space = load_space("sawyer")
    for bad, message in (("elbows=0.1", "neither a parameter"), ("0.1,elbow=0.2", "mixes"), ("elbow=x", "not a number"),
                         ("1,2", "has 2 values"), ("elbow=1.5", r"outside \[0, 1\]"), ("", "empty")):
        with pytest.raises(ValueError, match=message):
            space.parse_alpha(bad)


def test_idle_parts_of_a_space():
    from herd_robosuite.models.space import load_space

    sawyer, jaco = load_space("sawyer"), load_space("jaco")
    assert sawyer.idle(0.0) == {"arm": True, "grip": True} and sawyer.idle(0.5) == {"arm": False, "grip": False}
    assert sawyer.idle(sawyer.parse_alpha("elbow=0.01")) == {"arm": False, "grip": True}
    assert sawyer.idle(sawyer.parse_alpha("th_slide_joint=0.01")) == {"arm": True, "grip": False}
    assert jaco.idle(jaco.parse_alpha("ff_joint_0_range=0.01"))["grip"] is False  # its fingers' ranges open them
    assert jaco.idle(jaco.parse_alpha("ff_joint_1_range=0.01"))["grip"] is True

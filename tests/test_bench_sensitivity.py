"""The sensitivity table's robots: which parameters a cell moves, from which base."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from herd_robosuite.models.space import load_space

_SPEC = importlib.util.spec_from_file_location(
    "bench_sensitivity", Path(__file__).resolve().parents[1] / "benchmarks" / "bench_sensitivity.py")
bench_sensitivity = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench_sensitivity)


@pytest.mark.parametrize("base", [0.0, 0.6])
def test_a_cell_moves_its_group_and_leaves_the_rest_at_the_base(base):
    space = load_space("sawyer")
    group = space.parameter_groups()["elbow"]
    alpha = np.array(bench_sensitivity.cell_alpha("sawyer", "elbow", 0.66, base))
    assert np.allclose(alpha[group], 0.66)
    assert np.allclose(np.delete(alpha, group), base)
    assert np.allclose(bench_sensitivity.cell_alpha("sawyer", "uniform", 0.66, base), 0.66)
    assert np.allclose(bench_sensitivity.cell_alpha("sawyer", "base", 0.66, base), base)


def test_the_zero_base_cell_is_what_herd_evaluate_parses_from_the_group_name():
    space = load_space("sawyer")
    assert np.array_equal(bench_sensitivity.cell_alpha("sawyer", "wrist", 0.05), space.parse_alpha("wrist=0.05"))

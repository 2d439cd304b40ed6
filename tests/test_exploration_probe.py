"""benchmarks/exploration_probe.py reads the policy a run's checkpoint holds, current or kept."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch

from herd_robosuite.learning.evolve import POLICY
from herd_robosuite.learning.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
_SPEC = importlib.util.spec_from_file_location("exploration_probe", ROOT / "benchmarks" / "exploration_probe.py")
exploration_probe = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(exploration_probe)
RUN = ROOT / "benchmarks" / "results" / "evolution_runs" / "sawyer-linear-default-l2-on-alpha-held-r0.03-restore3-fade-cap2400k-seed0"


committed_run = pytest.mark.skipif(not (RUN / "evolution.safetensors").exists(),
                                   reason="the committed run folder is not in this checkout")


@committed_run
def test_the_checkpoints_current_policy_is_the_runs_policy_and_the_kept_one_another():
    current, alpha, target, scene = exploration_probe.checkpoint_policy(RUN, kept=False)
    saved = load_policy(RUN / POLICY)
    assert target == "sawyer" and alpha.shape == (40,)
    for name, value in saved.state_dict().items():
        assert torch.equal(current.state_dict()[name], value), name
    kept, alpha_kept, _, _ = exploration_probe.checkpoint_policy(RUN, kept=True)  # the run stands mid-round
    assert np.array_equal(alpha, alpha_kept)
    assert any(not torch.equal(kept.state_dict()[n], v) for n, v in current.state_dict().items())


@committed_run
def test_a_checkpoint_without_a_kept_policy_says_so(tmp_path):
    from herd_robosuite.learning.serialization import read_tensors, write_tensors

    tensors, meta = read_tensors(RUN / "evolution.safetensors", kind="evolution-checkpoint")
    write_tensors(tmp_path / "evolution.safetensors", {k: v for k, v in tensors.items() if not k.startswith("kept.")}, meta)
    with pytest.raises(SystemExit, match="keeps no policy"):
        exploration_probe.checkpoint_policy(tmp_path, kept=True)

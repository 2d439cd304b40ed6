"""The training loop: logs, atomic checkpoints, exact resume after a crash, and a
short run on a real control task whose return must improve."""
import math

import numpy as np
import pytest
import torch

from herd_robosuite.learning import train as train_module
from herd_robosuite.learning.envs import GymEnvFactory
from herd_robosuite.learning.logging_utils import read_csv
from herd_robosuite.learning.policies import load_policy
from herd_robosuite.learning.serialization import read_tensors
from herd_robosuite.learning.train import TrainConfig, Trainer, train

from learning_envs import PointFactory

DEMO = list(np.linspace(-1.0, 1.0, 11))


def _config(run_dir, **overrides):
    settings = dict(env_factory=PointFactory(time_limit=20), run_dir=str(run_dir), n_iterations=5,
                    episodes_per_iteration=6, horizon=20, step_size=0.05, backend="serial", seed=3,
                    demonstration=DEMO, curriculum=dict(step=1, initial_offset=1, window=1),
                    progress=False, plot_every=2)
    settings.update(overrides)
    return TrainConfig(**settings)


class _Crash(Exception):
    pass


def test_resume_after_a_crash_continues_exactly(tmp_path, monkeypatch):
    straight = train(_config(tmp_path / "straight"))
    assert straight.iterations == 5

    # Crash during the 4th iteration's checkpoint: its CSV row is written, its checkpoint is not.
    real_save = Trainer.save_checkpoint
    calls = {"n": 0}

    def crashing_save(self):
        calls["n"] += 1
        if calls["n"] == 4:
            raise _Crash("killed")
        real_save(self)

    monkeypatch.setattr(Trainer, "save_checkpoint", crashing_save)
    with pytest.raises(_Crash):
        train(_config(tmp_path / "crashed"))
    monkeypatch.setattr(Trainer, "save_checkpoint", real_save)
    rows = read_csv(tmp_path / "crashed" / "progress.csv")
    assert len(rows) == 4  # the 4th iteration's row exists, its checkpoint does not
    _, meta = read_tensors(tmp_path / "crashed" / "checkpoint.safetensors", kind="checkpoint")
    assert meta["iteration"] == 3  # at most one iteration lost

    with pytest.raises(FileExistsError, match="resume=True"):
        train(_config(tmp_path / "crashed"))
    resumed = train(_config(tmp_path / "crashed", resume=True))
    assert resumed.iterations == 5
    a, b = load_policy(straight.policy_path), load_policy(resumed.policy_path)
    for (name, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items()):
        assert torch.equal(x, y), name  # the resumed run is the uninterrupted run
    straight_rows = read_csv(straight.log_path)
    resumed_rows = read_csv(resumed.log_path)
    assert [r["iteration"] for r in resumed_rows] == ["0", "1", "2", "3", "4"]
    for key in ("return_mean", "success_rate", "curriculum_index", "kl"):
        assert [r[key] for r in resumed_rows] == [r[key] for r in straight_rows], key
    _, final = read_tensors(resumed.checkpoint_path, kind="checkpoint")
    assert final["iteration"] == 5 and len(final["curriculum"]["history"]) == 5
    assert (tmp_path / "crashed" / "learning_curve.png").stat().st_size > 1000
    assert list((tmp_path / "crashed" / "tensorboard").glob("events.out.tfevents.*"))

    # a changed setting is refused rather than silently mixed into the old run
    with pytest.raises(ValueError, match="horizon"):
        train(_config(tmp_path / "crashed", resume=True, horizon=30, n_iterations=6))


def test_a_run_that_stopped_on_success_stays_stopped_when_resumed(tmp_path):
    """``stop_success`` ends a run early; resuming it with the same target trains
    nothing more, resuming it without one carries on to ``n_iterations``."""
    settings = dict(demonstration=None, curriculum=None, stop_success=0.0, tensorboard=False)
    first = train(_config(tmp_path / "run", **settings))
    assert first.iterations == 1  # every rate is >= 0: the first iteration meets the target
    again = train(_config(tmp_path / "run", resume=True, **settings))
    assert again.iterations == 1 and len(read_csv(again.log_path)) == 1
    settings["stop_success"] = None
    onward = train(_config(tmp_path / "run", resume=True, **settings))
    assert onward.iterations == 5 and len(read_csv(onward.log_path)) == 5


def test_curriculum_needs_success_and_demonstration(tmp_path):
    with pytest.raises(ValueError, match="demonstration"):
        Trainer(_config(tmp_path / "a", demonstration=None))
    with pytest.raises(TypeError, match="reset_to_state"):
        train(_config(tmp_path / "b", env_factory=GymEnvFactory("InvertedPendulum-v5"), demonstration=[0.0, 1.0]))


def test_a_few_iterations_improve_the_return(tmp_path):
    """InvertedPendulum-v5, seed 0, 2 workers: 5 NPG iterations of >= 1000 steps.
    The first batch (near-random policy) returns ~7; by the fifth it is several times higher."""
    result = train(TrainConfig(GymEnvFactory("InvertedPendulum-v5"), str(tmp_path / "ip"), n_iterations=5,
                               episodes_per_iteration=4, min_steps_per_iteration=1000, horizon=1000,
                               step_size=0.05, n_workers=2, seed=0, progress=False, tensorboard=False))
    rows = read_csv(result.log_path)
    returns = [float(r["return_mean"]) for r in rows]
    assert returns[-1] > 3 * returns[0], returns
    assert all(float(r["kl"]) < 0.1 for r in rows) and math.isnan(float(rows[0]["success_rate"]))


def test_resume_after_sigkill(tmp_path):
    """A training process killed with SIGKILL mid-run resumes from its last checkpoint
    (at most the iteration in progress is lost) and ends where an unkilled run ends."""
    import os
    import signal
    import subprocess
    import sys
    import textwrap
    import time
    from pathlib import Path

    run_dir = tmp_path / "killed"
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import numpy as np
        from learning_envs import PointFactory
        from herd_robosuite.learning.train import TrainConfig, train
        if __name__ == "__main__":
            train(TrainConfig(PointFactory(step_sleep=0.002, time_limit=10), {str(run_dir)!r}, n_iterations=1000,
                              episodes_per_iteration=4, horizon=10, step_size=0.05, backend="serial", seed=3,
                              progress=False, plot_every=0, tensorboard=False))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE)
    checkpoint = run_dir / "checkpoint.safetensors"
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if checkpoint.exists():
            done = read_tensors(checkpoint, kind="checkpoint")[1]["iteration"]
            if done >= 2:
                break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    saved = read_tensors(checkpoint, kind="checkpoint")[1]["iteration"]
    assert saved >= done >= 2
    total = saved + 2
    settings = dict(env_factory=PointFactory(step_sleep=0.002, time_limit=10), n_iterations=total,
                    episodes_per_iteration=4, horizon=10, step_size=0.05, backend="serial", seed=3,
                    progress=False, plot_every=0, tensorboard=False)
    resumed = train(TrainConfig(run_dir=str(run_dir), resume=True, **settings))
    straight = train(TrainConfig(run_dir=str(tmp_path / "straight"), **settings))
    assert [int(r["iteration"]) for r in read_csv(resumed.log_path)] == list(range(total))
    a, b = load_policy(resumed.policy_path).state_dict(), load_policy(straight.policy_path).state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)

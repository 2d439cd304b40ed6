"""A hand that comes from the side: the side-grasp fixture's fit with the robots' mount and a free one, and its placement.

    python benchmarks/bench_side_approach.py

``make_demo(..., approach="side")`` writes the side grasp of ``008_pudding_box``
(the palm-down grasp turned on its side, forearm horizontal; ``herd_robosuite.demos.dexycb.synthetic``)
into a temporary folder. ``herd retarget`` fits it twice: with the forearm mount held as
the robots hold theirs (the default in a table frame) and with ``--fit-mount``. The free
fit's states are then placed by ``HerdDexYCB`` on each target at alpha = 0, 0.5 and 1:
table level, the mount in the demonstration's orientation, and the palm at the demonstrated
pose after ``reset_to_state`` at the first and last frames (or the error the arm gives).

Writes ``benchmarks/results/side_approach.json``.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
RESULTS = Path(__file__).resolve().parent / "results"
ALPHAS = (0.0, 0.5, 1.0)


def retarget(folder: str, out: Path, fit_mount: bool) -> dict:
    command = [sys.executable, "-m", "herd_robosuite.cli", "retarget", folder, "--out", str(out), "--no-progress", "--json"]
    run = subprocess.run(command + (["--fit-mount"] if fit_mount else []), capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"herd retarget {folder} failed: {run.stderr[-2000:]}")
    return json.loads(run.stdout)


def placement(folder: str, states, target: str, alpha: float) -> dict:
    """Where HerdDexYCB puts the robot for the first and last frames, against the demonstrated palm."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.tasks import demo_states
    from herd_robosuite.tasks.dexycb_env import tilt_of

    env = make_env("HerdDexYCB", target, alpha, scene=folder, states=states)
    try:
        row = {"target": target, "alpha": alpha, "table_tilt_deg": float(np.rad2deg(tilt_of(env.table_to_world)))}
        errors_mm, errors_deg = [], []
        for frame in (0, states.num_frames - 1):
            env.reset_to_state(frame)
            pos, quat = env._palm_pose()
            palm = env.mount0_to_world @ demo_states.palm_in_mount(target, env.demo_state(frame).hand_qpos, end=0)
            errors_mm.append(1000 * float(np.linalg.norm(pos - palm[:3, 3])))
            turn = Rotation.from_matrix(palm[:3, :3]).inv() * Rotation.from_quat(np.roll(quat, -1))
            errors_deg.append(float(np.rad2deg(turn.magnitude())))
        row.update(accepted=True, palm_err_mm=round(max(errors_mm), 4), palm_err_deg=round(max(errors_deg), 4))
    except ValueError as err:
        row.update(accepted=False, error=str(err))
    finally:
        env.close()
    return row


def main() -> int:
    from herd_robosuite.demos.dexycb.synthetic import make_demo
    from herd_robosuite.learning.serialization import write_json
    from herd_robosuite.demos.state_trajectory import load_state_trajectory

    with tempfile.TemporaryDirectory() as tmp:
        info = make_demo(tmp, "008_pudding_box", seed=0, approach="side", min_lift=None)
        fits = {}
        for label, free in (("robot_mount", False), ("free_mount", True)):
            fits[label] = retarget(info["sequence_dir"], Path(tmp) / f"{label}.npz", free)
            print(json.dumps({label: fits[label]}), flush=True)
        states = load_state_trajectory(Path(tmp) / "free_mount.npz")
        rows = []
        for target in ("sawyer", "jaco"):
            for alpha in ALPHAS:
                rows.append(placement(info["sequence_dir"], states, target, alpha))
                print(json.dumps(rows[-1]), flush=True)
    keep = ("ik_keypoint_fit_mm", "ik_keypoint_err_mm", "ik_penetration_max_cm3", "quality", "quality_problems")
    write_json(RESULTS / "side_approach.json", {
        "command": "python benchmarks/bench_side_approach.py",
        "fixture": {k: info[k] for k in ("scene", "frames", "object_lift_m", "object_turn_deg")},
        "fit": {label: {k: fit[k] for k in keep if k in fit} for label, fit in fits.items()},
        "placement_free_mount": rows,
    })
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python
"""Build the shipped synthetic DexYCB-format demonstrations, then retarget them.

    .venv/bin/python scripts/make_synthetic_demos.py            # all embedded objects, seed 0
    .venv/bin/python scripts/make_synthetic_demos.py --no-retarget

Writes ``tasks/data/demos/<ycb_class>_synthetic/`` (see that folder's README and
``herd_robosuite.demos.dexycb.synthetic``): the sequence in DexYCB's layout, the true
states (``true_states.npz``) and, unless ``--no-retarget``, the IK result
(``retargeted_states.npz``, the forearm mount fixed in the robots' orientation,
``retarget.ROBOT_MOUNT_QUAT``). Deterministic for a given seed.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "tasks" / "data" / "demos"), help="root folder of the scenes")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first object (then +1 per object)")
    parser.add_argument("--objects", nargs="*", help="YCB classes (default: every embedded one)")
    parser.add_argument("--no-retarget", action="store_true")
    parser.add_argument("--figure-dir", help="also save a Figure-4-like PNG per scene here")
    args = parser.parse_args(argv)

    import herd_robosuite  # noqa: F401
    from herd_robosuite.demos.dexycb.loader import load_sequence
    from herd_robosuite.demos.dexycb.synthetic import make_demo, scene_name
    from herd_robosuite.demos.retarget import ROBOT_MOUNT_QUAT, RetargetConfig, load_object_mesh, retarget_sequence
    from herd_robosuite.demos.state_trajectory import load_state_trajectory
    from herd_robosuite.tasks.objects.ycb import EMBEDDED_YCB
    from herd_robosuite.tasks.scenes import RETARGETED_STATES

    root = Path(args.out)
    classes = args.objects or sorted(EMBEDDED_YCB)
    summary = []
    for i, ycb_class in enumerate(sorted(EMBEDDED_YCB)):
        if ycb_class not in classes:
            continue
        folder = root / scene_name(ycb_class)
        if folder.exists():
            shutil.rmtree(folder)  # regenerate from scratch: no stale frames
        info = make_demo(root, ycb_class, seed=args.seed + i)
        if not args.no_retarget:
            seq = load_sequence(info["sequence_dir"])
            mesh, _ = load_object_mesh(seq.mesh_path)
            # the mount held as the herd robots hold it, so HerdDexYCB can put the demo on the robot
            traj = retarget_sequence(seq, mesh, RetargetConfig(mount_quat_wxyz=ROBOT_MOUNT_QUAT), progress=True)
            traj.save(Path(info["sequence_dir"]) / RETARGETED_STATES)
            truth = load_state_trajectory(Path(info["sequence_dir"]) / "true_states.npz")
            e = traj.extras
            info.update(
                ik_keypoint_err_mm=round(1000 * float(np.linalg.norm(traj.keypoints - truth.keypoints, axis=2).mean()), 3),
                ik_keypoint_fit_mm=round(1000 * float(e["keypoint_err_m"].mean()), 3),
                ik_penetration_cm3=round(1e6 * float(e["penetration_m3"].mean()), 4),
                ik_s_per_frame=round(float(np.median(e["seconds"])), 4),
            )
            if args.figure_dir:
                from herd_robosuite.demos.retarget_figure import render_figure

                info["figure"] = str(render_figure(traj, mesh, Path(args.figure_dir) / f"{scene_name(ycb_class)}.png"))
        print(json.dumps(info), flush=True)
        summary.append(info)
    return 0


if __name__ == "__main__":
    sys.exit(main())

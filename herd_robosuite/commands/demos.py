"""``herd scenes`` and ``herd retarget``: DexYCB scenes and human-to-hand retargeting."""
from __future__ import annotations

import sys
from pathlib import Path


def register(subparsers) -> None:
    scenes = subparsers.add_parser("scenes", help="list the demonstrations shipped with the package (object, recording, retargeted states)")
    scenes.add_argument("--json", action="store_true", help="one JSON line")
    scenes.set_defaults(func=_scenes)

    rt = subparsers.add_parser("retarget", help="fit the Adroit hand to a DexYCB recording's hand (IK), giving the states a task starts from")
    rt.add_argument("sequence", help="embedded scene name (see `herd scenes`) or a DexYCB sequence folder")
    rt.add_argument("--out", help="state trajectory .npz (default: <sequence>/retargeted_states.npz)")
    rt.add_argument("--figure", help="also save a Figure-4-like PNG here (needs MUJOCO_GL=egl without a display)")
    rt.add_argument("--frames", help="START:STOP slice of frames (default: all)")
    rt.add_argument("--fps", type=float, help="frame rate of the sequence (default: the loader's)")
    rt.add_argument("--frame", choices=("auto", "table", "world"), default="auto", help="frame of the output states")
    rt.add_argument("--fit-mount", action="store_true",
                    help="orient the forearm mount by the palm fits instead of as the herd robots hold it "
                         "(a hand that comes from the side; HerdDexYCB levels its table and turns the arm's start)")
    rt.add_argument("--calibrate-bones", action="store_true",
                    help="give the recorded hand the Adroit hand's bone lengths before the fit (hands of other "
                         "proportions: the fit follows the human's joint angles instead of its fingertips)")
    rt.add_argument("--no-progress", action="store_true", help="no progress bar")
    rt.add_argument("--json", action="store_true", help="one JSON line")
    rt.set_defaults(func=_retarget)

    from herd_robosuite.commands.bench import add_bench_target

    def configure(p):
        p.add_argument("--quick", action="store_true", help="fewer steps in the throughput comparison")
        p.add_argument("--rerun-ik", action="store_true", help="re-solve the IK of every shipped demo (minutes)")

    add_bench_target("tasks", "retargeting fit and speed, the demo replayed on the hand, HerdDexYCB steps/s against Lift", _bench_tasks, configure)


def _bench_tasks(args) -> int:
    from herd_robosuite.bench.tasks import run
    from herd_robosuite.cli import emit

    emit(run(quick=args.quick, rerun_ik=args.rerun_ik), args.json)
    return 0


def _scenes(args) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.learning.expert import shipped_expert
    from herd_robosuite.models.space import TARGETS
    from herd_robosuite.tasks.scenes import list_scenes

    scenes = []
    for s in list_scenes():
        experts = {target: shipped_expert(s.name, target) for target in TARGETS}
        scenes.append(dict(s.describe(), expert=None if experts["sawyer"] is None else str(experts["sawyer"]),
                           experts={t: None if e is None else str(e) for t, e in experts.items()}))
    if args.json:
        emit({"scenes": scenes}, True)
    else:
        for s in scenes:
            print(f"{s['name']}: {s['ycb_class']}, sequence {s['sequence_dir']}, states {s['states'] or '(not retargeted)'}")
    return 0


def _parse_frames(text: str | None) -> slice | None:
    if not text:
        return None
    try:
        start, stop = (int(v) if v else None for v in text.split(":"))
    except ValueError as err:
        raise ValueError(f"--frames must be START:STOP (integers), got {text!r}") from err
    return slice(start, stop)


def _retarget(args) -> int:
    import numpy as np

    from herd_robosuite.cli import emit
    from herd_robosuite.demos.dexycb.loader import DEFAULT_FPS
    from herd_robosuite.demos.retarget import ROBOT_MOUNT_QUAT, RetargetConfig, load_object_mesh, retarget_sequence
    from herd_robosuite.demos.state_trajectory import load_state_trajectory
    from herd_robosuite.tasks.scenes import get_scene

    scene = get_scene(args.sequence)
    seq = scene.load_sequence(fps=args.fps or DEFAULT_FPS)
    frames = _parse_frames(args.frames)
    if seq.mesh_path is None:
        raise ValueError(f"{scene.sequence_dir}: no object mesh")
    mesh, _ = load_object_mesh(seq.mesh_path)
    in_table = args.frame == "table" or (args.frame == "auto" and seq.apriltag_to_world is not None)
    mount = ROBOT_MOUNT_QUAT if in_table and not args.fit_mount else None  # the robots' mount, upright in a table frame
    config = RetargetConfig(frame=args.frame, mount_quat_wxyz=mount, calibrate_bones=args.calibrate_bones)
    traj = retarget_sequence(seq, mesh, config, progress=not args.no_progress, frames=frames)
    out = Path(args.out) if args.out else scene.states_path
    traj.save(out)
    e = traj.extras
    quality = traj.fit_quality()
    result = {
        "sequence": str(scene.sequence_dir),
        "states": str(out),
        "frames": traj.num_frames,
        "mano_side": seq.mano_side,
        "mirrored": bool(traj.extras["mirrored"]),
        "ik_keypoint_fit_mm": quality["keypoint_fit_mm"],
        "ik_penetration_cm3": round(1e6 * float(np.mean(e["penetration_m3"])), 4),
        "ik_penetration_max_cm3": quality["penetration_max_cm3"],
        "ik_s_per_frame": round(float(np.median(e["seconds"])), 4),
    }
    if args.calibrate_bones:
        factors = e["bone_factors"][1:]
        result["bone_factors"] = {"min": round(float(factors.min()), 3), "max": round(float(factors.max()), 3)}
    result["quality"] = quality["quality"]
    if quality["problems"]:
        result["quality_problems"] = quality["problems"]
        print(f"herd: warning: {out}: a poor fit ({'; '.join(quality['problems'])}); HerdDexYCB refuses these "
              "states unless given accept_poor_fit=True", file=sys.stderr)
    if scene.true_states_path is not None:
        truth = load_state_trajectory(scene.true_states_path)
        sel = frames or slice(None)
        true_kp = truth.keypoints[sel]
        if truth.frame == traj.frame and len(true_kp) == traj.num_frames:
            err = np.linalg.norm(traj.keypoints - true_kp, axis=2)
            result["ik_keypoint_err_mm"] = round(1000 * float(err.mean()), 3)  # against the known true hand
    if args.figure:
        from herd_robosuite.demos.retarget_figure import render_figure

        if result["mirrored"]:
            from herd_robosuite.demos.dexycb.mirror import mirror_mesh

            mesh = mirror_mesh(mesh)  # the scene the states live in
        result["figure"] = str(render_figure(traj, mesh, args.figure))
    emit(result, args.json)
    return 0

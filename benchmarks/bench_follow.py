"""Following, measured against what the arm can physically do: every recording x robot x shield.

    python benchmarks/bench_follow.py [--policy arm5=PATH --policy kinova=PATH] [--robots arm5 kinova] [--label shipped] [--paths 10]

Recordings: the Vicon upper-limb wrist (``Daphnee:WRIST``), the gait recording's right
foot (``RFT1``) and pelvis (``PV1``) markers, each mapped into the robot's follow box as
``herd reach follow`` maps it, and held-out synthetic human-like motion
(``tasks.reach.goals.sample_motion``, seeds 30 000 000 + i, never a training or
validation seed). For each, ``follow`` runs the policy with the obstacle shield and
without, and the physical reference beside it (``tasks.reach.reference``): mean and
max error of both, their ratio, the goal (1.5x the reference + 0.5 cm, no
penetration), the minimum clearance and whether the obstacle was penetrated.
The recordings are read from ``../shared/data/mocap`` (``HERD_SHARED_DIR``).

Writes ``benchmarks/results/follow/<label>.json`` and ``.md``.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "follow"
RECORDINGS = (("vicon wrist", "vicon_upper_limb_box.c3d", "Daphnee:WRIST"),
              ("gait foot", "c3d_org_sample01_gait.c3d", "RFT1"),
              ("gait pelvis", "c3d_org_sample01_gait.c3d", "PV1"))
HELD_OUT_SEED = 30_000_000
MOTION_STEPS = 200


def shared_mocap() -> Path:
    return Path(os.environ.get("HERD_SHARED_DIR", REPO.parent / "shared")) / "data" / "mocap"


def paths_for(policy, n_paths: int) -> dict[str, list[np.ndarray]]:
    from herd_robosuite.reach import mocap
    from herd_robosuite.tasks.reach import goals

    arm = policy.make_env().arm
    out = {}
    for name, file, marker in RECORDINGS:
        traj = mocap.hand_trajectory(shared_mocap() / file, marker, 1 / arm.control_dt, arm.workspace.follow_centre,
                                     arm.workspace.follow_half_extent)
        out[name] = [traj["mapped"]]
    out["held-out motion"] = [goals.sample_motion(np.random.default_rng(HELD_OUT_SEED + i), arm.workspace,
                                                  MOTION_STEPS, arm.control_dt) for i in range(n_paths)]
    return out


def _mean(figures: list[dict], key: str) -> float:
    """The mean over paths of one figure (cm, 2 decimals)."""
    return round(float(np.mean([f[key] for f in figures])), 2)


def row(policy, paths: list[np.ndarray], shield) -> dict:
    from herd_robosuite.reach.evaluation import follow

    runs = [follow(policy, p, shield=shield)["figures"] for p in paths]
    policy_runs, reference_runs = runs, [r["reference"] for r in runs]
    out = {"paths": len(runs),
           "policy_mean_cm": _mean(policy_runs, "mean_tracking_error_cm"),
           "policy_max_cm": _mean(policy_runs, "max_tracking_error_cm"),
           "reference_mean_cm": _mean(reference_runs, "mean_tracking_error_cm"),
           "reference_max_cm": _mean(reference_runs, "max_tracking_error_cm"),
           "min_clearance_cm": round(float(min(r["min_clearance_cm"] for r in runs)), 2),
           "penetrated": int(sum(r["obstacle_penetrated"] for r in runs))}
    out["ratio"] = round(out["policy_mean_cm"] / max(out["reference_mean_cm"], 1e-9), 2)
    out["goal_cm"] = round(1.5 * out["reference_mean_cm"] + 0.5, 2)
    out["goal_met"] = bool(out["policy_mean_cm"] <= out["goal_cm"] and out["penetrated"] == 0)
    return out


def markdown(data: dict) -> str:
    lines = [f"Following ({data['label']}): mean error over the path (cm), the policy against the physical reference "
             f"(straight at the target, joint-speed limited, obstacle ignored) on the same path. Goal: policy <= 1.5 x "
             f"reference + 0.5 cm, no penetration. `{data['command']}`", "",
             "| recording | robot | shield | policy mean / max | reference mean / max | ratio | goal | met | "
             "min clearance | penetrated |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["rows"]:
        lines.append(f"| {r['recording']} ({r['paths']}) | {r['robot']} | {'on' if r['shield'] else 'off'} | "
                     f"{r['policy_mean_cm']} / {r['policy_max_cm']} | {r['reference_mean_cm']} / {r['reference_max_cm']} | "
                     f"{r['ratio']} | {r['goal_cm']} | {'yes' if r['goal_met'] else 'no'} | {r['min_clearance_cm']} | "
                     f"{r['penetrated']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    from herd_robosuite.commands.reach import shipped_policy
    from herd_robosuite.learning.serialization import write_json
    from herd_robosuite.reach.policy_io import ReachPolicy
    from herd_robosuite.reach.shield import ShieldConfig

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", action="append", default=[], metavar="ROBOT=PATH",
                        help="policy per robot (default: the shipped following policies, what `herd reach follow` runs)")
    parser.add_argument("--label", default="shipped", help="names the result files")
    parser.add_argument("--paths", type=int, default=10, help="held-out synthetic motion paths")
    parser.add_argument("--robots", nargs="*", choices=("arm5", "kinova"), default=("arm5", "kinova"))
    args = parser.parse_args(argv)
    policies = {robot: str(shipped_policy(robot, task="motion")) for robot in ("arm5", "kinova")}
    for item in args.policy:
        robot, _, path = item.partition("=")
        if robot not in policies or not path:
            parser.error(f"--policy takes ROBOT=PATH with ROBOT one of {sorted(policies)}, got {item!r}")
        policies[robot] = path
    command = "python benchmarks/bench_follow.py " + " ".join(sys.argv[1:] if argv is None else argv)
    data = {"label": args.label, "command": command.strip(), "policies": {}, "rows": []}
    for robot in args.robots:
        path = policies[robot]
        policy = ReachPolicy(path)
        data["policies"][robot] = str(Path(path).resolve().relative_to(REPO)) if Path(path).resolve().is_relative_to(REPO) else path
        for recording, paths in paths_for(policy, args.paths).items():
            for shield in (ShieldConfig(), None):
                r = dict(recording=recording, robot=robot, shield=shield is not None, **row(policy, paths, shield))
                data["rows"].append(r)
                print(r, flush=True)
                RESULTS.mkdir(parents=True, exist_ok=True)
                write_json(RESULTS / f"{args.label}.json", data)
                (RESULTS / f"{args.label}.md").write_text(markdown(data))
    print(markdown(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())

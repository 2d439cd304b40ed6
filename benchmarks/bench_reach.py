"""Measure the reach figures of the issue and write the committed table.

    .venv/bin/python benchmarks/bench_reach.py            # all figures
    .venv/bin/python benchmarks/bench_reach.py --quick    # fewer goals, no robosuite timing

Figures:
* Table I equivalent: mean final target error over 100 random goals (goals
  inside the obstacle included) and mean minimum clearance, per PPO seed and
  the mean of the 3 seeds, for the shipped policies of both robots, with the
  training budget, steps/s (random actions vs training, same run) and wall time
  read from each policy's metadata;
* following the Vicon wrist marker: mean/max tracking error, minimum clearance,
  with the obstacle shield (as ``herd reach follow`` runs) and without, beside
  the same figures on 30 validation arcs;
* environment throughput: ReachEnv (plain MuJoCo) vs robosuite's HerdReachKinova.

Writes ``benchmarks/results/reach_table.md`` and ``reach_results.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def shared_mocap() -> Path:
    base = Path(os.environ.get("HERD_SHARED_DIR", REPO.parent / "shared"))
    return base / "data" / "mocap"


def env_throughput(robot: str, steps: int = 3000) -> float:
    from herd_robosuite.tasks.reach.env import ReachEnv

    env = ReachEnv(robot=robot)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, _, truncated, _ = env.step(rng.uniform(-1, 1, env.model.nu))
        if truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def robosuite_throughput(steps: int = 300) -> float:
    import robosuite

    env = robosuite.make("HerdReachKinova", robots="Kinova3")
    env.reset()
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for i in range(steps):
        _, _, done, _ = env.step(rng.uniform(-1, 1, 7))
        if done:
            env.reset()
    return steps / (time.perf_counter() - start)


def budget(policy_file: Path) -> tuple[int, float]:
    """Env steps and wall time behind a policy, over every stage it was continued from."""
    from herd_robosuite.reach.training import lineage_of

    stages = lineage_of(policy_file)
    return (sum(int(s["steps"] or 0) for s in stages), sum(float(s["run_wall_time_s"] or 0) for s in stages))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args(argv)

    import herd_robosuite  # noqa: F401
    from herd_robosuite.reach import mocap
    from herd_robosuite.commands.reach import shipped_policy
    from herd_robosuite.reach.evaluation import evaluate, evaluate_tracking, follow
    from herd_robosuite.reach.policy_io import ReachPolicy
    from herd_robosuite.reach.selection import VALIDATION_SEED
    from herd_robosuite.reach.shield import ShieldConfig

    goals = 20 if args.quick else 100
    results = {"table_i": {}, "following": {}, "throughput": {}}
    for robot in ("arm5", "kinova"):
        rows = []
        for seed in args.seeds:
            try:
                policy = ReachPolicy(shipped_policy(robot, seed))
            except FileNotFoundError as err:
                print(f"skip {robot} seed {seed}: {err}", file=sys.stderr)
                continue
            figures = evaluate(policy, n_goals=goals)
            figures["training"] = policy.meta.get("training", {})
            figures["steps"] = policy.meta.get("steps")
            figures["steps_all_stages"], figures["wall_time_all_stages_s"] = budget(policy.path)
            figures["stages"] = len(policy.meta.get("lineage", [])) + 1
            rows.append(figures)
            print(robot, seed, figures["mean_target_error_cm"], figures["mean_min_clearance_cm"], flush=True)
        if rows:
            results["table_i"][robot] = {
                "seeds": rows,
                "mean_target_error_cm": round(float(np.mean([r["mean_target_error_cm"] for r in rows])), 2),
                "mean_min_clearance_cm": round(float(np.mean([r["mean_min_clearance_cm"] for r in rows])), 2),
            }
        wrist = shared_mocap() / "vicon_upper_limb_box.c3d"
        if wrist.is_file() and rows:
            policy = ReachPolicy(shipped_policy(robot, args.seeds[0], task="arc"))
            arm = policy.make_env().arm
            traj = mocap.hand_trajectory(wrist, "Daphnee:WRIST", 1 / arm.control_dt, arm.workspace.follow_centre,
                                         arm.workspace.follow_half_extent)
            common = dict(training=policy.meta.get("training", {}), steps=policy.meta.get("steps"),
                          observation=policy.meta["env"].get("observation", {}),
                          arc_profile=policy.meta["env"].get("arc_profile", "constant"))
            for label, shield in (("shielded", ShieldConfig()), ("policy alone", None)):
                figures = follow(policy, traj["mapped"], shield=shield)["figures"]
                validation = evaluate_tracking(policy, n_paths=3 if args.quick else 30, seed=VALIDATION_SEED,
                                               shield=shield)
                results["following"].setdefault(robot, {})[label] = dict(figures, validation=validation, **common)
            print(robot, "follow", results["following"][robot]["shielded"]["mean_tracking_error_cm"], flush=True)
        results["throughput"][f"ReachEnv {robot} (1 env, random actions)"] = round(env_throughput(robot), 1)
    if not args.quick:
        results["throughput"]["robosuite HerdReachKinova (1 env, random actions)"] = round(robosuite_throughput(), 1)

    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "reach_results.json").write_text(json.dumps(results, indent=2))
    (RESULTS / "reach_table.md").write_text(render_table(results, goals))
    print((RESULTS / "reach_table.md").read_text())
    return 0


def render_table(results: dict, goals: int) -> str:
    lines = [
        "# Reach with obstacle avoidance: measured figures",
        "",
        "Written by `benchmarks/bench_reach.py`; deterministic (mean) actions, contacts off so that",
        "penetrations show. Clearance = distance from the arm's link surfaces to the obstacle centre",
        "(obstacle radius 3 cm). CPU: the shared 2-core development machine.",
        "",
        f"## Table I equivalent ({goals} random goals, goals inside the obstacle included), PPO",
        "",
        "Steps and wall time count every training stage behind the policy (a continued run adds",
        "its predecessor's); the wall time is that of whole runs, beyond the checkpoint picked.",
        "",
        "| robot | seed | steps | stages | mean target error (cm) | median (cm) | goals inside obstacle | "
        "error on those (cm) | mean min clearance (cm) | episodes penetrating | steps/s random | "
        "steps/s training | wall time (min) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for robot, block in results["table_i"].items():
        for row in block["seeds"]:
            t = row["training"]
            lines.append(
                f"| {robot} | {t.get('seed', '?')} | {row['steps_all_stages']} | {row['stages']} | "
                f"{row['mean_target_error_cm']} | "
                f"{row['median_target_error_cm']} | {row['goals_inside_obstacle']} | "
                f"{row['mean_target_error_inside_obstacle_cm']} | {row['mean_min_clearance_cm']} | "
                f"{row['episodes_penetrating_obstacle']} | {t.get('random_action_steps_per_s')} | "
                f"{t.get('training_steps_per_s')} | {round(row['wall_time_all_stages_s'] / 60, 1)} |"
            )
        lines.append(
            f"| **{robot} mean of {len(block['seeds'])} seeds** | | | | **{block['mean_target_error_cm']}** | | | | "
            f"**{block['mean_min_clearance_cm']}** | | | | |"
        )
    lines += ["", "Paper (Table I, 5 M steps): 5-DoF arm 11.2 cm, Kinova 15.2 cm.", "",
              "## Following the Vicon wrist marker (`Daphnee:WRIST`, vicon_upper_limb_box.c3d)", "",
              "With the shipped sub-task-2 policy (`ROBOT_ppo_arc_seed0`: arcs, continued from the",
              "seed-0 sub-task-1 policy above), through the obstacle shield as `herd reach follow` runs",
              "by default, and without it (`--no-shield`). Validation: `evaluate_tracking` on 30",
              "synthetic arcs (seeds 10 000 000 + i) with the obstacle placed as for the recording.", "",
              "| robot | shield | frames at control rate | mean tracking error (cm) | max (cm) | min clearance (cm) | "
              "penetrated | shield interventions | validation error (cm) | validation arcs penetrating | "
              "arc-stage steps | arc-stage wall time (min) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for robot, runs in results["following"].items():
        for label, f in runs.items():
            t, v = f.get("training", {}), f["validation"]
            lines.append(f"| {robot} | {label} | {f['frames']} | {f['mean_tracking_error_cm']} | "
                         f"{f['max_tracking_error_cm']} | {f['min_clearance_cm']} | {f['obstacle_penetrated']} | "
                         f"{f['shield_interventions']} | {v['mean_tracking_error_cm']} | "
                         f"{v['paths_penetrating_obstacle']} of {v['paths']} | {f['steps']} | "
                         f"{round(t.get('wall_time_s', 0) / 60, 1)} |")
    lines += ["", "## Environment throughput (env steps/s, one environment, random actions)", "",
              "| environment | steps/s |", "|---|---|"]
    for name, rate in results["throughput"].items():
        lines.append(f"| {name} | {rate} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

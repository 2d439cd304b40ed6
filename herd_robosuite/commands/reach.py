"""``herd reach train|evaluate|select|compare|follow``: reach with obstacle avoidance and hand following."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROBOTS = ("arm5", "kinova")


SHIPPED_TASKS = ("stationary", "arc", "motion")
KEEPS_UP_CM = 2.0  # follow warns when even the physical reference trails the recording by more than this


def shipped_policy(robot: str, seed: int = 0, task: str = "stationary") -> Path:
    """A PPO policy shipped for ``robot``: sub-task 1 (``stationary`` goals, the committed
    Table I), sub-task 2 (``arc``: moving targets, continued from the sub-task-1 policy), or
    following (``motion``: human-like target motion, a residual on the physical reference;
    what ``herd reach follow`` runs)."""
    from importlib import resources

    if task not in SHIPPED_TASKS:
        raise ValueError(f"no shipped policies for task {task!r}; expected one of {SHIPPED_TASKS}")
    stem = f"{robot}_ppo" if task == "stationary" else f"{robot}_ppo_{task}"
    name = f"{stem}_seed{seed}.safetensors"
    path = Path(str(resources.files("herd_robosuite.tasks.reach") / "policies" / name))
    if not path.is_file():
        raise FileNotFoundError(f"no shipped policy {name} (looked in {path.parent})")
    return path


def register(subparsers) -> None:
    reach = subparsers.add_parser("reach", help="robot arms that reach around an obstacle and follow recorded human motion")
    sub = reach.add_subparsers(dest="reach_command", required=True)

    train = sub.add_parser("train", help="train a reaching or following policy (Stable-Baselines3)")
    train.add_argument("--robot", choices=ROBOTS, default="arm5")
    train.add_argument("--algo", default="ppo", help="ppo, td3, sac, ddpg, a2c or trpo (ACKTR's stand-in)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--steps", type=int, default=1_000_000, help="environment steps")
    train.add_argument("--task", choices=("plane", "stationary", "arc", "motion"), default="stationary",
                       help="sub-task: planar goals, 3-D goals, arc trajectories, or human-like motion "
                            "(reaches, arcs, pauses and reversals at 0.2-1.2 m/s)")
    train.add_argument("--init-policy", help="experience copy: continue from this policy file")
    train.add_argument("--n-envs", type=int, help="parallel environments (default 8 on-policy, 1 off-policy)")
    train.add_argument("--vec", choices=("dummy", "subproc"), default="dummy",
                       help="environments in this process or one process each")
    train.add_argument("--n-steps", type=int, default=256, help="rollout length per environment (on-policy)")
    train.add_argument("--minibatches", type=int, default=1, help="PPO minibatches per epoch (Table III: 1)")
    train.add_argument("--lr", type=float, help="learning rate (default: the algorithm's table value)")
    train.add_argument("--lr-schedule", choices=("constant", "linear"), default="constant",
                       help="linear: the learning rate decays to 0 over --steps")
    train.add_argument("--ent-coef", type=float, help="entropy coefficient (default: Table III's 0.01)")
    train.add_argument("--log-std-init", type=float, help="initial log std of the Gaussian policy")
    train.add_argument("--gamma", type=float, help="discount (default: the table's 0.99)")
    train.add_argument("--gae-lambda", type=float, help="GAE lambda, on-policy methods (default: Table III's 0.95)")
    train.add_argument("--target-kl", type=float,
                       help="PPO/TRPO: end an update's epochs early once the policy's KL passes this")
    train.add_argument("--episode-steps", type=int, help="control steps per episode (default 50, arcs and motion 100)")
    train.add_argument("--arc-profile", choices=("constant", "minimum_jerk"), default="constant",
                       help="arcs at one speed (the paper's), or human-like bursts that stop (minimum jerk)")
    train.add_argument("--obstacle-max-offset", type=float, default=0.3,
                       help="m: the obstacle centre is drawn within this of a goal or arc point (default 0.3)")
    train.add_argument("--no-cos-sin", action="store_true", help="raw hinge angles instead of (cos, sin)")
    train.add_argument("--no-distances", action="store_true", help="drop d_T and d_O from the observation")
    train.add_argument("--obstacle-offset", action="store_true",
                       help="add the vector from the arm's nearest point to the obstacle centre to the observation")
    train.add_argument("--target-velocity", action="store_true",
                       help="observe the target's velocity (beyond the paper; lets a tracker feed it forward)")
    train.add_argument("--target-offset", action="store_true",
                       help="add the fingertip-to-target vector to the observation (beyond the paper)")
    for name, default in (("c1", 1500.0), ("c2", 10.0), ("c3", 200.0), ("c4", 0.01),
                          ("delta", 0.005), ("p", 6.0), ("d-ref", 0.03)):
        train.add_argument(f"--{name}", type=float, default=default, help=f"reward constant (default {default})")
    train.add_argument("--action-mode", choices=("velocity", "target", "residual"), default="velocity",
                       help="actions are joint velocities (default), joint targets, or velocities added to the "
                            "physical reference's (residual; observes the reference's action)")
    train.add_argument("--train-collisions", action="store_true",
                       help="arm-obstacle contacts on during training (evaluation still defaults to off)")
    train.add_argument("--reward-floor", type=float, default=-20.0,
                       help="clip each training step's reward from below (default -20: acts only on deep "
                            "obstacle penetration)")
    train.add_argument("--no-reward-floor", action="store_true", help="train on the unclipped reward")
    train.add_argument("--max-minutes", type=float, help="stop after this much wall time")
    train.add_argument("--checkpoint-every", type=int, default=200_000)
    train.add_argument("--out", default=None, help="run folder (default runs/reach/ROBOT_ALGO_TASK_seedN)")
    train.add_argument("--no-progress", action="store_true")
    train.add_argument("--json", action="store_true")
    train.set_defaults(func=_train)

    evaluate = sub.add_parser("evaluate", help="measure a policy's distance to random goals and its clearance from the obstacle")
    evaluate.add_argument("--policy", help="policy file (default: the shipped PPO policy of --robot)")
    evaluate.add_argument("--robot", choices=ROBOTS, help="robot of the shipped policy (default arm5)")
    evaluate.add_argument("--goals", type=int, default=100)
    evaluate.add_argument("--seed", type=int, default=None, help="first goal seed (default: the table's)")
    evaluate.add_argument("--collisions", action="store_true", help="let the obstacle push the arm back")
    evaluate.add_argument("--json", action="store_true")
    evaluate.set_defaults(func=_evaluate)

    select = sub.add_parser("select", help="pick a training run's best checkpoint on validation goals")
    select.add_argument("--run", required=True, help="run folder of `herd reach train` (its --out)")
    select.add_argument("--goals", type=int, default=300, help="validation goals per candidate")
    select.add_argument("--seed", type=int, default=None, help="first validation goal seed (default 10000000)")
    _add_shield_arguments(select, what="arc runs are scored following with the obstacle shield, as `follow` runs")
    select.add_argument("--json", action="store_true")
    select.set_defaults(func=_select)

    from herd_robosuite.reach.compare import COMPARISONS, SPEED_STEPS, Budget

    compare = sub.add_parser(
        "compare", help="run the reach paper's comparisons at a stated budget: algorithms, experience copy, "
                        "observation, the reward constants' sweep",
        description="Train and measure every run of a comparison that has no result row yet (resumable: run the same "
                    "command again after a stop), one row per run as soon as it finishes; 'speed' measures each "
                    "algorithm's steps/s first, 'report' draws the figures from the results.")
    compare.add_argument("what", choices=(*COMPARISONS, "speed", "report"))
    compare.add_argument("--robot", choices=ROBOTS, default="arm5")
    compare.add_argument("--steps", type=int, default=None,
                         help=f"environment steps per run (default {Budget.steps:,}; speed: {SPEED_STEPS:,} per "
                              "algorithm)")
    compare.add_argument("--seeds", type=int, nargs="+", default=list(Budget.seeds), help="seeds of PPO, A2C and TRPO")
    compare.add_argument("--off-policy-seeds", type=int, nargs="+", default=list(Budget.off_policy_seeds),
                         help="seeds of TD3, SAC and DDPG")
    compare.add_argument("--learning-starts", type=int, default=Budget.learning_starts,
                         help=f"random steps before an off-policy method learns (Table IV: {Budget.learning_starts:,})")
    compare.add_argument("--only", nargs="+", metavar="PART",
                         help="run only the runs whose name contains one of these (e.g. td3 sac ddpg), to share a "
                              "comparison between processes")
    compare.add_argument("--runs", default="runs/reach/compare", help="where the runs' folders go")
    compare.add_argument("--results", default="benchmarks/results/reach_compare",
                         help="where the rows, curves and figures go")
    compare.add_argument("--background", action="store_true",
                         help="detach and log to RUNS/WHAT.log; the command prints the process id and the log")
    compare.add_argument("--json", action="store_true")
    compare.set_defaults(func=_compare)

    follow = sub.add_parser("follow", help="make the arm follow a motion-capture marker around the obstacle, beside what the arm can physically do")
    source = follow.add_mutually_exclusive_group(required=True)
    source.add_argument("--c3d", help="C3D recording")
    source.add_argument("--csv", help="CSV recording: time, <marker>_x, <marker>_y, <marker>_z columns")
    follow.add_argument("--units", default="m", help="units of a CSV recording: m, cm or mm")
    follow.add_argument("--allow-truncated", action="store_true",
                        help="follow the frames of a C3D file that ends early (the output says it was truncated)")
    follow.add_argument("--marker", default="Daphnee:WRIST")
    follow.add_argument("--policy", help="policy file (default: the shipped following policy of --robot: PPO on "
                        "human-like motion, a residual on the physical reference)")
    follow.add_argument("--robot", choices=ROBOTS, help="robot of the shipped policy (default arm5)")
    follow.add_argument("--obstacle", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="obstacle centre (default: beside the mapped path)")
    follow.add_argument("--settle", type=int, default=40, help="control steps to reach the first point")
    follow.add_argument("--uniform-scale", action="store_true", help="one scale for all axes when mapping")
    follow.add_argument("--max-speed", type=float, metavar="M_PER_S",
                        help="slow the mapped recording down (time scaling) until it moves at most this fast, "
                             "so that the arm can keep up (the output gives the time scale)")
    follow.add_argument("--bridge", action="store_true",
                        help="send actions through the command bridge (joint targets -> limited velocities)")
    follow.add_argument("--collisions", action="store_true")
    _add_shield_arguments(follow)
    follow.add_argument("--out", default="runs/reach/follow", help="folder for the plot and the frames")
    follow.add_argument("--no-video", action="store_true", help="skip rendering the frame strip and GIF")
    follow.add_argument("--json", action="store_true")
    follow.set_defaults(func=_follow)


def _add_shield_arguments(parser: argparse.ArgumentParser,
                          what: str = "actions pass the obstacle shield (herd_robosuite.reach.shield)") -> None:
    from herd_robosuite.reach.shield import ShieldConfig

    default = ShieldConfig()
    parser.add_argument("--no-shield", dest="shield", action="store_false",
                        help=f"by default {what}; this turns it off")
    parser.add_argument("--shield-margin", type=float, default=default.margin,
                        help=f"m the shield keeps the arm outside the obstacle (default {default.margin})")
    parser.add_argument("--shield-rate", type=float, default=default.rate,
                        help=f"fraction of a link's gap that may close per step (default {default.rate})")


def _shield(args: argparse.Namespace):
    from herd_robosuite.reach.shield import ShieldConfig

    return ShieldConfig(margin=args.shield_margin, rate=args.shield_rate) if args.shield else None


def _train(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.reach.training import TrainConfig, train
    from herd_robosuite.tasks.reach.env import ObservationConfig
    from herd_robosuite.tasks.reach.reward import RewardConfig

    out = args.out or f"runs/reach/{args.robot}_{args.algo}_{args.task}_seed{args.seed}"
    cfg = TrainConfig(
        robot=args.robot, algo=args.algo, seed=args.seed, total_steps=args.steps, task=args.task,
        n_envs=args.n_envs, n_steps=args.n_steps, minibatches=args.minibatches, learning_rate=args.lr,
        lr_schedule=args.lr_schedule,
        ent_coef=args.ent_coef, log_std_init=args.log_std_init, gamma=args.gamma, gae_lambda=args.gae_lambda,
        target_kl=args.target_kl, vec=args.vec,
        episode_steps=args.episode_steps, arc_profile=args.arc_profile,
        obstacle_max_offset=args.obstacle_max_offset, action_mode=args.action_mode,
        collisions=args.train_collisions, reward_floor=None if args.no_reward_floor else args.reward_floor, max_minutes=args.max_minutes,
        observation=ObservationConfig(cos_sin=not args.no_cos_sin, distances=not args.no_distances,
                                      target_offset=args.target_offset, obstacle_offset=args.obstacle_offset,
                                      target_velocity=args.target_velocity,
                                      reference_action=args.action_mode == "residual"),
        reward=RewardConfig(c1=args.c1, c2=args.c2, c3=args.c3, c4=args.c4, delta=args.delta, p=args.p,
                            d_ref=args.d_ref),
        out_dir=out, init_policy=args.init_policy, checkpoint_every=args.checkpoint_every,
        progress=not args.no_progress,
    )
    summary = train(cfg)
    summary["policy_file"] = str(Path(out) / "policy.safetensors")
    emit(summary, args.json)
    return 0


def _load(args, task: str = "stationary"):
    from herd_robosuite.reach.policy_io import ReachPolicy

    if not args.policy:
        return ReachPolicy(shipped_policy(args.robot or "arm5", task=task))
    policy = ReachPolicy(args.policy)
    if args.robot and policy.robot != args.robot:
        raise ValueError(f"{args.policy} was trained on {policy.robot}, not {args.robot}")
    return policy


def _evaluate(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.reach.evaluation import EVAL_SEED, evaluate

    policy = _load(args)
    seed = EVAL_SEED if args.seed is None else args.seed
    emit(evaluate(policy, n_goals=args.goals, seed=seed, collisions=args.collisions, progress=not args.json),
         args.json)
    return 0


def _compare(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit

    if args.background:
        return _detach(args)
    if args.what == "report":
        from herd_robosuite.reach.compare_figures import report

        emit(report(args.results), args.json)
        return 0
    steps = {} if args.steps is None else {"steps": args.steps}
    if args.what == "speed":
        import json

        from herd_robosuite.learning.serialization import write_json
        from herd_robosuite.reach.compare import measure_speed

        result = measure_speed(args.robot, runs_dir=Path(args.runs) / "speed", progress=not args.json, **steps)
        Path(args.results).mkdir(parents=True, exist_ok=True)
        write_json(Path(args.results) / "speed.json", result, indent=1)
        emit(result if args.json else {algo: json.dumps(row) for algo, row in result["algorithms"].items()},
             args.json)
        return 0
    from herd_robosuite.reach.compare import Budget, run_comparison

    budget = Budget(seeds=tuple(args.seeds), off_policy_seeds=tuple(args.off_policy_seeds),
                    learning_starts=args.learning_starts, **steps)
    data = run_comparison(args.what, args.robot, budget, runs_dir=args.runs, results_dir=args.results,
                          only=None if args.only is None else tuple(args.only),
                          progress=not args.json)
    emit({"comparison": args.what, "rows": len(data["rows"]), "results": str(Path(args.results) / f"{args.what}.json")},
         args.json)
    return 0


def _detach(args: argparse.Namespace) -> int:
    """Start the same command again, detached from this terminal, logging to a file."""
    import subprocess

    from herd_robosuite.cli import emit

    argv = [a for a in args.argv if a != "--background"]
    log = Path(args.runs) / f"{args.what}{'_' + '_'.join(args.only) if args.only else ''}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as handle:
        process = subprocess.Popen([sys.executable, "-m", "herd_robosuite.cli", *argv], stdout=handle,
                                   stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True)
    emit({"pid": process.pid, "log": str(log), "resume": "run the same command again"}, args.json)
    return 0


def _select(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.reach.selection import VALIDATION_SEED, select_best

    seed = VALIDATION_SEED if args.seed is None else args.seed
    selection = select_best(args.run, n_goals=args.goals, seed=seed, shield=_shield(args), progress=not args.json)
    emit({k: v for k, v in selection.items() if k != "candidates"}, args.json)
    return 0


def _follow(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    import numpy as np

    from herd_robosuite.reach import mocap
    from herd_robosuite.reach.bridge import BridgeLimits
    from herd_robosuite.cli import emit
    from herd_robosuite.reach.evaluation import follow
    from herd_robosuite.reach.plots import plot_following, save_frames

    policy = _load(args, task="motion")
    arm = policy.make_env().arm
    path = args.c3d or args.csv
    traj = mocap.hand_trajectory(
        path, args.marker, 1.0 / arm.control_dt, arm.workspace.follow_centre, arm.workspace.follow_half_extent,
        units=args.units, uniform=args.uniform_scale, allow_truncated=args.allow_truncated, max_speed=args.max_speed,
    )
    bridge = BridgeLimits(max_velocity=arm.max_joint_speed, rate=100.0) if args.bridge else None
    result = follow(
        policy, traj["mapped"], obstacle=np.array(args.obstacle) if args.obstacle else None,
        settle_steps=args.settle, collisions=args.collisions, bridge=bridge, shield=_shield(args),
        frames_every=0 if args.no_video else 6, progress=not args.json,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figures = dict(result["figures"])
    figures.update({"recording": str(path), "marker": args.marker, "gap_frames": traj["gap_frames"],
                    "recording_rate_hz": traj["recording"].rate, "recording_frames": traj["recording"].n_frames,
                    "recording_truncated": traj["recording"].truncated})
    if traj["recording"].truncated:
        figures["recording_frames_expected"] = traj["recording"].frames_expected
    figures.update(time_scale=round(traj["time_scale"], 3),
                   recording_peak_speed_m_s=round(traj["recording_peak_speed_m_s"], 3),
                   peak_speed_m_s=round(traj["peak_speed_m_s"], 3))
    reference = figures["reference"]
    if reference["max_tracking_error_cm"] > KEEPS_UP_CM:
        print(f"herd: warning: the arm cannot keep up with this recording: the mapped hand moves at up to "
              f"{figures['peak_speed_m_s']:.2f} m/s, and even going straight at it as fast as its joints allow, the "
              f"fingertip trails it by up to {reference['max_tracking_error_cm']:.1f} cm; --max-speed "
              f"{0.8 * reference['peak_fingertip_speed_m_s']:.2f} slows the recording to a speed it can follow",
              file=sys.stderr)
    figures["plot"] = str(plot_following(result, out / "following.png", title=f"{args.marker} -> {policy.robot}"))
    if result["frames"]:
        figures.update(save_frames(result["frames"], out, fps=int(round(1 / result["control_dt"] / 6))))
    emit(figures, args.json)
    return 0

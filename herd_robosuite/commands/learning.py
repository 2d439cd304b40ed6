"""``herd train-expert``, ``herd evaluate`` and ``herd bench sampler``: the learning code's commands."""
from __future__ import annotations

import argparse

from herd_robosuite.commands.bench import add_bench_target


ENV_FORMS = "'lift', 'robosuite:ENV[:ROBOT]', 'gym:ENV_ID' or 'factory:MODULE:NAME'"


def parse_env(spec: str):
    """An env factory from a command-line spec.

    ``lift`` (robosuite Lift with Panda), ``robosuite:ENV[:ROBOT]``, ``gym:ENV_ID``, or
    ``factory:MODULE:NAME``: the picklable zero-argument factory ``NAME`` of module
    ``MODULE`` (how a new task, e.g. the hand task, is benchmarked without code here).
    """
    import importlib

    from herd_robosuite.learning.envs import GymEnvFactory, RobosuiteEnvFactory

    if spec == "lift":
        return RobosuiteEnvFactory("Lift", "Panda")
    kind, _, rest = spec.partition(":")
    if kind == "gym" and rest:
        return GymEnvFactory(rest)
    if kind == "robosuite" and rest:
        env, _, robot = rest.partition(":")
        return RobosuiteEnvFactory(env, robot or "Panda")
    if kind == "factory" and rest.count(":") == 1:
        module_name, name = rest.split(":")
        try:
            factory = getattr(importlib.import_module(module_name), name)
        except (ImportError, AttributeError) as err:
            raise ValueError(f"cannot load env factory {rest!r}: {err}") from err
        if not callable(factory):
            raise ValueError(f"{rest!r} is not callable; expected a zero-argument env factory")
        return factory
    raise ValueError(f"unknown env {spec!r}; expected {ENV_FORMS}")


def _bench_sampler(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.bench.learning import bench_sampler

    factory = parse_env(args.env)
    result = bench_sampler(factory, n_workers=args.workers, n_episodes=args.episodes, horizon=args.horizon,
                           repeats=args.repeats, seed=args.seed, env_label=args.env)
    emit(result, args.json)
    return 0


def _train_expert(args: argparse.Namespace) -> int:
    import hashlib
    import shlex

    from herd_robosuite.cli import emit
    from herd_robosuite.learning.expert import evaluate, ship_expert, train_expert

    from herd_robosuite.learning.hand_task import HAND, HERD
    from herd_robosuite.models.space import load_space

    alpha = None if args.alpha is None else tuple(float(v) for v in load_space(args.target).parse_alpha(args.alpha))
    if alpha is not None and args.ship:
        raise ValueError("--ship installs the hand's expert; a policy trained with --alpha is not one")
    run_dir = args.run_dir or f"runs/expert/{args.scene}/{args.curriculum}-seed{args.seed}"
    if alpha is not None and not args.run_dir:  # not the hand's run: a folder of its own, named by its alpha
        label = f"{alpha[0]:g}" if len(set(alpha)) == 1 else hashlib.sha1(repr(alpha).encode()).hexdigest()[:8]
        run_dir = f"runs/herd/{args.scene}/{args.target}-alpha{label}-{args.curriculum}-seed{args.seed}"
    summary = train_expert(args.scene, run_dir, curriculum=args.curriculum, target=args.target, alpha=alpha,
                           iterations=args.iterations, episodes=args.episodes, seed=args.seed,
                           step_size=args.step_size, init_log_std=args.init_log_std,
                           servo_targets=args.servo_targets, stop_success=args.stop_success,
                           initial_policy=args.initial_policy, workers=args.workers,
                           backend=args.backend, resume=args.resume, progress=not args.json)
    if args.evaluate or args.ship:
        summary["evaluation"] = evaluate(args.scene, summary["policy"], robot=HAND if alpha is None else HERD,
                                         target=args.target, alpha=0.0 if alpha is None else alpha,
                                         episodes=args.evaluate or 50, workers=args.workers)
    if args.ship:
        command = "herd " + " ".join(shlex.quote(a) for a in args.argv)
        summary["shipped"] = str(ship_expert(run_dir, args.scene, command, summary["evaluation"], summary))
    emit(summary, args.json)
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from herd_robosuite.cli import emit
    from herd_robosuite.learning.expert import evaluate
    from herd_robosuite.models.space import load_space

    alpha = 0.0
    if args.alpha is not None:
        alpha = tuple(float(v) for v in load_space(args.target).parse_alpha(args.alpha))
    result = evaluate(args.scene, args.policy, robot=args.robot, target=args.target, alpha=alpha,
                      episodes=args.episodes, seed=args.seed, deterministic=not args.stochastic,
                      start_frame=args.start_frame, workers=args.workers)
    emit(result, args.json)
    return 0


def register(subparsers) -> None:
    from herd_robosuite.learning.expert import CURRICULA
    from herd_robosuite.learning.hand_task import HAND, HERD, STOCK_ROBOTS
    from herd_robosuite.models.space import TARGETS

    tr = subparsers.add_parser("train-expert", help="train the expert policy on the hand from its demonstration (NPG, reverse curriculum)")
    tr.add_argument("--scene", required=True, help="embedded scene (see `herd scenes`) or DexYCB sequence folder")
    tr.add_argument("--target", default="sawyer", choices=TARGETS, help="whose alpha = 0 robot (default sawyer)")
    tr.add_argument("--curriculum", default="reverse", choices=CURRICULA,
                    help="'reverse' (default) or 'scratch': every episode from the demo's initial state")
    tr.add_argument("--iterations", type=int, default=300, help="NPG iterations (default 300)")
    tr.add_argument("--episodes", type=int, default=12, help="episodes per iteration (default 12, HERD Table 3)")
    tr.add_argument("--step-size", type=float, default=1e-4, help="NPG normalised step size (default 1e-4, Table 3)")
    tr.add_argument("--init-log-std", type=float, default=None,
                    help="one initial log standard deviation for every action (default: one std per action "
                         "group, herd_robosuite.learning.expert.EXPLORATION_STD)")
    tr.add_argument("--servo-targets", default="incremental", choices=("incremental", "absolute"),
                    help="the hand's action: moves of its servo targets (default) or the targets themselves")
    tr.add_argument("--stop-success", type=float, default=None, metavar="Q",
                    help="stop once an iteration from the demo's initial state reaches success Q")
    tr.add_argument("--alpha", help="train on the evolving robot at this alpha instead of the hand (as herd evaluate "
                                    "--alpha: one value, D values, or NAME=VALUE pairs)")
    tr.add_argument("--initial-policy", metavar="POLICY",
                    help="fine-tune this saved policy (.safetensors) instead of starting from a fresh one")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--workers", type=int, default=None, help="rollout worker processes (default: the cores)")
    tr.add_argument("--backend", default="process", choices=("process", "ray"))
    tr.add_argument("--run-dir", help="checkpoint/log folder (default runs/expert/SCENE/CURRICULUM-seedSEED; "
                                      "with --alpha runs/herd/SCENE/TARGET-alphaA-CURRICULUM-seedSEED)")
    tr.add_argument("--resume", action="store_true", help="continue the run in --run-dir")
    tr.add_argument("--evaluate", type=int, default=0, metavar="N",
                    help="afterwards, evaluate N episodes from the demo's initial state")
    tr.add_argument("--ship", action="store_true",
                    help="evaluate (50 episodes unless --evaluate) and install the policy as the scene's expert")
    tr.add_argument("--json", action="store_true", help="one JSON line (and no progress bar)")
    tr.set_defaults(func=_train_expert)

    ev = subparsers.add_parser("evaluate", help="measure a policy's success on a scene: on the hand, an evolving robot at any alpha, or a stock robot")
    ev.add_argument("--policy", help="saved policy (.safetensors); default: on Sawyer/Jaco the scene's shipped evolved "
                                     "policy where there is one, else the scene's shipped expert")
    ev.add_argument("--scene", required=True, help="embedded scene (see `herd scenes`) or DexYCB sequence folder")
    ev.add_argument("--robot", default=HAND, choices=(HAND, HERD) + STOCK_ROBOTS,
                    help=f"'{HAND}' (alpha = 0 robot, default), '{HERD}' (with --alpha) or a stock robot")
    ev.add_argument("--target", default="sawyer", choices=TARGETS)
    ev.add_argument("--alpha", help="with --robot herd: one value for every parameter, D comma-separated values, "
                                    "or NAME=VALUE pairs (parameters or groups such as elbow, arm_length; the rest 0)")
    ev.add_argument("--episodes", type=int, default=50)
    ev.add_argument("--seed", type=int, default=12345)
    ev.add_argument("--stochastic", action="store_true", help="sample actions instead of the policy's mean")
    ev.add_argument("--start-frame", type=int, default=0,
                    help="demonstration frame the episodes start at (default 0, the initial state)")
    ev.add_argument("--workers", type=int, default=None)
    ev.add_argument("--json", action="store_true")
    ev.set_defaults(func=_evaluate)

    def configure(parser):
        parser.add_argument("--env", default="lift",
                            help=f"env to step: {ENV_FORMS} (default 'lift': robosuite Lift with Panda)")
        parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
        parser.add_argument("--episodes", type=int, default=8, help="episodes per measured batch (default 8)")
        parser.add_argument("--horizon", type=int, default=100, help="steps per episode (default 100)")
        parser.add_argument("--repeats", type=int, default=5, help="interleaved measurements per figure (default 5)")
        parser.add_argument("--seed", type=int, default=0)

    add_bench_target("sampler", "sampler throughput: the policy in the loop against random actions, N worker "
                     "processes against one", _bench_sampler, configure)

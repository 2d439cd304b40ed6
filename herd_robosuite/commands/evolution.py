"""``herd evolve``: carry the expert from the hand to the target robot (:mod:`herd_robosuite.evolution.evolve`)."""
from __future__ import annotations

import argparse
import sys


def _evolve(args: argparse.Namespace) -> int:
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: the picture of the path renders offscreen
    from herd_robosuite.cli import emit
    from herd_robosuite.evolution.evolve import config_from_preset, evolve, render_run

    run_dir = args.run_dir or f"runs/evolve/{args.scene or 'default'}/{args.target}-{args.method}-{args.preset}-seed{args.seed}"
    config = config_from_preset(
        args.preset, scene=args.scene, target=args.target, method=args.method, run_dir=run_dir, seed=args.seed,
        step=args.step, step_metric=args.step_metric, min_step=args.min_step, jacobian_samples=args.jacobian_samples,
        jacobian=args.jacobian, jacobian_design=args.jacobian_design, direction_weight=args.direction_weight, sample_range=args.sample_range,
        range_shrink=args.range_shrink, success_threshold=args.success_threshold, goal_success=args.goal_success,
        gate=args.gate, jacobian_actions=args.jacobian_actions, gate_robots=args.gate_robots, collapse_patience=args.collapse_patience,
        exploration_scale=args.exploration_scale, episodes=args.episodes, step_size=args.step_size, eval_episodes=args.eval_episodes,
        stock_episodes=args.stock_episodes, max_steps=args.max_steps, initial_policy=args.initial_policy,
        hold_new_inputs=args.hold_new_inputs,
        workers=args.workers, backend=args.backend, resume=args.resume,
        accept_morph_change=args.accept_morph_change, progress=not args.json)
    if args.preset == "quick" and not args.json:
        print(f"herd: quick preset (n = {config.jacobian_samples}, xi = {config.step}, capped at {config.max_steps:,} "
              "steps): a few minutes to watch the machinery work, not a result; --preset default (or fast) runs "
              "the real evolution", file=sys.stderr)
    result = evolve(config)
    if not args.no_render:
        result["strip"] = render_run(config.run_dir)
    if args.ship:
        import shlex

        from herd_robosuite.evolution.evolve import ship_evolved

        command = "herd " + " ".join(shlex.quote(a) for a in args.argv)
        result["shipped"] = str(ship_evolved(config.run_dir, command))
    if args.json:
        keys = ("method", "target", "steps", "wall_s", "success_target", "success_stock", "alpha_final", "run_dir")
        emit({key: result[key] for key in keys}, True)
    else:
        emit(result, False)
    return 0


def register(subparsers) -> None:
    from herd_robosuite.evolution.deps import STEP_METRICS
    from herd_robosuite.evolution.evolve import GATE_ROBOTS, GATES, JACOBIAN_DESIGNS, JACOBIAN_MODES, METHODS, PRESETS
    from herd_robosuite.models.space import TARGETS

    ev = subparsers.add_parser(
        "evolve", help="carry the expert from the hand to a stock robot, training it on every robot on the way (DEPS or a baseline)",
        description="Evolve the hand into the target robot while training the policy on every robot on the way. "
                    "Settings default to the preset's; any option given overrides it.")
    ev.add_argument("--scene", help="embedded scene (see `herd scenes`) or DexYCB folder (default: the default scene)")
    ev.add_argument("--target", default="sawyer", choices=TARGETS)
    ev.add_argument("--method", default="deps", choices=METHODS,
                    help="deps (path search, default), linear (straight line, REvolveR), finetune (the expert "
                         "trained on the target directly), scratch (a fresh policy on the target, reverse curriculum)")
    ev.add_argument("--preset", default="default", choices=sorted(PRESETS),
                    help="paper: HERD Table 3 verbatim; default: Table 3 with NPG step 0.1; fast: default with "
                         "per-parameter steps (linf, 34 rounds along the line); quick: a few minutes, not a result")
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--step", type=float, help="evolution step xi (Table 3: 0.03)")
    ev.add_argument("--step-metric", choices=STEP_METRICS,
                    help="l2: steps of length xi in [0,1]^D (default); linf: every parameter by at most xi")
    ev.add_argument("--min-step", type=float,
                    help="step control: a step whose new robot fails is taken back and halved, down to this "
                         "(only there does the policy train); after a probe that passed the next step doubles, "
                         "back up to xi (default: off, every step xi); a resumed run may switch it")
    ev.add_argument("--jacobian-samples", type=int, help="robots per Jacobian estimate n (Table 3: 72)")
    ev.add_argument("--jacobian", choices=JACOBIAN_MODES,
                    help="every-round (default) or on-failure: only in rounds whose probe of the new robot failed")
    ev.add_argument("--jacobian-design", choices=JACOBIAN_DESIGNS,
                    help="the Jacobian's robots: random (n drawn ahead within the sample range, default) or "
                         "coordinate (one per parameter, it alone advanced: a finite difference each, D + 1 "
                         "episodes, that names the parameter whose advance loses the grasp); a resumed run "
                         "may switch it")
    ev.add_argument("--direction-weight", type=float, help="weight lambda of the straight line (Table 3: 1.0)")
    ev.add_argument("--sample-range", type=float, help="how far ahead robots are drawn at the start, per parameter "
                    "(default 0.03, one linf step; the runs before the default changed used 0.1)")
    ev.add_argument("--range-shrink", type=float, help="sample range factor per passing batch (Table 3: 0.995)")
    ev.add_argument("--success-threshold", type=float, help="success q that passes a robot (Table 3: 0.667)")
    ev.add_argument("--goal-success", type=float, help="success required on the target robot (default 0.8)")
    ev.add_argument("--gate", choices=GATES,
                    help="what must reach the thresholds: sampled (sampled episodes' success, default) or "
                         "mean (the policy's mean action on the same robots, the policy as deployed)")
    ev.add_argument("--jacobian-actions", choices=GATES,
                    help="the actions of the Jacobian's episodes: sampled or mean (default: the gate's). The "
                         "mean action's success varies with the robot alone, so its slopes find the parameter "
                         "that loses the grasp where sampled ones are mostly noise")
    ev.add_argument("--gate-robots", choices=GATE_ROBOTS,
                    help="where a round's policy is judged: alpha (the robot itself, default) or neighbourhood "
                         "(the training batch's robots drawn ahead of it, as runs before this option did)")
    ev.add_argument("--hold-new-inputs", action=argparse.BooleanOptionalAction, default=None,
                    help="keep the inputs idle on the hand (the arm's and synchronised joints' readings) at zero "
                         "weight while a carried policy trains (default: on; off lets one NPG step tie them to "
                         "chance successes, which undid the expert at alpha = 0.15)")
    ev.add_argument("--collapse-patience", type=int,
                    help="batches in a row without a success on alpha and ahead of it after which the round's "
                         "best-measured policy is put back (default 3; 0: never)")
    ev.add_argument("--exploration-scale", type=float,
                    help="factor on the carried policy's exploration std at the start (default 1: the expert's; "
                         "its noise, set to learn the grasp from nothing, breaks grasps the policy holds on the "
                         "robots where the hand's contacts thin); a resumed run may change it, and the std is "
                         "then multiplied by the new factor over the last")
    ev.add_argument("--episodes", type=int, help="episodes per NPG batch (Table 3: 12)")
    ev.add_argument("--step-size", type=float, help="NPG normalised step (paper 1e-4, default 0.1)")
    ev.add_argument("--eval-episodes", type=int, help="deterministic episodes of the evaluation on the target robot")
    ev.add_argument("--stock-episodes", type=int, help="episodes on robosuite's stock robot at the end (0: skip)")
    ev.add_argument("--max-steps", type=int, help="cap on simulation steps, probes and evaluations included")
    ev.add_argument("--initial-policy", metavar="POLICY", help="policy to carry (default: the scene's shipped expert)")
    ev.add_argument("--workers", type=int, default=None, help="rollout workers (default: the cores)")
    ev.add_argument("--backend", default="process", choices=("process", "ray"))
    ev.add_argument("--run-dir", help="checkpoint, logs and figures "
                                      "(default runs/evolve/SCENE/TARGET-METHOD-PRESET-seedSEED)")
    ev.add_argument("--resume", action="store_true",
                    help="continue the run in --run-dir (after a stop or a kill; a capped run goes on "
                         "under a larger --max-steps)")
    ev.add_argument("--accept-morph-change", action="store_true",
                    help="with --resume: continue a checkpoint written by an older version of the evolving robots "
                         "on today's (the run records from which round it ran on which version)")
    ev.add_argument("--no-render", action="store_true", help="skip the picture of the robots the run visited")
    ev.add_argument("--ship", action="store_true",
                    help="install the finished run's policy as the scene's evolved policy for the target "
                         "(what `herd evaluate --robot Sawyer|Jaco` uses without --policy)")
    ev.add_argument("--json", action="store_true", help="one JSON line (and no progress bar)")
    ev.set_defaults(func=_evolve)

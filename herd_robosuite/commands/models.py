"""``herd space | check | render | bench models``: the evolvable robot's commands."""
from __future__ import annotations

import os

from herd_robosuite.cli import emit


def _space(args):
    from herd_robosuite.models.space import load_space

    space = load_space(args.target)
    emit({"target": space.target, "dim": space.dim, "names": space.names}, args.json)


def _check(args):
    from herd_robosuite.evolution.checks import check

    emit(check(args.target, configurations=args.configurations), args.json)


def _render(args):
    os.environ.setdefault("MUJOCO_GL", "egl")
    from herd_robosuite.evolution.render import render_confinement, render_strip

    picture = dict(width=args.width, height=args.height, view=args.view)
    if args.confinement:
        out = render_confinement(args.target, args.out, **picture)
    else:
        out = render_strip(args.target, args.out, alphas=[float(a) for a in args.alphas.split(",")], **picture)
    emit({"target": args.target, "view": args.view, "out": out}, args.json)


def _bench(args):
    from herd_robosuite.bench.models import run

    emit(run(quick=args.quick), args.json)


def register(subparsers) -> None:
    from herd_robosuite.evolution.render import VIEWS
    from herd_robosuite.models.space import TARGETS

    p = subparsers.add_parser("space", help="list the parameters that turn the human hand into the robot's gripper, "
                              "in the order an α vector takes them")
    p.add_argument("target", choices=TARGETS, help="the robot whose gripper the hand becomes")
    p.add_argument("--json", action="store_true", help="one JSON line")
    p.set_defaults(func=_space)

    p = subparsers.add_parser("check", help="measure that α = 0 is the Adroit hand and α = 1 the robot's own "
                              "gripper (fingertip positions, joint ranges and dynamics)")
    p.add_argument("--target", choices=TARGETS, default="sawyer",
                   help="the robot whose gripper the hand becomes")
    p.add_argument("--configurations", type=int, default=50, help="random hand poses to compare at α = 0")
    p.add_argument("--json", action="store_true", help="one JSON line")
    p.set_defaults(func=_check)

    p = subparsers.add_parser("render", help="draw the robot at several α, from the human hand to the gripper, into a "
                              "PNG strip, close up on the hand")
    p.add_argument("--target", choices=TARGETS, default="jaco",
                   help="the robot whose gripper the hand becomes")
    p.add_argument("--out", default="strip.png", help="PNG file to write")
    p.add_argument("--alphas", default="0,0.25,0.5,0.75,1",
                   help="comma-separated α, one picture each (every parameter equal)")
    p.add_argument("--view", choices=VIEWS, default="hand",
                   help="hand: a close-up that follows the palm (default); robot: the whole robot on its table")
    p.add_argument("--width", type=int, default=360, help="pixels per picture")
    p.add_argument("--height", type=int, default=400, help="pixels per picture")
    p.add_argument("--confinement", action="store_true",
                   help="instead, draw the red box the arm's end may move in, growing from nothing (the arm "
                   "frozen, only the hand's own joints move) as elbow_joint_range grows (HERD Fig. 2)")
    p.add_argument("--json", action="store_true", help="one JSON line")
    p.set_defaults(func=_render)

    from herd_robosuite.commands.bench import add_bench_target

    add_bench_target("models", "time moving the robot to a new α in place, rebuilding it and simulating it, "
                     "against stock robosuite, and check that many α simulate without blowing up", _bench,
                     lambda p: p.add_argument("--quick", action="store_true",
                                              help="fewer repetitions and a smaller stability sweep"))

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
    from herd_robosuite.evolution.render import render_strip

    from herd_robosuite.evolution.render import render_confinement

    if args.confinement:
        out = render_confinement(args.target, args.out)
    else:
        out = render_strip(args.target, args.out, alphas=[float(a) for a in args.alphas.split(",")])
    emit({"target": args.target, "out": out}, args.json)


def _bench(args):
    from herd_robosuite.bench.models import run

    emit(run(quick=args.quick), args.json)


def register(subparsers) -> None:
    p = subparsers.add_parser("space", help="list the evolution parameters of a target")
    p.add_argument("target", choices=["sawyer", "jaco"])
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_space)

    p = subparsers.add_parser("check", help="alpha=0 is Adroit, alpha=1 is the stock gripper (measured)")
    p.add_argument("--target", choices=["sawyer", "jaco"], default="sawyer")
    p.add_argument("--configurations", type=int, default=50)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_check)

    p = subparsers.add_parser("render", help="render the robot along the evolution path into a PNG strip")
    p.add_argument("--target", choices=["sawyer", "jaco"], default="jaco")
    p.add_argument("--out", default="strip.png")
    p.add_argument("--alphas", default="0,0.25,0.5,0.75,1", help="comma-separated alphas (every parameter equal)")
    p.add_argument("--confinement", action="store_true", help="draw the confinement box growing instead (HERD Fig. 2)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_render)

    from herd_robosuite.commands.bench import add_bench_target

    add_bench_target("models", "in-place update, rebuild and step throughput vs stock robosuite", _bench,
                     lambda p: p.add_argument("--quick", action="store_true", help="fewer repetitions and a smaller stability sweep"))

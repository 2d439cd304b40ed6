"""``herd bench <area>``: the measurements, one area per stage, each against stock robosuite where it can be.

Each stage's command module declares its areas with :func:`add_bench_target`
while it registers its own commands; this module, registered last
(``COMMAND_MODULES``), turns them into ``herd bench``'s sub-commands, so that
``herd --help`` lists the pipeline's commands first.
"""
from __future__ import annotations

_TARGETS: dict[str, tuple] = {}  # name -> (help, func, configure), in the order the stages declared them


def add_bench_target(name: str, help: str, func, configure=None) -> None:
    """Declare ``herd bench <name>`` running ``func(args)``; ``configure(parser)`` adds its options
    (``--json`` is added for every area)."""
    _TARGETS[name] = (help, func, configure)  # a parser built again in this process declares it again


def register(subparsers) -> None:
    bench = subparsers.add_parser(
        "bench", help="measure speed and quality: in-place robot updates, the tasks, the sampler")
    areas = bench.add_subparsers(dest="bench_target", required=True)
    for name, (help_text, func, configure) in _TARGETS.items():
        p = areas.add_parser(name, help=help_text)
        if configure is not None:
            configure(p)
        p.add_argument("--json", action="store_true", help="one JSON line")
        p.set_defaults(func=func)

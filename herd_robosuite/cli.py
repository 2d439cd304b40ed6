"""herd: learn a manipulation skill on a human-like hand from a demonstration, then carry it to a robot.

Each stage's commands live in their own module under ``commands/``, which
exposes ``register(subparsers)``; this file only lists those modules, in the
order a user meets them, so adding a command never edits another's.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys

from herd_robosuite.utils.quiet import mujoco_warnings_to_stderr

# Modules that add sub-commands; each defines ``register(subparsers)``.
COMMAND_MODULES = [
    "herd_robosuite.commands.demos",  # scenes, retarget
    "herd_robosuite.commands.learning",  # train-expert, evaluate
    "herd_robosuite.commands.evolution",  # evolve
    "herd_robosuite.commands.models",  # space, check, render
    "herd_robosuite.commands.reach",  # reach train | evaluate | select | follow
    "herd_robosuite.commands.bench",  # last: the others declare its areas
]


def emit(result: dict, as_json: bool) -> None:
    """Print a command's result: JSON for scripts, ``key: value`` lines for people."""
    if as_json:
        print(json.dumps(result, indent=None, sort_keys=False))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error every other user mistake gets (``herd: error: ...``, exit 2)."""

    def error(self, message: str):
        command = self.prog.removeprefix("herd").strip()
        hint = f"; see herd {command} --help" if command else "; see herd --help"
        self.exit(2, f"herd: error: {command + ': ' if command else ''}{message}{hint}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="herd", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # the command as typed: what a shipped file records, and what --background starts again
    args.argv = list(sys.argv[1:] if argv is None else argv)
    mujoco_warnings_to_stderr()
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, FileExistsError) as err:
        print(f"herd: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

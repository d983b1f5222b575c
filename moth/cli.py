"""The ``moth`` command line: one subcommand per module in :mod:`moth.commands`.

Each command module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``. Command modules import heavy libraries inside ``run`` so
that ``moth --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["COMMANDS", "main"]

#: Subcommand modules, in the order ``moth --help`` lists them.
COMMANDS = [
    "moth.commands.derive",
    "moth.commands.fly",
    "moth.commands.plot",
    "moth.commands.modes",
    "moth.commands.tracks",
    "moth.commands.incidence",
    "moth.commands.stiffness",
    "moth.commands.blind",
    "moth.commands.unblind",
    "moth.commands.sweep",
    "moth.commands.report",
]


class UserError(Exception):
    """An error caused by the user's input; printed without a traceback."""


def build_parser() -> argparse.ArgumentParser:
    from moth import __version__

    parser = argparse.ArgumentParser(
        prog="moth",
        description="Derive, simulate and analyse the two-body hawkmoth flight model.",
    )
    parser.add_argument("--version", action="version", version=f"moth {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        mod = importlib.import_module(name)
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.__doc__)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (ValueError, FileNotFoundError, UserError) as exc:
        print(f"moth {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``coupler`` command: a thin dispatcher over the sub-command modules.

Each module in :data:`COMMAND_MODULES` defines ``register(subparsers)``, which adds its
sub-parser and sets ``func`` (called with the parsed arguments, returns an exit code).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__

COMMAND_MODULES = (
    "coupler.commands.check",
    "coupler.commands.analyse",
    "coupler.commands.compare",
    "coupler.commands.results",
    "coupler.commands.model",
    "coupler.commands.turbulence",
    "coupler.commands.run",
    "coupler.commands.demo",
    "coupler.commands.plan",
)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every sub-command registered."""
    parser = argparse.ArgumentParser(
        prog="coupler",
        description="Cohesive particles flocculating in homogeneous isotropic turbulence "
                    "(LAMMPS + pseudo-spectral fluid). Run `coupler COMMAND --help`.")
    parser.add_argument("--version", action="version", version=f"coupler {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``coupler`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())

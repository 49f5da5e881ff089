"""The ``gvfield`` command line.

``gvfield demo [--out DIR]`` runs the paper's built-in simulations and writes their figures and metrics
to ``DIR`` (default ``out``); see :mod:`gvfield.demo`.
Exit codes: 0 success, 1 a run or check found a failure, 2 bad input or usage.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import GvfieldError

__all__ = ["main"]


def _demo(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from .demo import run_demo

    for path in run_demo(Path(args.out)):
        print(f"wrote {path}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gvfield", description="Guiding vector fields for following occluded paths."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser("demo", help="draw the paper's built-in simulations to a folder")
    demo.add_argument("--out", default="out", help="output folder (default: out)")
    demo.set_defaults(run=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    try:
        return args.run(args)
    except GvfieldError as error:
        print(f"gvfield: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

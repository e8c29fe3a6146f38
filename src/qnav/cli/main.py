"""Entry point of the ``qnav`` command: builds the parser and turns qnav errors into one line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from qnav import __version__
from qnav.errors import QnavError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        # One line, not argparse's usage block, so scripts and people see the fault at once.
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from qnav.cli import bench, demo, maps, plan, scen, show

    parser = _Parser(
        prog="qnav", description="Mobile-robot path planning that learns, checked against A*."
    )
    parser.add_argument("--version", action="version", version=f"qnav {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )
    for module in (maps, show, plan, scen, demo, bench):
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``qnav`` with ``argv``; returns the exit code (0 ok, 1 a negative result, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except QnavError as exc:
        print(f"qnav: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("qnav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

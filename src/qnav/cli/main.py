"""Entry point of the ``qnav`` command: builds the parser and turns qnav errors into one line."""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from collections.abc import Iterable, Sequence
from typing import Any

from qnav._version import __version__
from qnav.compiling import announce_compiling
from qnav.errors import QnavError
from qnav.progress import install_handler, log_level, remove_handler

EXIT_USAGE = 2
#: Exit code when stdout's reader has gone (128 + SIGPIPE, as a shell reports it).
EXIT_BROKEN_PIPE = 141

#: Options whose value may start with a minus sign, e.g. ``--start -1.5,2`` (metres with --world).
_SIGNED_OPTIONS = ("--start", "--goal", "--yaw")
# A value like "-1.5,2", "-3,-4" or "-1e-3": argparse would take it for an option and say
# "expected one argument", since only a plain number such as "-1" counts as negative to it.
_SIGNED_VALUE = re.compile(r"-[\d.][^=]*")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        # One line, not argparse's usage block, so scripts and people see the fault at once.
        self.exit(EXIT_USAGE, f"{self.prog}: error: {one_line(message)}\n")


#: Every command: the module that defines its arguments and runs it, and its line in ``--help``.
#: A command's module is imported only when that command runs (or asks for its own help), so
#: ``qnav --help`` and ``qnav maps`` start without the numeric stacks of the others.
COMMANDS: dict[str, tuple[str, str]] = {
    "maps": ("qnav.cli.maps", "list the built-in maps with their sizes"),
    "generate": (
        "qnav.cli.generate",
        "generate a map of a kind (rooms, maze, corridors, hall, random) as a MovingAI .map",
    ),
    "show": ("qnav.cli.show", "draw a map (with an optional start and goal) to a PNG"),
    "plan": ("qnav.cli.plan", "plan a path from --start to --goal on --map"),
    "scen": ("qnav.cli.scen", "run a .scen file and compare lengths with its optima"),
    "train": ("qnav.cli.train", "tabular Q-learning under the SCP until the Q-table converges"),
    "evaluate": (
        "qnav.cli.evaluate",
        "all planners on many start/goal pairs: success, length ratio to A*, ...",
    ),
    "demo": ("qnav.cli.demo", "run the demo on a built-in map and write its pictures"),
    "bench": ("qnav.cli.bench", "benchmarks against peer implementations"),
    "compile": ("qnav.cli.compile", "compile every kernel into numba's cache now (make install runs it)"),
}


class _Commands:
    """The ``COMMAND`` sub-parsers as a command module's ``register`` sees them: ``add_parser``
    takes the command's ``--help`` line from :data:`COMMANDS` unless given one."""

    def __init__(self, sub: argparse._SubParsersAction, words: Sequence[str] | None = None) -> None:
        self._sub = sub
        #: The command line being parsed (``None``: build every command in full), so a command
        #: with sub-commands of its own (``bench``) defines only the one it names.
        self.words = words

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        kwargs.setdefault("help", COMMANDS[name][1])
        return self._sub.add_parser(name, **kwargs)


def build_parser(
    commands: Iterable[str] | None = None, words: Sequence[str] | None = None
) -> argparse.ArgumentParser:
    """The ``qnav`` parser with ``commands`` defined in full (None: all of them); every other
    command is a name and a help line, enough for ``qnav --help`` and for argparse to route.
    ``words``, the command line to parse, lets a command define only the sub-command it names."""
    full = set(COMMANDS if commands is None else commands)
    parser = _Parser(prog="qnav", description="Mobile-robot path planning that learns, checked against A*.")
    parser.add_argument("--version", action="version", version=f"qnav {__version__}")
    _add_verbosity(parser, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=_Parser)
    for name, (module, help_line) in COMMANDS.items():
        if name in full:
            importlib.import_module(module).register(_Commands(sub, words))
        else:
            sub.add_parser(name, help=help_line, add_help=False)
    for command in _subcommands(parser):
        _add_verbosity(command, argparse.SUPPRESS)
    parser.set_defaults(verbose=0, log_quiet=False)
    return parser


def command_of(argv: Sequence[str]) -> str | None:
    """The command ``argv`` names: its first word that is not an option (the options before a
    command, ``-v``, ``-q``, ``--help`` and ``--version``, take no value), else None."""
    for token in argv:
        if not token.startswith("-"):
            return token if token in COMMANDS else None
    return None


def _add_verbosity(parser: argparse.ArgumentParser, default: object) -> None:
    """``-v`` (repeatable) and ``-q``, before or after the command (``default`` SUPPRESS so a
    subcommand's absent flag keeps what was given before it)."""
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=default,
        help="log stage starts and ends with their figures (-vv: details too)",
    )
    # train has its own --quiet (no progress); there -q does the same and more.
    names = ["-q"] if "--quiet" in parser._option_string_actions else ["-q", "--quiet"]
    parser.add_argument(
        *names, dest="log_quiet", action="store_true", default=default, help="no progress, warnings only"
    )


def _subcommands(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """Every subcommand's parser under ``parser``, at any depth (``bench suite`` too)."""
    found: list[argparse.ArgumentParser] = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):
                found += [child, *_subcommands(child)]
    return found


def _join_signed_values(argv: Sequence[str]) -> list[str]:
    """``["--start", "-1,2"]`` as ``["--start=-1,2"]``, which argparse reads as meant."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if token in _SIGNED_OPTIONS and i + 1 < len(argv) and _SIGNED_VALUE.fullmatch(argv[i + 1]):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
            continue
        out.append(token)
        i += 1
    return out


def one_line(message: str) -> str:
    """``message`` with line breaks escaped (a file name may hold one), so it stays one line."""
    return message.replace("\r", "\\r").replace("\n", "\\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``qnav`` with ``argv``; returns the exit code (0 ok, 1 a negative result, 2 bad input,
    141 when stdout's reader went away, 130 on Ctrl-C)."""
    try:
        return _main(argv)
    except BrokenPipeError:
        # The reader went away (`qnav maps | head`): stop quietly. Python would flush stdout
        # again at exit and fail once more, so stdout is pointed at /dev/null first.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError):  # stdout without a file descriptor (a test's capture)
            pass
        return EXIT_BROKEN_PIPE


def _main(argv: Sequence[str] | None) -> int:
    words = _join_signed_values(sys.argv[1:] if argv is None else argv)
    command = command_of(words)
    parser = build_parser(() if command is None else (command,), words)
    try:
        args = parser.parse_args(words)
    except SystemExit as exc:
        # argparse exits on --help, --version and usage errors; callers get the code instead.
        code = exc.code
        return code if isinstance(code, int) else 0 if code is None else EXIT_USAGE
    # The log level follows -v and -q (each command turns its progress off on -q). The handler
    # is removed after the run, so in-process calls (tests, programs calling main) do not stack.
    handler = install_handler(log_level(args.verbose, args.log_quiet))
    # The compile notice is for the command line (argv from sys.argv), not for programs calling
    # main(argv) in-process, whose stderr is theirs; -q keeps stderr to warnings, so not then.
    compiled = announce_compiling() if argv is None and not args.log_quiet else (lambda: None)
    try:
        return _run(args)
    finally:
        compiled()
        remove_handler(handler)


def _run(args: argparse.Namespace) -> int:
    try:
        code = int(args.run(args))
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except QnavError as exc:
        print(f"qnav: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except RecursionError:
        # Input nested deeper than a parser's recursion (a TOML array a hundred thousand deep).
        print("qnav: error: the input is nested too deeply to read", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError as exc:
        detail = f" ({one_line(str(exc))})" if str(exc) else ""
        print(f"qnav: out of memory{detail}: try a smaller map or fewer pairs", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("qnav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

"""The command line answers at once: ``qnav --help``, ``qnav maps`` and ``import qnav.world``
load none of the numeric stacks the other commands need, checked in a fresh interpreter."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from qnav.cli.main import COMMANDS, build_parser, command_of, main

HEAVY = ("numba", "matplotlib", "scipy", "gymnasium", "torch")

# Runs a statement in a new interpreter, then prints which of HEAVY it loaded (stdout is the
# command's own, so the list goes to stderr's last line).
_PROBE = """
import json, sys
{statement}
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)), file=sys.stderr)
"""


def _loaded(statement: str) -> list[str]:
    code = _PROBE.format(statement=statement, heavy=HEAVY)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["maps"], ["maps", "--json"], ["-v", "maps"]])
def test_help_and_maps_import_no_numeric_stack(argv: list[str]) -> None:
    statement = f"from qnav.cli.main import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass"
    assert _loaded(statement) == []


def test_importing_qnav_and_the_world_loads_no_numeric_stack() -> None:
    assert _loaded("import qnav, qnav.world, qnav.robot.headings") == []


#: Every command's and bench's ``--help`` but those of ``bench rl`` and ``bench dstar``, whose
#: defaults (agents, maps) are read from the bench modules themselves.
_HELPS = [[name, "--help"] for name in COMMANDS] + [
    ["bench", name, "--help"] for name in ("astar", "suite", "reproduce", "train", "scaling", "plan")
]


@pytest.mark.parametrize("argv", _HELPS, ids=" ".join)
def test_every_commands_help_imports_no_numeric_stack(argv: list[str]) -> None:
    statement = f"from qnav.cli.main import main\nmain({argv!r})"
    assert _loaded(statement) == []


def test_a_command_that_plans_does_load_its_stack() -> None:
    """The probe can fail: planning runs the compiled A*."""
    argv = ["plan", "--map", "builtin:empty-16-16", "--start", "1,1", "--goal", "5,5", "--json"]
    assert "numba" in _loaded(f"from qnav.cli.main import main\nmain({argv!r})")


def test_bench_defines_only_the_bench_it_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """``qnav bench --help`` lists every bench by its line; ``qnav bench plan --help`` has plan's
    options; the full parser (no command line) defines every bench."""
    from qnav.cli.bench import BENCHES

    assert main(["bench", "--help"]) == 0
    out = "".join(capsys.readouterr().out.split())  # argparse wraps lines, at hyphens too
    for name, (line, _) in BENCHES.items():
        assert "".join(f"{name} {line}".split()) in out
    assert main(["bench", "plan", "--help"]) == 0
    assert "--pairs" in capsys.readouterr().out
    (sub,) = (a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    (benches,) = (a for a in sub.choices["bench"]._actions if isinstance(a, argparse._SubParsersAction))
    assert all(parser.add_help for parser in benches.choices.values())


def test_help_lists_every_command_with_its_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    for name, (_, line) in COMMANDS.items():
        assert f"{name} {' '.join(line.split())}" in out


def test_the_full_parser_gives_each_command_the_same_help_line() -> None:
    parser = build_parser()
    (sub,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    shown = {choice.dest: choice.help for choice in sub._choices_actions}
    assert shown == {name: line for name, (_, line) in COMMANDS.items()}


@pytest.mark.parametrize(
    ("argv", "command"),
    [
        (["maps"], "maps"),
        (["-v", "-q", "plan", "--map", "x"], "plan"),
        (["--help"], None),
        (["nosuch", "maps"], None),
        ([], None),
    ],
)
def test_the_command_is_the_first_word_that_is_not_an_option(argv: list[str], command: str | None) -> None:
    assert command_of(argv) == command


def test_an_unknown_command_is_refused_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["nosuch"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'nosuch'" in err and "bench" in err

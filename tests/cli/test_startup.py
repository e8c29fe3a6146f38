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


def test_a_command_that_plans_does_load_its_stack() -> None:
    """The probe can fail: ``qnav plan --help`` defines its planners' choices from the registry."""
    assert "numba" in _loaded("from qnav.cli.main import main\nmain(['plan', '--help'])")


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

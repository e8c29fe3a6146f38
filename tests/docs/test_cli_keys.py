"""docs/cli.md lists exactly the ``--json`` keys each command prints: every command is run here
on a real map and its keys compared with the documented table's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from qnav.cli.main import main

from .doc_tables import CLI_DOC, keys_by_when, section, table_rows

PLAN = ("plan", "--map", "builtin:room-32-32-4", "--start", "22,3", "--goal", "2,2", "--json")


def _json(capsys: pytest.CaptureFixture[str], *argv: object) -> object:
    """What ``qnav *argv`` printed, read as JSON (exit 1, a failed plan, prints the same keys)."""
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code in (0, 1), err
    return json.loads(out)


def _documented(heading: str, *whens: str) -> set[str]:
    table = keys_by_when(CLI_DOC, heading)
    assert set(whens) <= set(table), (heading, sorted(table))
    return set().union(*(table[w] for w in whens))


def test_plan_prints_the_documented_keys_for_a_search_and_a_learned_planner(capsys):
    assert set(_json(capsys, *PLAN)) == _documented("`qnav plan --json`", "always")
    rule = _json(capsys, *PLAN, "--planner", "rule")
    assert set(rule) == _documented("`qnav plan --json`", "always", "learned")
    assert set(rule["shield_vetoes"]) == {"count", "share"}
    sensed = _json(capsys, *PLAN, "--planner", "dstar-lite", "--known", "sensed")
    assert set(sensed) == _documented("`qnav plan --json`", "always", "sensed")


def test_evaluate_prints_the_documented_keys_per_planner(capsys):
    argv = ("evaluate", "--map", "builtin:room-32-32-4", "--pairs", "3", "--planners", "rule", "astar")
    out = _json(capsys, *argv, "--json")
    assert set(out) == {"map", "pairs", "resolution", "known", "sense_radius", "yardstick", "planners"}
    heading = "`qnav evaluate --json`"
    assert set(out["planners"]["astar"]) == _documented(heading, "always")
    assert set(out["planners"]["rule"]) == _documented(heading, "always", "learned")


def test_train_prints_the_documented_keys_of_q_learning_alone(capsys, tmp_path: Path):
    argv = ("train", "--map", "builtin:corridor", "--episodes", "50", "--out", tmp_path / "m.npz", "--json")
    assert set(_json(capsys, *argv)) == _documented("`qnav train --json`", "always")


@pytest.mark.slow
def test_train_with_the_pipeline_and_global_local_print_their_documented_keys(capsys, tmp_path: Path):
    model = tmp_path / "m.npz"
    argv = ("train", "--map", "builtin:corridor", "--episodes", "300", "--hybrid", "--cycles", "1")
    out = _json(capsys, *argv, "--out", model, "--json")
    assert set(out) == _documented("`qnav train --json`", "always", "pipeline")
    gl = _json(capsys, *PLAN, "--planner", "global-local", "--model", "builtin:general")
    assert set(gl) == _documented("`qnav plan --json`", "always", "learned", "global-local")


def test_scen_maps_and_generate_print_their_documented_keys(capsys, tmp_path: Path):
    scen = _json(capsys, "scen", "builtin:arena", "--json")
    assert set(scen) == _documented("`qnav scen --json`", "always")
    maps = _json(capsys, "maps", "--json")
    assert all(set(m) == _documented("`qnav maps --json`", "always") for m in maps)
    made = _json(
        capsys, "generate", "rooms", "--size", "24x24", "--seed", "1", "--out", tmp_path / "r.map", "--json"
    )
    assert set(made) == _documented("`qnav generate --json`", "always")


def test_every_key_table_has_a_when_and_a_meaning():
    for heading in ("plan", "evaluate", "train", "scen", "maps", "generate"):
        rows = table_rows(section(CLI_DOC, f"`qnav {heading} --json`"))
        assert rows, heading
        assert all(len(r) == 3 and r[1] and r[2] for r in rows), heading

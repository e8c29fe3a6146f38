"""``qnav demo``: the default run keeps its promises; quick runs check the folders it writes into
(a new one, an empty one, its own again, one it did not make) and a map with no stored start and
goal.

Every run here is a whole demo (tens of seconds), so a test makes as few runs as its checks need:
one run into an empty folder is also the first of the two that show a second run into the
demo's own folder gives the same figures."""

from __future__ import annotations

import json

import pytest

from .cli_helpers import PNG_SIGNATURE, write

QUICK_DEMO = ("--episodes", "3000", "--pairs", "5", "--cycles", "2")
DEMO_FILES = (
    "paths.png",
    "curves.png",
    "curves-paper-setting.png",
    "hybrid.gif",
    "model.npz",
    "metrics.json",
)


def _check_demo_output(folder) -> dict:  # type: ignore[no-untyped-def]
    assert (folder / "paths.png").read_bytes()[:8] == PNG_SIGNATURE
    assert (folder / "curves.png").read_bytes()[:8] == PNG_SIGNATURE
    assert (folder / "hybrid.gif").read_bytes()[:6] == b"GIF89a"
    assert all((folder / name).is_file() for name in DEMO_FILES)
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["planners"]["astar"]["success"] is True
    for key in ("planners", "agreement", "episodes", "states", "training_collisions"):
        assert key in metrics
    assert set(metrics["planners"]) == {"hybrid", "qlearning", "ann", "astar"}
    assert set(metrics["agreement"]) == {"paper", "backprop"}
    return metrics


@pytest.mark.slow
def test_the_default_demo_meets_its_promises(tmp_path, qnav):
    """The full default pipeline on the paper's map, into a folder it makes: zero collisions, the
    hybrid arrives, and its path is no longer than the ANN-only planner's."""
    out = tmp_path / "demo"
    run = qnav("demo", "--out", out)
    assert run.code == 0, run.err
    metrics = _check_demo_output(out)
    assert metrics["map"] == "paper-20x20"
    assert metrics["training_collisions"] == 0
    assert metrics["paper_setting"]["converged"] is True
    hybrid, ann = metrics["planners"]["hybrid"], metrics["planners"]["ann"]
    assert hybrid["success"] and hybrid["collisions"] == 0
    assert ann["success"] and hybrid["length"] <= ann["length"] + 1e-9
    assert all(p["collisions"] == 0 for p in metrics["evaluation"]["planners"].values())
    assert "paper (Dubey et al. 2012)" in run.out and "83" in run.out and "1021" in run.out


@pytest.mark.slow
def test_demo_into_an_empty_folder_then_again_into_its_own_with_the_same_figures(tmp_path, qnav):
    """Two runs: the first into a folder that exists and is empty (no ``--force`` needed), the
    second into that folder again, now the demo's own, giving the same figures."""
    out = tmp_path / "demo"
    out.mkdir()
    first = qnav("demo", "--out", out, *QUICK_DEMO)
    assert first.code == 0, first.err
    metrics = _check_demo_output(out)
    again = qnav("demo", "--out", out, "--json", *QUICK_DEMO)
    assert again.code == 0, again.err
    second = json.loads(again.out)
    for key in ("episodes", "states", "start", "goal"):
        assert second[key] == metrics[key]
    for name in ("hybrid", "qlearning", "ann", "astar"):
        assert second["planners"][name]["path"] == metrics["planners"][name]["path"]
    assert _check_demo_output(out) == second


@pytest.mark.slow
def test_demo_refuses_a_folder_it_did_not_make(tmp_path, qnav):
    out = tmp_path / "mine"
    out.mkdir()
    keep = write(out, "thesis.tex", "do not touch")
    run = qnav("demo", "--out", out, *QUICK_DEMO)
    assert run.code == 2 and len(run.err.splitlines()) == 1
    assert "--out" in run.err and "--force" in run.err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]
    assert qnav("demo", "--out", out, "--force", *QUICK_DEMO).code == 0
    _check_demo_output(out)
    assert keep.read_text() == "do not touch"


@pytest.mark.slow
def test_demo_on_a_map_without_a_stored_start_and_goal(tmp_path, qnav):
    run = qnav("demo", "--map", "builtin:arena", "--out", tmp_path / "d", "--json", *QUICK_DEMO)
    assert run.code == 0, run.err
    metrics = json.loads(run.out)
    assert metrics["map"] == "arena" and all(isinstance(v, int) for v in metrics["start"])
    _check_demo_output(tmp_path / "d")

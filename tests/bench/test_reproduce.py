"""The reproduction report: each paper claim beside a measured figure and a plain verdict."""

from __future__ import annotations

from qnav.report.reproduce import claims, render


def _rows(seeds, lengths):  # type: ignore[no-untyped-def]
    """Rows for pair 0 (the paper's query) and pair 1, per planner and seed."""
    rows = []
    for s in seeds:
        for planner, (l0, l1) in lengths.items():
            for pair, length in ((0, l0), (1, l1)):
                rows.append(
                    {
                        "planner": planner,
                        "seed": s,
                        "pair": pair,
                        "success": int(length is not None),
                        "length": length,
                        "length_ratio": None if length is None else length / 10.0,
                    }
                )
    return rows


def _records(seeds, episodes=2000, states=1300, collisions=0, converged=True):  # type: ignore[no-untyped-def]
    return [
        {
            "status": "done",
            "seed": s,
            "map": "paper-20x20",
            "regime": "self",
            "training": {
                "episodes": episodes,
                "converged": converged,
                "states": states,
                "training_collisions": collisions,
                "agreement_paper": 0.36,
                "agreement_backprop": 0.52,
            },
        }
        for s in seeds
    ]


def test_claims_report_what_was_measured_and_say_where_the_paper_is_not_reached():
    seeds = [0, 1, 2]
    rows = _rows(
        seeds, {"hybrid": (12.0, 13.0), "ann": (15.0, 14.0), "qlearning": (14.0, 16.0), "astar": (10.0, 10.0)}
    )
    found = {c.paper: c for c in claims(rows, _records(seeds))}
    assert found["83"].reached.startswith("no") and "2000" in found["83"].qnav
    assert found["1021"].reached.startswith("no") and "1300" in found["1021"].qnav
    assert found["77%"].reached == "no" and "36.0" in found["77%"].qnav
    assert found["shorter"].reached == "yes" and "shorter in 3 of 3 seeds" in found["shorter"].qnav
    assert found["0"].reached == "yes"
    assert found["better"].reached == "yes"


def test_verdicts_turn_when_the_measurements_do():
    seeds = [0, 1]
    rows = _rows(
        seeds, {"hybrid": (16.0, 15.0), "ann": (15.0, 14.0), "qlearning": (14.0, 12.0), "astar": (10.0, 10.0)}
    )
    found = {c.paper: c for c in claims(rows, _records(seeds, episodes=90, states=1000, collisions=3))}
    assert found["83"].reached == "yes" and found["1021"].reached == "yes"  # within 20%
    assert found["0"].reached == "no" and "6 collisions in 2 runs" in found["0"].qnav
    assert found["shorter"].reached == "no"
    assert found["better"].reached == "no"
    text = render(list(found.values()), "OUT")
    assert text.startswith("# Reproducing") and "`qnav bench reproduce --out OUT`" in text
    assert text.count("\n| ") == 1 + len(found)  # the header, then one row per claim


def test_the_shipped_report_is_in_the_repository_and_current_in_form():
    from pathlib import Path

    report = Path(__file__).resolve().parents[2] / "docs" / "reproduction" / "REPRODUCTION.md"
    text = report.read_text()
    for figure in ("83", "1021", "77%"):
        assert f"| {figure} |" in text
    assert "Where qnav does not reach the paper" in text

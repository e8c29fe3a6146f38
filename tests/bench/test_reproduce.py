"""The reproduction report: each paper claim beside a measured figure and a plain verdict."""

from __future__ import annotations

import pytest

from qnav.bench.stats import Interval
from qnav.cli.main import main
from qnav.report.reproduce import OVERLAP, at_least, claims, near, own_claims, render, versus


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
                # the commonest action's share on the same fitted states, per seed
                "agreement_majority": (0.36, 0.37, 0.38)[s % 3],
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
    assert found["83"].reached.startswith("no [") and "2000" in found["83"].qnav
    assert found["1021"].reached.startswith("no [") and "1300" in found["1021"].qnav
    assert found["77%"].reached.startswith("paper rule no [") and "36.0" in found["77%"].qnav
    assert found["shorter"].reached.startswith("yes: ") and "shorter in 3 of 3 seeds" in found["shorter"].qnav
    assert found["0"].reached == "yes"
    assert found["better"].reached.startswith("yes: ")
    assert "n=3" in found["better"].qnav and "n=3 and 3" in found["better"].reached


def test_verdicts_turn_when_the_measurements_do():
    seeds = [0, 1, 2]
    rows = _rows(
        seeds, {"hybrid": (16.0, 15.0), "ann": (15.0, 14.0), "qlearning": (14.0, 12.0), "astar": (10.0, 10.0)}
    )
    found = {c.paper: c for c in claims(rows, _records(seeds, episodes=90, states=1000, collisions=3))}
    assert found["83"].reached.startswith("yes [") and found["1021"].reached.startswith("yes [")
    assert found["0"].reached == "no" and "9 collisions in 3 runs" in found["0"].qnav
    assert found["shorter"].reached.startswith("no: ")
    assert found["better"].reached.startswith("no: ")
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


def _spread_rows(hybrid_ratios, q_ratios):  # type: ignore[no-untyped-def]
    """One successful pair per planner and seed, with the given length ratios."""
    rows = []
    for s, (h, q) in enumerate(zip(hybrid_ratios, q_ratios, strict=True)):
        for planner, ratio in (("hybrid", h), ("qlearning", q), ("ann", 2.0), ("astar", 1.0)):
            rows.append(
                {
                    "planner": planner,
                    "seed": s,
                    "pair": 0,
                    "success": 1,
                    "length": 10 * ratio,
                    "length_ratio": ratio,
                }
            )
    return rows


def test_better_with_overlapping_intervals_is_not_yes_and_with_separated_ones_is():
    # hybrid shorter on average, but one seed reverses it: the t-intervals overlap
    overlap = _spread_rows([1.60, 1.55, 1.75, 1.58, 1.62], [1.74, 1.70, 1.62, 1.85, 1.79])
    better = {c.paper: c for c in claims(overlap, _records(range(5)))}["better"]
    assert better.reached.startswith(OVERLAP) and not better.reached.startswith("yes")
    assert "n=5 and 5" in better.reached and "t-interval" in better.qnav
    apart = _spread_rows([1.60, 1.55, 1.62, 1.58, 1.61], [1.84, 1.80, 1.82, 1.85, 1.79])
    assert {c.paper: c for c in claims(apart, _records(range(5)))}["better"].reached.startswith("yes: ")
    worse = _spread_rows([1.84, 1.80, 1.82, 1.85, 1.79], [1.60, 1.55, 1.62, 1.58, 1.61])
    assert {c.paper: c for c in claims(worse, _records(range(5)))}["better"].reached.startswith("no: ")


def test_verdict_helpers_need_separation():
    a, b = Interval(1.6, 1.5, 1.7, 5, "t"), Interval(1.8, 1.75, 1.85, 5, "t")
    assert versus(a, b, ".2f", lower_is_better=True).startswith("yes [1.50-1.70 vs 1.75-1.85, n=5 and 5]")
    assert versus(a, b, ".2f").startswith("no [")
    assert versus(a, Interval(1.65, 1.55, 1.75, 5, "t"), ".2f").startswith(OVERLAP)
    assert versus(Interval(1.0, 1.0, 1.0, 1, "single"), b, ".2f").startswith("not shown (fewer than 3 seeds)")
    assert near(Interval(90, 85, 95, 5, "t"), 83, ".0f").startswith("yes [")
    assert near(Interval(2000, 1600, 3000, 5, "t"), 83, ".0f").startswith("no [")
    assert near(Interval(95, 70, 120, 5, "t"), 83, ".0f").startswith("not shown")
    assert at_least(Interval(80, 78, 82, 5, "t"), 77, ".1f").startswith("yes [")
    assert at_least(Interval(76, 70, 82, 5, "t"), 77, ".1f").startswith("not shown")
    assert at_least(Interval(36, 33, 39, 5, "t"), 77, ".1f").startswith("no [")


def test_own_claims_state_the_measured_epsilon_factor_and_the_majority_baseline():
    runs = [
        {
            "seed": s,
            "epsilon": 0.2,
            "episodes": e,
            "converged": True,
            "paper_epsilon": 1.0,
            "paper_episodes": p,
            "paper_converged": True,
            "paper_cap": 100_000,
            "majority_share": m,
        }
        for s, (e, p, m) in enumerate([(2000, 16000, 0.36), (2500, 18000, 0.37), (1800, 15000, 0.38)])
    ]
    eps, net = own_claims(runs, _records(range(3)))
    assert eps.reached.startswith("yes [") and "epsilon 0.2" in eps.claim
    factor = (16000 / 2000 + 18000 / 2500 + 15000 / 1800) / 3
    assert f"{factor:.1f}x (95% t-interval" in eps.qnav
    # the paper rule's 36% against the commonest action's 37%: not shown; backprop's 52%: yes
    assert net.reached.startswith("paper rule not shown (intervals overlap)") or net.reached.startswith(
        "paper rule no"
    )
    assert "backprop yes [" in net.reached
    text = render(
        claims(
            _rows(
                [0, 1, 2],
                {
                    "hybrid": (12.0, 13.0),
                    "ann": (15.0, 14.0),
                    "qlearning": (14.0, 16.0),
                    "astar": (10.0, 10.0),
                },
            ),
            _records(range(3)),
        ),
        "OUT",
        [eps, net],
    )
    assert "| qnav claims |" in text and "aliasing" not in text and "heading" not in text
    assert f"{factor:.1f}x" in text


@pytest.mark.slow
def test_reproduce_takes_over_another_suites_folder_only_with_force(tmp_path, capsys):
    """The refusal names ``--force``, and ``bench reproduce`` has it, as ``bench suite`` does."""
    out = tmp_path / "results"
    assert main(["-q", "bench", "suite", "--suite", "smoke", "--out", str(out), "--backend", "serial"]) == 0
    capsys.readouterr()
    assert main(["-q", "bench", "reproduce", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--force" in err and "smoke" in err
    assert main(["-q", "bench", "reproduce", "--out", str(out), "--force"]) == 0
    assert (out / "REPRODUCTION.md").is_file() and (out / "claims.json").is_file()

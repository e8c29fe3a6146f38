"""The unknown suite's report (qnav.report.unknown): its figures against numbers computed here
from results.csv, the targets' margins, the floor verdict's rule, and missing planners."""

from __future__ import annotations

import csv
import statistics
from pathlib import Path
from typing import Any

import pytest
from scipy.stats import binomtest

from qnav.bench.suite import load_suite, parse_suite, run_suite
from qnav.bench.suite.rows import ROW_FIELDS, csv_text, read_rows
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.report.suite import write_report
from qnav.report.unknown import map_infos, report
from qnav.world.builtin import builtin_names

TINY = """
name = "tiny-unknown"
seeds = [0]
planners = ["astar", "dstar-lite", "astar-replan", "global-local", "global-rule"]
report = "unknown"

[[regimes]]
name = "general"
kind = "model"
model = "builtin:general"

[[maps]]
map = "builtin:ten-by-ten"
known = "sensed"
pairs = 3

[[maps]]
map = "builtin:empty-16-16"
label = "empty-moving"
known = "sensed"
pairs = 2
obstacles = { count = 3, period = 3, kind = "walk" }
"""

#: A suite whose maps the constructed rows below name: one sensed still, one walking known.
BUILT = """
name = "built"
planners = ["astar", "dstar-lite", "astar-replan", "global-local", "global-rule"]
[[maps]]
map = "builtin:four-rooms"
label = "rooms-s"
known = "sensed"
[[maps]]
map = "builtin:four-rooms"
label = "rooms-w"
obstacles = { count = 4, period = 3, kind = "walk" }
"""


def _table_row(text: str, *first: str) -> list[str]:
    """The cells of the markdown row whose first cells are ``first``."""
    head = "| " + " | ".join(first) + " |"
    line = next(ln for ln in text.splitlines() if ln.startswith(head))
    return [c.strip() for c in line.strip("|").split("|")]


def _section(text: str, title: str) -> str:
    """The text of the ``## title...`` section."""
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else None]


def test_the_report_of_a_tiny_run_matches_results_csv(tmp_path: Path) -> None:
    suite = parse_suite(TINY, str(tmp_path / "tiny.toml"))
    out = tmp_path / "out"
    assert not run_suite(suite, out, backend="serial").failed
    assert write_report(suite, out) == [out / "unknown.md"]
    text = (out / "unknown.md").read_text()
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    regime = {"ten-by-ten-sensed": "still sensed", "empty-moving": "walking sensed"}
    # pooled: each planner's plans, successes and share seen
    for label, name in regime.items():
        for planner in {r["planner"] for r in rows if r["map"] == label}:
            own = [r for r in rows if r["map"] == label and r["planner"] == planner]
            wins = sum(r["success"] == "1" for r in own)
            cells = _table_row(_section(text, "Per regime"), name, planner)
            assert cells[2] == str(len(own)) and cells[3].startswith(f"{100 * wins / len(own):.1f}% [")
            if planner != "astar":
                seen = 100 * statistics.mean(float(r["seen"]) for r in own)
                assert cells[8] == f"{seen:.0f}%"

    def quotient(label: str, mine: str, peer: str) -> tuple[float, int]:
        def solved(p: str) -> dict[str, float]:
            return {
                r["pair"]: float(r["length_ratio"])
                for r in rows
                if r["map"] == label and r["planner"] == p and r["success"] == "1"
            }

        a, b = solved(mine), solved(peer)
        both = sorted(set(a) & set(b))
        return statistics.median(a[k] for k in both) / statistics.median(b[k] for k in both), len(both)

    q, n = quotient("ten-by-ten-sensed", "global-local", "dstar-lite")
    cells = _table_row(_section(text, "The targets"), "ten-by-ten")
    assert f"({q:.2f}x on {n} pairs)" in cells[2] and cells[2].startswith("met" if q <= 1.05 else "missed")
    q, n = quotient("empty-moving", "global-local", "astar-replan")
    cells = _table_row(_section(text, "The targets"), "empty-16-16")
    assert f"({q:.2f}x on {n} pairs)" in cells[3]
    ds = [r for r in rows if r["map"] == "ten-by-ten-sensed" and r["planner"] == "dstar-lite"]
    wins = sum(r["success"] == "1" for r in ds)
    assert _table_row(_section(text, "The targets"), "ten-by-ten")[3].endswith(f"({wins}/{len(ds)})")
    assert "| open |" in _section(text, "Learning against the floor")


@pytest.mark.slow  # the CLI draws the suite's figures too: seconds
def test_the_cli_writes_unknown_md_beside_the_figures(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    suite_file = tmp_path / "tiny.toml"
    suite_file.write_text(TINY)
    out = tmp_path / "out"
    assert main(["bench", "suite", "--suite", str(suite_file), "--out", str(out), "--backend", "serial"]) == 0
    assert "unknown.md" in capsys.readouterr().out
    assert (out / "unknown.md").read_text().startswith("# Unknown terrain")


def _row(label: str, planner: str, pair: int, ratio: float | None, **extra: Any) -> dict[str, Any]:
    """A result row of pair ``pair`` (optimum 10 cells) solved with ``ratio`` (``None``: failed)."""
    row: dict[str, Any] = dict.fromkeys(ROW_FIELDS, 0)
    row |= {"map": label, "regime": "general", "planner": planner, "pair": pair, "reason": None}
    row |= {"success": int(ratio is not None), "astar_length": 10.0, "seconds": 0.001}
    row |= {"length": None if ratio is None else 10.0 * ratio, "length_ratio": ratio}
    return row | extra


def _report_of(rows: list[dict[str, Any]], tmp_path: Path, suite: str = BUILT) -> str:
    """The report of ``rows`` written to a results.csv and read back, as the suite does."""
    path = tmp_path / "results.csv"
    path.write_text(csv_text(rows))
    return report(read_rows(path), parse_suite(suite, "built.toml").maps)


def test_a_missed_target_says_by_how_much(tmp_path: Path) -> None:
    rows = []
    for pair in range(200):
        # global-local: 197 of 200 solved (98.5%), 1.10 x D* Lite's 1.00 on the pairs both solved
        # and twice as long on pair 0, which D* Lite failed: the same pairs leave it out.
        gl = None if pair in (1, 2, 3) else (2.2 if pair == 0 else 1.1)
        rows.append(_row("rooms-s", "global-local", pair, gl, seconds=0.004, seen=0.3))
        rows.append(_row("rooms-s", "dstar-lite", pair, None if pair == 0 else 1.0, seen=0.3))
        rows.append(_row("rooms-w", "global-local", pair, 1.2, collisions=int(pair < 2), waits=0))
        rows.append(_row("rooms-w", "astar-replan", pair, 1.25, waits=0))
    text = _section(_report_of(rows, tmp_path), "The targets")
    assert _table_row(text, "four-rooms")[1:] == [
        "missed by 1.0 pts (98.5%)",
        "missed by 0.05 (1.10x on 196 pairs)",
        "missed by 1 (199/200)",
        "missed by 1.00 (4.00x)",
    ]
    walking = text[text.index("walking known, per map") :]
    assert _table_row(walking, "four-rooms")[1:] == [
        "met (100.0%)",
        "missed by 2 (2 collisions)",
        "met (0.96x on 200 pairs)",
    ]
    assert _table_row(text[text.index("still sensed, per kind") :], "rooms")[1] == "missed by 1.0 pts (98.5%)"


def test_impossible_pairs_are_left_out_of_the_walking_success_and_counted(tmp_path: Path) -> None:
    # 20 walking pairs: global-local fails 4, three of them proven impossible.
    rows = []
    for pair in range(20):
        failed, shut = pair < 4, int(pair < 3)
        rows.append(_row("rooms-w", "global-local", pair, None if failed else 1.0, impossible=shut, waits=0))
        rows.append(_row("rooms-w", "astar-replan", pair, None if failed else 1.0, impossible=shut, waits=0))
    walking = _section(_report_of(rows, tmp_path), "The targets")
    walking = walking[walking.index("walking known, per map") :]
    cell = _table_row(walking, "four-rooms")[1]
    assert cell == "missed by 4.9 pts (94.1%); 3 of 20 pairs impossible, 80.0% of all"
    for r in rows:
        r["impossible"] = 0
    walking = _section(_report_of(rows, tmp_path), "The targets")
    assert _table_row(walking[walking.index("walking known, per map") :], "four-rooms")[1] == (
        "missed by 19.0 pts (80.0%)"
    )


def _floor_rows(n: int, mine: list[float | None], floor: list[float | None]) -> list[dict[str, Any]]:
    """``n`` sensed plans of each planner, plan ``k`` solved with ratio ``mine[k]``, ``floor[k]``."""
    return [
        _row("rooms-s", p, k, ratios[k], seen=0.2)
        for p, ratios in (("global-local", mine), ("global-rule", floor))
        for k in range(n)
    ]


def _solved(n: int, won: int, ratio: float = 1.0) -> list[float | None]:
    return [ratio if k < won else None for k in range(n)]


def _wilson(won: int, n: int) -> tuple[float, float]:
    ci = binomtest(won, n).proportion_ci(0.95, method="wilson")
    return ci.low, ci.high


SPREAD = [1.0 + k / 20 for k in range(20)]  # medians 1.475, intervals about 0.2 wide


@pytest.mark.parametrize(
    ("mine", "floor", "verdict"),
    [
        (_solved(20, 18), _solved(20, 16), "open"),  # +10 points, but the intervals overlap
        (_solved(400, 380), _solved(400, 320), "yes"),  # +15 points, intervals apart
        (_solved(400, 330), _solved(400, 320), "open"),  # +2.5 points, intervals overlap
        (SPREAD, [v + 0.06 for v in SPREAD], "open"),  # 0.06 shorter, intervals overlap
        (_solved(20, 20, 1.0), _solved(20, 20, 1.2), "yes"),  # 0.2 shorter, intervals apart
    ],
)
def test_learning_beats_the_floor_only_by_the_margin_with_intervals_apart(
    tmp_path: Path, mine: list[float | None], floor: list[float | None], verdict: str
) -> None:
    n = len(mine)
    text = _section(_report_of(_floor_rows(n, mine, floor), tmp_path), "Learning against the floor")
    assert _table_row(text, "rooms")[3] == verdict
    won = [sum(v is not None for v in ratios) for ratios in (mine, floor)]
    if won[0] != won[1]:  # the premise of the success cases, from the Wilson intervals themselves
        apart = _wilson(won[0], n)[0] > _wilson(won[1], n)[1]
        assert apart == (verdict == "yes")
    assert "at least 5 points higher" in text and "do not overlap" in text


def test_a_planner_missing_from_results_csv_is_named_not_a_traceback(tmp_path: Path) -> None:
    rows = [_row("rooms-s", p, k, 1.0, seen=0.2) for p in ("global-local", "astar") for k in range(5)]
    text = _report_of(rows, tmp_path)
    assert "Not in results.csv: global-rule, dstar-lite, astar-replan" in text
    assert "global-rule: not in results.csv, so no verdict." in _section(text, "Learning against")
    targets = _table_row(_section(text, "The targets"), "four-rooms")
    assert targets[1] == "met (100.0%)" and targets[2:] == ["n/a: dstar-lite did not run here"] * 3
    assert "n/a: dstar-lite did not run here: nothing to compare." in _section(text, "Beyond")
    assert "walking known: no maps in this regime" in text
    with pytest.raises(ArgumentError, match=r"results.csv: map\(s\) elsewhere are not maps of the suite"):
        _report_of([_row("elsewhere", "astar", 0, 1.0)], tmp_path)


def test_the_shipped_suite_asks_for_the_report_and_its_maps_pool_by_source() -> None:
    suite = load_suite("unknown")
    assert suite.report == "unknown"
    infos = map_infos(suite.maps)
    regimes = {i.regime for i in infos.values()}
    assert regimes == {"still known", "still sensed", "walking known", "walking sensed"}
    bases = {i.base for i in infos.values()}
    assert set(builtin_names()) < bases and "random-48x48" in bases
    assert all(sum(i.base == b for i in infos.values()) == 4 for b in bases)
    # the kind follows the map, not its label: "empty-room-moving-sensed" is an open map
    assert infos["empty-room-moving-sensed"].kind == "open" and infos["maze-48x48-sensed"].kind == "maze"
    assert "other" not in {i.kind for i in infos.values()}

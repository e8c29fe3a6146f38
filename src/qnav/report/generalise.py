"""The generalise suite's tables: one policy on maps it never saw, against A* and against the
goal-seeking rule, with intervals and the targets they are held to.

Read from a suite's ``results.csv`` (one row a plan). Per map and planner, pooled over seeds and
pairs: the success rate with its Wilson score interval (``scipy.stats.binomtest``) and the
median length ratio to A* over the solved pairs with a seeded percentile bootstrap interval of the
median (``scipy.stats.bootstrap``), both 95%. Per map kind, the learned hybrid against the
``rule`` planner: "yes" when its success is at least :data:`BEAT_POINTS` higher or its median
ratio at least :data:`BEAT_RATIO` lower *and* the two intervals of that figure do not overlap;
"below the margin" when it is better with intervals apart but by less; "no" when the rule is
better with intervals apart; "open" when every interval overlaps.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats as sps

LEVEL = 0.95
#: The issue's targets: global-local everywhere, the hybrid on the random fields it never saw.
GLOBAL_LOCAL_SUCCESS, GLOBAL_LOCAL_RATIO = 0.995, 1.10
HYBRID_SUCCESS, HYBRID_RATIO = 0.90, 1.20
#: How much the hybrid must beat the rule by: points of success, or median length ratio.
BEAT_POINTS, BEAT_RATIO = 0.10, 0.15

#: The kind of each shipped map (generated maps are named ``KIND-WxH...``).
SHIPPED_KINDS = {
    "empty-room": "open",
    "empty-16-16": "open",
    "empty-32-32": "open",
    "arena": "open",
    "ten-by-ten": "open",
    "paper-20x20": "random",
    "random-32-32-10": "random",
    "random-64-64-20": "random",
    "u-trap": "rooms",
    "four-rooms": "rooms",
    "room-32-32-4": "rooms",
    "small-maze": "maze",
    "maze-32-32-2": "maze",
    "maze512-32-9": "maze",
    "corridor": "corridors",
    "warehouse-10-20-10-2-1": "corridors",
    "turtlebot3-world": "ros",
    "depot": "ros",
}
GENERATED_KINDS = ("random", "rooms", "maze", "corridors", "hall")


def map_kind(label: str) -> str:
    """The kind of a suite map label: a shipped map's from :data:`SHIPPED_KINDS`, a generated
    map's from its name (``rooms-64x64`` is ``rooms``), else ``other``."""
    if label in SHIPPED_KINDS:
        return SHIPPED_KINDS[label]
    head = label.split("-", 1)[0]
    return head if head in GENERATED_KINDS else "other"


@dataclass(frozen=True)
class Figure:
    """A planner's figures on a set of plans: success ``rate`` in ``[lo, hi]`` of ``plans``, the
    median length ratio ``ratio`` in ``[ratio_lo, ratio_hi]`` over the solved ones (NaN if none),
    and the collisions."""

    plans: int
    rate: float
    lo: float
    hi: float
    ratio: float
    ratio_lo: float
    ratio_hi: float
    collisions: int

    def cell(self) -> str:
        ratio = (
            "-" if math.isnan(self.ratio) else f"{self.ratio:.2f} [{self.ratio_lo:.2f}, {self.ratio_hi:.2f}]"
        )
        return f"{100 * self.rate:.1f}% [{100 * self.lo:.0f}, {100 * self.hi:.0f}] / {ratio}"


def figure(rows: Sequence[dict[str, Any]], seed: int = 0) -> Figure:
    """The :class:`Figure` of result rows (``success``, ``length_ratio``, ``collisions``, as
    :func:`~qnav.bench.suite.rows.read_rows` reads them)."""
    n = len(rows)
    wins = sum(bool(r["success"]) for r in rows)
    ci = sps.binomtest(wins, n).proportion_ci(LEVEL, method="wilson") if n else None
    ratios = np.array([r["length_ratio"] for r in rows if r["success"] and r["length_ratio"] is not None])
    if ratios.size >= 2 and np.ptp(ratios) > 0:
        boot = sps.bootstrap(
            (ratios,),
            np.median,
            confidence_level=LEVEL,
            method="percentile",
            random_state=seed,
            n_resamples=2000,
        )
        rlo, rhi = float(boot.confidence_interval.low), float(boot.confidence_interval.high)
    else:
        rlo = rhi = float(ratios[0]) if ratios.size else math.nan
    return Figure(
        n,
        wins / n if n else math.nan,
        float(ci.low) if ci else math.nan,
        float(ci.high) if ci else math.nan,
        float(np.median(ratios)) if ratios.size else math.nan,
        rlo,
        rhi,
        sum(r["collisions"] or 0 for r in rows),
    )


def group_rows(rows: Iterable[dict[str, Any]], key) -> dict[tuple[str, ...], list[dict[str, Any]]]:  # type: ignore[no-untyped-def]
    """``rows`` by ``key(row)`` (a tuple), each group in the rows' order."""
    out: dict[tuple[str, ...], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        out[key(r)].append(r)
    return out


def beats(hybrid: Figure, rule: Figure, points: float = BEAT_POINTS, ratio: float = BEAT_RATIO) -> str:
    """``yes`` / ``below the margin`` / ``no`` / ``open``: does ``hybrid`` beat ``rule`` by the
    margin (module docstring; ``points`` of success as a fraction, ``ratio`` of median ratio)?"""
    success_apart = hybrid.lo > rule.hi
    ratio_apart = hybrid.ratio_hi < rule.ratio_lo
    if (success_apart and hybrid.rate - rule.rate >= points) or (
        ratio_apart and rule.ratio - hybrid.ratio >= ratio
    ):
        return "yes"
    if success_apart or ratio_apart:
        return "below the margin"
    if hybrid.hi < rule.lo or hybrid.ratio_lo > rule.ratio_hi:
        return "no"
    return "open"


def tables(
    rows: Sequence[dict[str, Any]], planners: Sequence[str] = ("hybrid", "global-local", "rule")
) -> str:
    """The markdown tables: per map (success [95%] / median ratio [95%] per planner, and whether
    the targets hold), then per map kind the hybrid against the rule."""
    by_map = group_rows(rows, lambda r: (r["map"], r["planner"]))
    maps = list(dict.fromkeys(r["map"] for r in rows))
    present = [p for p in planners if any((m, p) in by_map for m in maps)]
    head = ["map", "kind", *present, "targets"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in maps:
        kind = map_kind(m)
        figs = {p: figure(by_map[(m, p)]) for p in present if (m, p) in by_map}
        lines.append(
            "| "
            + " | ".join(
                [m, kind, *(figs[p].cell() if p in figs else "-" for p in present), _targets(kind, figs)]
            )
            + " |"
        )
    out = [
        "success [95% Wilson] / median length ratio to A* [95% bootstrap], pooled over seeds and pairs",
        "",
        *lines,
    ]
    if "hybrid" in present and "rule" in present:
        by_kind = group_rows(rows, lambda r: (map_kind(r["map"]), r["planner"]))
        kinds = list(dict.fromkeys(map_kind(m) for m in maps))
        out += [
            "",
            f"hybrid against the rule, per map kind (beats: +{100 * BEAT_POINTS:.0f} points of success or "
            f"-{BEAT_RATIO} of median ratio, intervals apart)",
            "",
            "| kind | hybrid | rule | beats |",
            "|---|---|---|---|",
        ]
        for k in kinds:
            h, r = figure(by_kind[(k, "hybrid")]), figure(by_kind[(k, "rule")])
            out.append(f"| {k} | {h.cell()} | {r.cell()} | {beats(h, r)} |")
    return "\n".join(out) + "\n"


def _targets(kind: str, figs: dict[str, Figure]) -> str:
    """The targets a map's figures are held to, each ``ok`` or how far off."""
    notes = []
    gl = figs.get("global-local")
    if gl is not None:
        notes.append(_check("global-local", gl, GLOBAL_LOCAL_SUCCESS, GLOBAL_LOCAL_RATIO))
    hy = figs.get("hybrid")
    if hy is not None and kind == "random":
        notes.append(_check("hybrid", hy, HYBRID_SUCCESS, HYBRID_RATIO))
    if any(f.collisions for f in figs.values()):
        notes.append("COLLISIONS")
    return "; ".join(notes)


def _check(name: str, f: Figure, success: float, ratio: float) -> str:
    off = []
    if f.rate < success:
        off.append(f"success {100 * (f.rate - success):+.1f} pts")
    if not f.ratio <= ratio:
        off.append(f"ratio {f.ratio - ratio:+.2f}")
    return f"{name} ok" if not off else f"{name} " + ", ".join(off)


def draw_kinds(
    rows: Sequence[dict[str, Any]], path: Path, planners: Sequence[str] = ("hybrid", "global-local", "rule")
) -> Path:
    """The picture of :func:`tables`' per-kind figures (:func:`qnav.plot.generalise.plot_kinds`)
    into ``path`` (a PNG; replaced: it is part of the suite's results folder)."""
    from qnav.plot.figure import save_figure
    from qnav.plot.generalise import plot_kinds

    by_kind = group_rows(rows, lambda r: (map_kind(r["map"]), r["planner"]))
    kinds = list(dict.fromkeys(map_kind(r["map"]) for r in rows))
    success: dict[str, dict[str, tuple[float, float, float]]] = {k: {} for k in kinds}
    ratio: dict[str, dict[str, tuple[float, float, float]]] = {k: {} for k in kinds}
    for k in kinds:
        for p in planners:
            if (k, p) in by_kind:
                f = figure(by_kind[(k, p)])
                success[k][p] = (f.rate, f.lo, f.hi)
                ratio[k][p] = (f.ratio, f.ratio_lo, f.ratio_hi)
    targets = [("global-local", GLOBAL_LOCAL_SUCCESS, GLOBAL_LOCAL_RATIO)]
    return save_figure(plot_kinds(success, ratio, targets), path, force=True)

"""The ``unknown`` suite's report (issue 19): each planner with the map known or sensed, still or
among moving obstacles; the issue's targets, met or missed by how much; learning against its
floor; and where the learned planner's paths are shorter than D* Lite's.

Read from a suite's ``results.csv`` (one row a plan, :func:`~qnav.bench.suite.rows.read_rows`)
and the suite's map entries, which give each map's regime (``known``; still or the obstacles'
kind) and its kind. The intervals are :mod:`qnav.report.generalise`'s (:func:`figure`): Wilson
for success, a seeded percentile bootstrap for the median, both 95%. Length ratios are to the
true map's A* optimum (among obstacles the static map's). "Same pairs" compares two planners on
the plans both solved: the same map, model regime, seed and pair of the same run.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from qnav.bench.suite import MapSpec
from qnav.errors import ArgumentError
from qnav.report.generalise import beats, figure, group_rows, map_kind
from qnav.world.generators.registry import parse_kind_spec

Rows = Sequence[dict[str, Any]]

#: The issue's targets with the map sensed (still): global-local's success, its median length
#: ratio over D* Lite's on the same pairs, its time per plan over D* Lite's.
SENSED_SUCCESS, SENSED_LENGTH, SENSED_TIME = 0.995, 1.05, 3.0
#: Among walking obstacles: global-local's success, its median over astar-replan's (same pairs).
WALK_SUCCESS, WALK_LENGTH = 0.99, 1.0
#: Learning against the floor: points of success (a fraction) or of median length ratio.
FLOOR_POINTS, FLOOR_RATIO = 0.05, 0.05
LEARNED, FLOOR, CLASSIC, REPLAN = "global-local", "global-rule", "dstar-lite", "astar-replan"
#: The word for a regime's motion: the obstacles' kind, or none.
MOTION = {None: "still", "walk": "walking", "blink": "blinking", "patrol": "patrolling", "mixed": "moving"}
NA = "-"


@dataclass(frozen=True)
class MapInfo:
    """What the report needs of one suite map: ``base`` (its name across regimes: the file
    stem, ``KIND-WxH`` or ``random-WxH-D``), ``kind`` (:func:`~qnav.report.generalise.map_kind`'s),
    ``known`` (``full`` or ``sensed``) and ``motion`` (the obstacles' kind; ``None``: still)."""

    base: str
    kind: str
    known: str
    motion: str | None

    @property
    def regime(self) -> str:
        """``still known``, ``still sensed``, ``walking known``, ``walking sensed``, ..."""
        return f"{MOTION.get(self.motion, self.motion)} {'known' if self.known == 'full' else 'sensed'}"

    @property
    def order(self) -> tuple[bool, bool, str, bool]:
        """Still first, then walking, then other motions; known before sensed."""
        return (
            self.motion is not None,
            self.motion not in (None, "walk"),
            str(self.motion),
            self.known != "full",
        )


def map_infos(maps: Sequence[MapSpec]) -> dict[str, MapInfo]:
    """Each map label's :class:`MapInfo`. Two maps of one regime from the same source keep their
    labels as ``base``, so no row of a per-map table pools two maps."""
    infos = {}
    for m in maps:
        base, kind = _source(m)
        infos[m.label] = MapInfo(
            base, kind, m.knowledge[0], None if m.obstacles is None else m.obstacles.kind
        )
    clash = Counter((i.base, i.regime) for i in infos.values())
    return {k: i if clash[(i.base, i.regime)] == 1 else replace(i, base=k) for k, i in infos.items()}


def _source(m: MapSpec) -> tuple[str, str]:
    """A map entry's source name and kind."""
    if m.generate is not None:
        kind, w, h, params = parse_kind_spec(m.generate)
        return f"{kind}-{w}x{h}" + "".join(f"-{k}{v}" for k, v in sorted(params.items())), kind
    if m.random_size is not None:
        return f"random-{m.random_size}-{m.random_density:g}", "random"
    stem = str(m.map).removeprefix("builtin:").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    return stem, map_kind(stem)


def report(rows: Rows, maps: Sequence[MapSpec]) -> str:
    """The markdown of ``unknown.md``: the five sections below, for each model regime of ``rows``
    (the ``regime`` column). A planner without rows is named, and each figure that needs it says
    so. Raises :class:`~qnav.errors.ArgumentError` for rows of maps the suite does not have."""
    infos = map_infos(maps)
    stray = sorted({r["map"] for r in rows} - set(infos))
    if stray:
        raise ArgumentError(f"results.csv: map(s) {', '.join(stray[:5])} are not maps of the suite")
    if not rows:
        raise ArgumentError("results.csv: no rows to report")
    present = {r["planner"] for r in rows}
    out = [
        "# Unknown terrain: what each planner does with the map known or sensed, still or moving",
        "",
        "Written by `qnav bench suite` (`qnav.report.unknown`) from `results.csv`. Length ratios are "
        "to the true map's A* optimum (among obstacles the static map's), over the solved plans; "
        "`astar` is that yardstick, planned on the true map whatever the robot knows. *Same pairs*: "
        "two planners compared on the plans both solved (same map, seed and pair, same run).",
    ]
    missing = [p for p in (LEARNED, FLOOR, CLASSIC, REPLAN) if p not in present]
    if missing:
        out += ["", f"Not in results.csv: {', '.join(missing)}; the figures that need them say so."]
    models = list(dict.fromkeys(r["regime"] for r in rows))
    for model in models:
        own = [r for r in rows if r["regime"] == model]
        if len(models) > 1:
            out += ["", f"# Model regime {model}"]
        for section in SECTIONS:
            out += ["", section(own, infos)]
    return "\n".join(out).rstrip() + "\n"


def _regimes(rows: Rows, infos: dict[str, MapInfo]) -> list[tuple[str, list[dict[str, Any]]]]:
    """``rows`` by regime, in :attr:`MapInfo.order`."""
    first = {}
    for r in rows:
        first.setdefault(infos[r["map"]].regime, infos[r["map"]].order)
    by = group_rows(rows, lambda r: (infos[r["map"]].regime,))
    return [(name, by[(name,)]) for name in sorted(first, key=first.__getitem__)]


def _by_planner(rows: Rows) -> dict[str, list[dict[str, Any]]]:
    """``rows`` by planner, in the order the planners first appear."""
    return {k[0]: v for k, v in group_rows(rows, lambda r: (r["planner"],)).items()}


def _mean(rows: Rows, key: str, scale: float = 1.0) -> float | None:
    """The mean of column ``key`` over the rows that have it (``None``: none has)."""
    vals = [r[key] for r in rows if r.get(key) is not None]
    return scale * float(np.mean(vals)) if vals else None


def _median(values: Sequence[float]) -> float | None:
    return float(np.median(values)) if len(values) else None


def _average(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if len(values) else None


def _ratios(rows: Rows) -> list[float]:
    """The length ratios of the solved plans."""
    return [r["length_ratio"] for r in rows if r["success"] and r["length_ratio"] is not None]


def _fmt(value: float | None, spec: str) -> str:
    return NA if value is None or math.isnan(value) else format(value, spec)


def same_pairs(a: Rows, b: Rows) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """The plans of ``a`` and ``b`` on the same pairs (map, model regime, seed, pair) that both
    solved with a length ratio, as ``(row of a, row of b)``."""

    def key(r: dict[str, Any]) -> tuple[Any, ...]:
        return (r["map"], r["regime"], r["seed"], r["pair"])

    solved = {key(r): r for r in b if r["success"] and r["length_ratio"] is not None}
    return [
        (r, solved[key(r)]) for r in a if r["success"] and r["length_ratio"] is not None and key(r) in solved
    ]


def pooled(rows: Rows, infos: dict[str, MapInfo]) -> str:
    """Per regime, pooled over its maps: each planner's success [95%], mean and median [95%]
    length ratio, ms per plan, mean replans and (sensed) mean share of the free cells seen."""
    lines = [
        "## Per regime, pooled over maps",
        "",
        "success [95% Wilson]; mean and median [95% bootstrap] length ratio; ms per plan (mean wall "
        "time); mean replans; mean share of the true map's free cells seen (sensed regimes)",
        "",
        "| regime | planner | plans | success | mean ratio | median ratio | ms per plan | replans | seen |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for regime, own in _regimes(rows, infos):
        for planner, prs in _by_planner(own).items():
            f = figure(prs)
            median = NA if math.isnan(f.ratio) else f"{f.ratio:.3f} [{f.ratio_lo:.3f}, {f.ratio_hi:.3f}]"
            seen = _mean(prs, "seen", 100.0) if regime.endswith("sensed") else None
            cells = [
                regime,
                planner,
                str(f.plans),
                f"{100 * f.rate:.1f}% [{100 * f.lo:.1f}, {100 * f.hi:.1f}]",
                _fmt(_average(_ratios(prs)), ".3f"),
                median,
                _fmt(_mean(prs, "seconds", 1000.0), ".1f"),
                _fmt(_mean(prs, "replans"), ".1f"),
                _fmt(seen, ".0f") + ("%" if seen is not None else ""),
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _cell(rows: Rows, moving: bool, sensed: bool) -> str:
    """``success / median ratio / ms per plan / mean replans [/ collisions] [/ seen]``."""
    rate = sum(bool(r["success"]) for r in rows) / len(rows)
    parts = [
        f"{100 * rate:.0f}%",
        _fmt(_median(_ratios(rows)), ".2f"),
        _fmt(_mean(rows, "seconds", 1000.0), ".1f"),
        _fmt(_mean(rows, "replans"), ".1f"),
    ]
    if moving:
        parts.append(str(sum(r["collisions"] or 0 for r in rows)))
    if sensed:
        seen = _mean(rows, "seen", 100.0)
        parts.append(NA if seen is None else f"{seen:.0f}%")
    return " / ".join(parts)


def per_map(rows: Rows, infos: dict[str, MapInfo]) -> str:
    """One table per regime: a row per map, a cell per planner (:func:`_cell`)."""
    out = ["## Per map and regime"]
    for regime, own in _regimes(rows, infos):
        moving, sensed = not regime.startswith("still"), regime.endswith("sensed")
        what = "success / median ratio / ms per plan / mean replans" + (" / collisions" * moving)
        planners = list(_by_planner(own))
        by = group_rows(own, lambda r: (infos[r["map"]].base, r["planner"]))
        out += [
            "",
            f"{regime}: {what}{' / share seen' * sensed} (`-`: none)",
            "",
            "| map | " + " | ".join(planners) + " |",
            "|---|" + "---|" * len(planners),
        ]
        for base in dict.fromkeys(infos[r["map"]].base for r in own):
            cells = [_cell(by[(base, p)], moving, sensed) if (base, p) in by else NA for p in planners]
            out.append(f"| {base} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def _missing(*pairs: tuple[str, Rows]) -> str | None:
    """``n/a: NAME did not run here`` for the first of ``(name, rows)`` without rows, else ``None``."""
    return next((f"n/a: {name} did not run here" for name, prs in pairs if not prs), None)


def at_least(value: float, goal: float, unit: str = " pts", scale: float = 100.0, spec: str = ".1f") -> str:
    """``met (VALUE)`` or ``missed by GAP (VALUE)``, the gap in ``unit`` after ``scale``."""
    shown = f"{scale * value:{spec}}{'%' if unit == ' pts' else ''}"
    return f"met ({shown})" if value >= goal else f"missed by {scale * (goal - value):{spec}}{unit} ({shown})"


def at_most(value: float, goal: float, what: str) -> str:
    """``met (VALUE WHAT)`` or ``missed by GAP (VALUE WHAT)``, two decimals."""
    return (
        f"met ({value:.2f}{what})" if value <= goal else f"missed by {value - goal:.2f} ({value:.2f}{what})"
    )


def success_check(rows: Rows, goal: float) -> str:
    """``rows``' success against ``goal`` (a fraction)."""
    return _missing((LEARNED, rows)) or at_least(sum(bool(r["success"]) for r in rows) / len(rows), goal)


def length_check(mine: Rows, peer_name: str, peer: Rows, goal: float) -> str:
    """global-local's median length ratio over the peer's, on the same pairs, against ``goal``."""
    gone = _missing((LEARNED, mine), (peer_name, peer))
    if gone:
        return gone
    both = same_pairs(mine, peer)
    if not both:
        return "n/a: no pair both solved"
    quotient = float(
        np.median([a["length_ratio"] for a, _ in both]) / np.median([b["length_ratio"] for _, b in both])
    )
    return at_most(quotient, goal, f"x on {len(both)} pairs")


def reach_check(rows: Rows) -> str:
    """D* Lite's failures on the joined pairs (A* found a path on the true map)."""
    joined = [r for r in rows if r["astar_length"] is not None]
    if not joined:
        return _missing((CLASSIC, rows)) or "n/a: no joined pair"
    won = sum(bool(r["success"]) for r in joined)
    tally = f"{won}/{len(joined)}"
    return f"met ({tally})" if won == len(joined) else f"missed by {len(joined) - won} ({tally})"


def time_check(mine: Rows, peer: Rows, goal: float) -> str:
    """global-local's mean time per plan over D* Lite's against ``goal``."""
    gone = _missing((LEARNED, mine), (CLASSIC, peer))
    peer_ms = _mean(peer, "seconds") or 0.0
    if gone or peer_ms <= 0:
        return gone or "n/a: dstar-lite took no time"
    return at_most((_mean(mine, "seconds") or 0.0) / peer_ms, goal, "x")


def possible_success_check(rows: Rows, goal: float) -> str:
    """``rows``' success against ``goal`` on the pairs not proven impossible (the ``impossible``
    column), with how many were and the success over all of them."""
    gone = _missing((LEARNED, rows))
    if gone:
        return gone
    possible = [r for r in rows if not r.get("impossible")]
    out = len(rows) - len(possible)
    if not possible:
        return f"n/a: all {len(rows)} pairs proven impossible"
    text = at_least(sum(bool(r["success"]) for r in possible) / len(possible), goal)
    if not out:
        return text
    everywhere = 100 * sum(bool(r["success"]) for r in rows) / len(rows)
    return f"{text}; {out} of {len(rows)} pairs impossible, {everywhere:.1f}% of all"


def collision_check(rows: Rows) -> str:
    hits = sum(r["collisions"] or 0 for r in rows)
    return _missing((LEARNED, rows)) or ("met (0)" if hits == 0 else f"missed by {hits} ({hits} collisions)")


def sensed_checks(rows: Rows) -> list[str]:
    """The still-sensed targets of ``rows`` (one map, or one kind's maps)."""
    by = _by_planner(rows)
    gl, ds = by.get(LEARNED, []), by.get(CLASSIC, [])
    return [
        success_check(gl, SENSED_SUCCESS),
        length_check(gl, CLASSIC, ds, SENSED_LENGTH),
        reach_check(ds),
        time_check(gl, ds, SENSED_TIME),
    ]


def walking_checks(rows: Rows) -> list[str]:
    """The walking-obstacle targets of ``rows``."""
    by = _by_planner(rows)
    gl = by.get(LEARNED, [])
    return [
        possible_success_check(gl, WALK_SUCCESS),
        collision_check(gl),
        length_check(gl, REPLAN, by.get(REPLAN, []), WALK_LENGTH),
    ]


SENSED_HEAD = [
    f"{LEARNED} success >= {100 * SENSED_SUCCESS:g}%",
    f"{LEARNED} median <= {SENSED_LENGTH} x {CLASSIC}'s, same pairs",
    f"{CLASSIC} reaches every joined goal",
    f"{LEARNED} ms per plan <= {SENSED_TIME:g} x {CLASSIC}'s",
]
WALK_HEAD = [
    f"{LEARNED} success >= {100 * WALK_SUCCESS:g}% on the pairs not proven impossible",
    f"{LEARNED} collisions = 0",
    f"{LEARNED} median <= {REPLAN}'s, same pairs",
]


def targets(rows: Rows, infos: dict[str, MapInfo]) -> str:
    """The issue's targets per map and per map kind, each met or missed by how much."""
    out = [
        "## The targets",
        "",
        "Each: `met (figure)` or `missed by GAP (figure)`; success gaps in points, length and time "
        "as the quotient of the two planners' figures (length: medians of the ratio over the same pairs). "
        "Among walking obstacles a pair is *impossible* when one obstacle alone keeps every robot from "
        "the goal for ever, whatever its draws (`qnav.evaluate.feasibility`: a walker pacing the only "
        "one-cell corridor); the success target leaves those out and the cell says how many there were.",
    ]
    groups = [
        ("still sensed", lambda i: i.known == "sensed" and i.motion is None, SENSED_HEAD, sensed_checks),
        ("walking known", lambda i: i.known == "full" and i.motion == "walk", WALK_HEAD, walking_checks),
        ("walking sensed", lambda i: i.known == "sensed" and i.motion == "walk", WALK_HEAD, walking_checks),
    ]
    tally: Counter[str] = Counter()
    for name, chosen, head, checks in groups:
        own = [r for r in rows if chosen(infos[r["map"]])]
        if not own:
            out += ["", f"{name}: no maps in this regime, no targets checked."]
            continue
        for by_what, key in (
            ("map", lambda r: infos[r["map"]].base),
            ("kind", lambda r: infos[r["map"]].kind),
        ):
            out += ["", f"{name}, per {by_what}:", "", f"| {by_what} | " + " | ".join(head) + " |"]
            out.append("|---|" + "---|" * len(head))
            for k, grp in group_rows(own, lambda r, key=key: (key(r),)).items():  # type: ignore[misc]
                cells = checks(grp)
                tally.update(c.split(" ", 1)[0].rstrip(":") for c in cells)
                out.append(f"| {k[0]} | " + " | ".join(cells) + " |")
    counts = f"{tally['met']} met, {tally['missed']} missed, {tally['n/a']} n/a"
    out += ["", f"Checks, per map and per kind: {counts}."]
    return "\n".join(out)


def floor(rows: Rows, infos: dict[str, MapInfo]) -> str:
    """Per regime and map kind, global-local against global-rule and the verdict."""
    out = [
        f"## Learning against the floor: {LEARNED} against {FLOOR}",
        "",
        f'Per map kind, success [95% Wilson] / median length ratio [95% bootstrap]. "yes" when {LEARNED}\'s '
        f"success is at least {100 * FLOOR_POINTS:g} points higher or its median length ratio at least "
        f"{FLOOR_RATIO:g} lower than {FLOOR}'s *and* the two 95% intervals of that figure do not overlap; "
        '"below the margin" when it is better with the intervals apart but by less; "no" when '
        f'{FLOOR} is better with the intervals apart; "open" when every interval overlaps.',
    ]
    absent = [p for p in (LEARNED, FLOOR) if not any(r["planner"] == p for r in rows)]
    if absent:
        return "\n".join([*out, "", f"{' and '.join(absent)}: not in results.csv, so no verdict."])
    for regime, own in _regimes(rows, infos):
        by = group_rows(own, lambda r: (infos[r["map"]].kind, r["planner"]))
        kinds = [
            k
            for k in dict.fromkeys(infos[r["map"]].kind for r in own)
            if (k, LEARNED) in by and (k, FLOOR) in by
        ]
        if not kinds:
            continue
        out += [
            "",
            f"{regime}:",
            "",
            f"| kind | {LEARNED} | {FLOOR} | learning beats the floor |",
            "|---|---|---|---|",
        ]
        for k in kinds:
            mine, base = figure(by[(k, LEARNED)]), figure(by[(k, FLOOR)])
            out.append(
                f"| {k} | {mine.cell()} | {base.cell()} | {beats(mine, base, FLOOR_POINTS, FLOOR_RATIO)} |"
            )
    return "\n".join(out)


def beyond(rows: Rows, infos: dict[str, MapInfo]) -> str:
    """Per map kind, still and sensed: on how many pairs global-local's path is shorter than
    D* Lite's, and the median quotient of their lengths there and over every pair both solved."""
    out = [
        f"## Beyond: where {LEARNED}'s paths are shorter than {CLASSIC}'s (still, sensed)",
        "",
        f"Per map kind, over the pairs both solved: on how many {LEARNED}'s path is shorter (longer) "
        f"than {CLASSIC}'s, and the median quotient of the two lengths ({LEARNED} / {CLASSIC}).",
        "",
    ]
    own = [r for r in rows if infos[r["map"]].known == "sensed" and infos[r["map"]].motion is None]
    by = group_rows(own, lambda r: (infos[r["map"]].kind, r["planner"]))
    kinds = list(dict.fromkeys(infos[r["map"]].kind for r in own))
    planners = _by_planner(own)
    gone = (
        _missing(*((p, planners.get(p, [])) for p in (LEARNED, CLASSIC)))
        if own
        else "n/a: no still sensed maps"
    )
    if gone or not kinds:
        return "\n".join([*out, f"{gone}: nothing to compare."])
    out += [
        f"| kind | pairs both solved | {LEARNED} shorter | median quotient on those | "
        f"{LEARNED} longer | median quotient, every pair |",
        "|---|---|---|---|---|---|",
    ]
    for k in kinds:
        both = same_pairs(by.get((k, LEARNED), []), by.get((k, CLASSIC), []))
        q = [a["length"] / b["length"] for a, b in both if b["length"]]
        shorter = [v for v in q if v < 1 - 1e-9]
        longer = sum(v > 1 + 1e-9 for v in q)
        cells = [
            str(len(both)),
            str(len(shorter)),
            _fmt(_median(shorter), ".3f"),
            str(longer),
            _fmt(_median(q), ".3f"),
        ]
        out.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(out)


#: The sections of :func:`report`, in order.
SECTIONS: tuple[Callable[[Rows, dict[str, MapInfo]], str], ...] = (pooled, per_map, targets, floor, beyond)

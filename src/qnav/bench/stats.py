"""Statistics of a suite's result rows: per regime, map and planner, with 95% intervals over seeds.

The length ratio to A* is averaged over a planner's successful plans, and the success rate over
all its plans, first per seed: each seed's figure is one sample, so an interval says how much the
figure moves from one training run to the next. :func:`mean_interval` is the one place that
decides how an interval is made from those samples:

- 2 samples (below ``INTERVAL_MIN``): no interval, method ``"too few"`` (NaN ends; the table
  says ``n<3: none``): two seeds' t-interval spans some nine times their spread;
- ``INTERVAL_MIN`` to ``BOOTSTRAP_MIN - 1`` samples (a suite's usual 3-5 seeds): Student's t-interval of the
  mean, ``mean +- t.ppf((1 + level) / 2, n - 1) * s / sqrt(n)`` (``scipy.stats.t``). A bootstrap
  resamples only the few values it has, so with five seeds its interval is too narrow;
- ``BOOTSTRAP_MIN`` samples or more: ``scipy.stats.bootstrap`` of the mean, seeded, by BCa
  (bias-corrected and accelerated): it corrects the percentile interval for the skew and bias of
  the resampled means, which bounded figures such as success rates near 1 have; where BCa is
  undefined (a degenerate jackknife) the percentile interval is used and the method says so;
- every interval is clipped to its quantity's range: a success rate's [0, 1], a ratio's [0, inf);
- one sample: the value itself, method ``"single"`` (no spread is measured, and a verdict
  treats it as unknown); no sample: NaN, method ``"none"``.

Every interval carries its ``n`` and its method, and the table prints ``n`` beside it.

Who decided a learned planner's steps (``decisions``, shares) and the shield's vetoes
(``shield_vetoes``: count and share) are pooled over the steps of all its plans, solved or not.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as sps

from qnav.planners.registry import planner_names
from qnav.planners.result import Decisions

LEVEL = 0.95
#: From this many samples on, intervals come from the bootstrap; below, from Student's t.
BOOTSTRAP_MIN = 20
#: Fewer samples than this give no interval (``method="too few"``): a t-interval of two seeds
#: spans several times their spread (t = 12.7 at 95%), e.g. "2.327 [-4.672, 9.327]".
INTERVAL_MIN = 3
BOOTSTRAP_RESAMPLES = 2000
#: Planners that need no trained model (no training figures in their entries, no generalisation
#: gap), by the registry's ``needs_model`` flag.
_UNTRAINED = planner_names(needs_model=False)


@dataclass(frozen=True)
class Interval:
    """A mean and its ``level`` confidence interval ``[lo, hi]`` from ``n`` samples.

    ``method`` is ``"t"``, ``"bootstrap-bca"``, ``"bootstrap-percentile"``, ``"single"``,
    ``"too few"`` (fewer than :data:`INTERVAL_MIN` samples: ends NaN) or ``"none"`` (see the
    module docstring).
    """

    mean: float
    lo: float
    hi: float
    n: int
    method: str
    level: float = LEVEL

    @property
    def known(self) -> bool:
        """True when the interval measures a spread: two samples or more, finite ends."""
        return self.n >= 2 and math.isfinite(self.lo) and math.isfinite(self.hi)

    def pair(self) -> tuple[float, float]:
        return (self.lo, self.hi)

    def text(self, fmt: str, unit: str = "") -> str:
        """``"1.64 (95% t-interval 1.58-1.69, n=5)"``; a single sample says ``n=1``."""
        if self.n == 0:
            return "-"
        if self.n < INTERVAL_MIN:
            return f"{self.mean:{fmt}}{unit} (n={self.n}, too few for an interval)"
        name = "t-interval" if self.method == "t" else self.method.replace("-", " ")
        return (
            f"{self.mean:{fmt}}{unit} ({100 * self.level:.0f}% {name} "
            f"{self.lo:{fmt}}-{self.hi:{fmt}}, n={self.n})"
        )


def _finite(samples: Sequence[float | None]) -> np.ndarray:
    return np.asarray([s for s in samples if s is not None and math.isfinite(s)], dtype=float)


def t_interval(samples: Sequence[float | None], level: float = LEVEL) -> Interval:
    """Student's t-interval of the mean of the finite ``samples`` (at least two)."""
    x = _finite(samples)
    if x.size < 2:
        raise ValueError(f"a t-interval needs at least 2 samples, got {x.size}")
    mean = float(x.mean())
    half = float(sps.t.ppf((1 + level) / 2, x.size - 1)) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return Interval(mean, mean - half, mean + half, int(x.size), "t", level)


def bootstrap_mean_interval(samples: Sequence[float | None], seed: int = 0, level: float = LEVEL) -> Interval:
    """``scipy.stats.bootstrap`` interval of the mean of the finite ``samples``: BCa, else the
    percentile interval where BCa is undefined; seeded, ``BOOTSTRAP_RESAMPLES`` resamples."""
    x = _finite(samples)
    if x.size < 2:
        raise ValueError(f"a bootstrap interval needs at least 2 samples, got {x.size}")
    mean = float(x.mean())
    if np.ptp(x) == 0:  # every resample has the same mean
        return Interval(mean, mean, mean, int(x.size), "bootstrap-bca", level)
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():  # scipy warns where BCa degenerates; we fall back instead
            warnings.simplefilter("ignore")
            res = sps.bootstrap(
                (x,),
                np.mean,
                n_resamples=BOOTSTRAP_RESAMPLES,
                confidence_level=level,
                method=method,
                rng=np.random.default_rng(seed),
            )
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if math.isfinite(lo) and math.isfinite(hi):
            return Interval(mean, lo, hi, int(x.size), f"bootstrap-{method.lower()}", level)
    return Interval(mean, math.nan, math.nan, int(x.size), "bootstrap-percentile", level)


def mean_interval(
    samples: Sequence[float | None],
    seed: int = 0,
    level: float = LEVEL,
    bounds: tuple[float, float] | None = None,
) -> Interval:
    """The interval of the mean of the finite ``samples``, by the rule of the module docstring:
    none below :data:`INTERVAL_MIN` samples (NaN ends), Student's t below ``BOOTSTRAP_MIN``,
    the seeded BCa bootstrap from there on. ``bounds`` clips the ends to a quantity's range (a
    success rate's [0, 1], a length ratio's [0, inf))."""
    x = _finite(samples)
    if x.size == 0:
        return Interval(math.nan, math.nan, math.nan, 0, "none", level)
    if x.size == 1:
        v = float(x[0])
        return Interval(v, v, v, 1, "single", level)
    if x.size < INTERVAL_MIN:
        return Interval(float(x.mean()), math.nan, math.nan, int(x.size), "too few", level)
    iv = t_interval(x, level) if x.size < BOOTSTRAP_MIN else bootstrap_mean_interval(x, seed, level)
    if bounds is not None:
        iv = Interval(iv.mean, max(iv.lo, bounds[0]), min(iv.hi, bounds[1]), iv.n, iv.method, level)
    return iv


def bootstrap_interval(samples: Sequence[float], seed: int = 0, level: float = LEVEL) -> tuple[float, float]:
    """The ``(lo, hi)`` bootstrap interval of the mean of ``samples`` whatever their number
    (:func:`bootstrap_mean_interval`); one sample gives that value twice, none NaN twice."""
    x = _finite(samples)
    if x.size == 0:
        return (math.nan, math.nan)
    if x.size == 1:
        return (float(x[0]), float(x[0]))
    return bootstrap_mean_interval(x, seed, level).pair()


def compare_intervals(a: Interval, b: Interval) -> int:
    """``1`` when ``a`` lies wholly above ``b``, ``-1`` wholly below, ``0`` when they overlap (or
    touch) or either is unknown (fewer than two samples)."""
    if not (a.known and b.known):
        return 0
    if a.lo > b.hi:
        return 1
    if a.hi < b.lo:
        return -1
    return 0


def _mean(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def _pooled_decisions(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Who decided the steps of ``rows`` and the shield's vetoes, pooled over all their steps
    (:meth:`~qnav.planners.result.Decisions.to_dict`)."""
    route = [r.get("decided_route") for r in rows if r.get("decided_route") is not None]
    total = Decisions(
        *(int(sum(r.get(f"decided_{k}") or 0 for r in rows)) for k in ("table", "network", "rule", "escape")),
        route=int(sum(route)) if route else None,
        vetoes=int(sum(r.get("shield_vetoes") or 0 for r in rows)),
    )
    return total.to_dict()


def _veto_cell(e: dict[str, Any]) -> str:
    share = e.get("shield_vetoes", {}).get("share")
    return "-" if share is None else f"{100 * share:.1f}%"


def summarise(
    suite: Any, rows: Sequence[dict[str, Any]], records: Sequence[dict[str, Any]]
) -> dict[str, Any]:
    """The suite's summary: one entry per (regime, map, planner), the failed jobs, and the
    generalisation gap of every non-``self`` regime against ``self`` where both ran."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[(r["regime"], r["map"], r["planner"])].append(r)
    training: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for rec in records:
        if rec.get("status") == "done" and rec.get("training"):
            training[(rec["regime"], rec["map"])].append(rec["training"])
    entries = []
    for (regime, map_name, planner), rs in sorted(groups.items()):
        by_seed: dict[int, list[dict[str, Any]]] = defaultdict(list)
        for r in rs:
            by_seed[r["seed"]].append(r)
        seed_ratio = [_mean([r["length_ratio"] for r in v if r["success"]]) for v in by_seed.values()]
        seed_success = [float(np.mean([r["success"] for r in v])) for v in by_seed.values()]
        ratios = [r["length_ratio"] for r in rs if r["success"] and r["length_ratio"] is not None]
        tr = training.get((regime, map_name), []) if planner not in _UNTRAINED else []
        success_iv = mean_interval(seed_success, bounds=(0.0, 1.0))
        ratio_iv = mean_interval(seed_ratio, bounds=(0.0, math.inf))
        entry = {
            "regime": regime,
            "map": map_name,
            "planner": planner,
            "plans": len(rs),
            "seeds": len(by_seed),
            "success_rate": float(np.mean([r["success"] for r in rs])),
            "success_ci": success_iv.pair(),
            "length_ratio_mean": float(np.mean(ratios)) if ratios else None,
            "length_ratio_median": float(np.median(ratios)) if ratios else None,
            "length_ratio_ci": ratio_iv.pair(),
            "length_ratio_ci_n": ratio_iv.n,  # seeds with a successful plan
            "ci_method": ratio_iv.method,
            "turns_mean": _mean([r["turns"] for r in rs if r["success"]]),
            "steps_mean": _mean([r["steps"] for r in rs if r["success"]]),
            "collisions": int(sum(r["collisions"] for r in rs)),
            "seconds_per_plan": float(np.mean([r["seconds"] for r in rs])),
            "training_episodes": _mean([t["episodes"] for t in tr]),
            "training_states": _mean([t["states"] for t in tr]),
            "training_converged": sum(bool(t["converged"]) for t in tr) if tr else None,
        }
        if any(r.get("replans") is not None for r in rs):  # a re-planning planner, or moving obstacles
            entry["replans_mean"] = _mean([r.get("replans") for r in rs])
        if any(r.get("seen") is not None for r in rs):  # known = "sensed"
            entry["seen_mean"] = _mean([r.get("seen") for r in rs])
        if any(r.get("decided_table") is not None for r in rs):  # a learned planner
            entry.update(_pooled_decisions(rs))
        if any(r.get("waits") is not None for r in rs):  # a map with moving obstacles
            ok = [r for r in rs if r["success"]]
            entry["moving"] = True
            entry["extra_length_mean"] = _mean([r.get("extra_length") for r in ok])
            entry["waits_mean"] = _mean([r.get("waits") for r in rs])
        entries.append(entry)
    index = {(e["regime"], e["map"], e["planner"]): e for e in entries}
    gaps = []
    for e in entries:
        if e["regime"] == "self":
            continue
        base = index.get(("self", e["map"], e["planner"]))
        if base is None or e["planner"] in _UNTRAINED:
            continue
        gaps.append(
            {
                "regime": e["regime"],
                "map": e["map"],
                "planner": e["planner"],
                "success_rate_change": e["success_rate"] - base["success_rate"],
                "length_ratio_change": None
                if e["length_ratio_mean"] is None or base["length_ratio_mean"] is None
                else e["length_ratio_mean"] - base["length_ratio_mean"],
            }
        )
    failed = [
        {"map": r["map"], "regime": r["regime"], "seed": r["seed"], "error": r["error"]}
        for r in records
        if r.get("status") == "error"
    ]
    skipped: dict[tuple[str, str], list[str]] = defaultdict(list)  # (planner, why): its maps
    for r in records:
        for planner, reason in (r.get("skipped") or {}).items():
            if r["map"] not in skipped[(planner, reason)]:
                skipped[(planner, reason)].append(r["map"])
    return {
        "suite": suite.name,
        "description": suite.description,
        "entries": entries,
        "generalisation": gaps,
        "failed_jobs": failed,
        **(
            {"skipped": [{"planner": p, "reason": why, "maps": maps} for (p, why), maps in skipped.items()]}
            if skipped
            else {}
        ),
    }


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as text tables."""

    def num(v: Any, fmt: str) -> str:
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    lines = [f"suite {summary['suite']}: {summary['description']}"]
    static = [e for e in summary["entries"] if not e.get("moving")]
    moving = [e for e in summary["entries"] if e.get("moving")]
    # A replans column only when a re-planning planner ran (other suites print as before).
    replanning = any("replans_mean" in e for e in static)
    vetoes = any("shield_vetoes" in e for e in summary["entries"])  # a learned planner ran
    # A seen column only when a robot sensed the map (known = "sensed").
    sensed = any("seen_mean" in e for e in summary["entries"])

    def seen(e: dict[str, Any]) -> str:
        v = e.get("seen_mean")
        return f" {'-' if v is None else f'{100 * v:.1f}%':>6}" if sensed else ""

    if static or not moving:
        lines.append(
            f"{'regime':10} {'map':24} {'planner':12} {'plans':>5} {'success':>7} {'len/A*':>7} "
            f"{'95% CI':>15} {'n':>2} {'median':>7} {'turns':>6} {'steps':>6} {'coll':>4} "
            + (f"{'vetoes':>6} " if vetoes else "")
            + f"{'ms/plan':>8} "
            f"{'train ep':>8} {'states':>7}"
            + (f" {'replans':>7}" if replanning else "")
            + (f" {'seen':>6}" if sensed else "")
        )
    for e in static:
        lo, hi = e["length_ratio_ci"]
        n = e.get("length_ratio_ci_n", e["seeds"])
        if e["length_ratio_mean"] is None:
            ci = "-"
        elif n < INTERVAL_MIN:
            ci = f"n<{INTERVAL_MIN}: none"
        else:
            ci = f"[{num(lo, '.3f')}, {num(hi, '.3f')}]"
        lines.append(
            f"{e['regime']:10} {e['map'][:24]:24} {e['planner']:12} {e['plans']:>5} "
            f"{100 * e['success_rate']:>6.1f}% "
            f"{num(e['length_ratio_mean'], '.3f'):>7} {ci:>15} {n:>2} "
            f"{num(e['length_ratio_median'], '.3f'):>7} "
            f"{num(e['turns_mean'], '.1f'):>6} {num(e['steps_mean'], '.1f'):>6} {e['collisions']:>4} "
            + (f"{_veto_cell(e):>6} " if vetoes else "")
            + f"{1000 * e['seconds_per_plan']:>8.2f} {num(e['training_episodes'], '.0f'):>8} "
            f"{num(e['training_states'], '.0f'):>7}"
            + (f" {num(e.get('replans_mean'), '.2f'):>7}" if replanning else "")
            + seen(e)
        )
    if static:
        lines.append(
            f"(95% CI: of the mean length ratio over n seeds' means; none below {INTERVAL_MIN} seeds, "
            f"Student's t below {BOOTSTRAP_MIN}, a seeded BCa bootstrap from there on)"
        )
    if moving:
        lines += [
            "",
            "moving obstacles (the same schedules for every planner; extra length = length - static "
            "A*, over successes):",
            f"{'regime':10} {'map':24} {'planner':12} {'runs':>5} {'success':>7} {'coll':>5} "
            + (f"{'vetoes':>6} " if vetoes else "")
            + f"{'extra len':>9} {'len/A*':>7} {'replans':>7} {'waits':>6} {'steps':>6} {'ms/run':>7}"
            + (f" {'seen':>6}" if sensed else ""),
        ]
        for e in moving:
            lines.append(
                f"{e['regime']:10} {e['map'][:24]:24} {e['planner']:12} {e['plans']:>5} "
                f"{100 * e['success_rate']:>6.1f}% {e['collisions']:>5} "
                + (f"{_veto_cell(e):>6} " if vetoes else "")
                + f"{num(e['extra_length_mean'], '.2f'):>9} {num(e['length_ratio_mean'], '.3f'):>7} "
                f"{num(e['replans_mean'], '.2f'):>7} {num(e['waits_mean'], '.2f'):>6} "
                f"{num(e['steps_mean'], '.1f'):>6} {1000 * e['seconds_per_plan']:>7.2f}" + seen(e)
            )
    if summary["generalisation"]:
        lines += [
            "",
            "generalisation (regime minus training on the test map itself):",
            f"{'regime':10} {'map':24} {'planner':12} {'success':>9} {'len/A*':>8}",
        ]
        for g in summary["generalisation"]:
            lines.append(
                f"{g['regime']:10} {g['map'][:24]:24} {g['planner']:12} "
                f"{100 * g['success_rate_change']:>+8.1f}% {num(g['length_ratio_change'], '+.3f'):>8}"
            )
    for k in summary.get("skipped", []):
        maps = ", ".join(k["maps"][:3]) + (", ..." if len(k["maps"]) > 3 else "")
        lines.append(f"skipped {k['planner']} on {len(k['maps'])} map(s) ({maps}): {k['reason']}")
    for f in summary["failed_jobs"]:
        lines.append(f"FAILED job {f['map']} / {f['regime']} / seed {f['seed']}: {f['error']}")
    return "\n".join(lines)

"""Check a planner against the optimal lengths of a MovingAI ``.scen`` file."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from qnav.planners.result import PlanResult
from qnav.world.grid import Cell
from qnav.world.movingai import ScenarioLine

Planner = Callable[[Cell, Cell], PlanResult]


@dataclass
class BucketStats:
    """Counts for one difficulty bucket of a ``.scen`` file."""

    bucket: int
    lines: int = 0
    mismatches: int = 0
    max_abs_error: float = 0.0


@dataclass
class ScenarioReport:
    """What running a ``.scen`` file found.

    ``mismatches`` lists the lines whose computed length differs from the file's by more than
    the line's tolerance (a failed plan counts as a mismatch with an infinite error).
    """

    lines: int = 0
    mismatches: list[dict[str, object]] = field(default_factory=list)
    max_abs_error: float = 0.0
    seconds: float = 0.0
    expansions: int = 0
    buckets: dict[int, BucketStats] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if every line agreed with the file."""
        return not self.mismatches

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready summary."""
        return {
            "lines": self.lines,
            "mismatches": len(self.mismatches),
            "failures": self.mismatches,
            "max_abs_error": self.max_abs_error,
            "seconds": self.seconds,
            "expansions": self.expansions,
            "buckets": {
                str(b.bucket): {
                    "lines": b.lines,
                    "mismatches": b.mismatches,
                    "max_abs_error": b.max_abs_error,
                }
                for b in sorted(self.buckets.values(), key=lambda b: b.bucket)
            },
        }


def run_scenarios(
    plan: Planner,
    lines: Sequence[ScenarioLine],
    tolerance: float | None = None,
    progress: Callable[[int], None] | None = None,
) -> ScenarioReport:
    """Plan every line with ``plan(start, goal)`` and compare lengths with the file's.

    ``tolerance`` overrides each line's own (:attr:`ScenarioLine.tolerance`); ``progress`` is
    told the lines done after each.
    """
    report = ScenarioReport()
    t0 = time.perf_counter()
    for line in lines:
        result = plan(line.start, line.goal)
        error = abs(result.length - line.optimal_length) if result.success else float("inf")
        tol = line.tolerance if tolerance is None else tolerance
        stats = report.buckets.setdefault(line.bucket, BucketStats(line.bucket))
        stats.lines += 1
        report.lines += 1
        report.expansions += result.expansions
        if result.success:
            stats.max_abs_error = max(stats.max_abs_error, error)
            report.max_abs_error = max(report.max_abs_error, error)
        if error > tol:
            stats.mismatches += 1
            report.mismatches.append(
                {
                    "line": line.line_number,
                    "start": list(line.start),
                    "goal": list(line.goal),
                    "expected": line.optimal_length,
                    "got": result.length if result.success else None,
                    "reason": result.reason,
                }
            )
        if progress is not None:
            progress(report.lines)
    report.seconds = time.perf_counter() - t0
    return report

"""The one schema of a result row (one plan, or one run among moving obstacles), its CSV text and
its parsing back.

:class:`Row` is the schema: its fields, in order, are the columns of ``results.csv`` and of every
``jobs/KEY.csv``, and their types say how a cell is read back. :class:`MovingColumns` are the extra
columns of runs among moving obstacles (``replans`` alone also for a re-planning planner on a
static map), :class:`DecisionColumns` who decided a learned planner's steps and
:class:`SensedColumns` the share of the map a robot that sensed it saw; each is written
only when some row has it, so suites without obstacles or learned planners keep their tables as
they were.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Row:
    """One row of ``results.csv``. Lengths are in cells (diagonal steps count sqrt 2), ``seconds``
    is the wall time of the plan; ``None`` is an empty cell."""

    map: str
    regime: str
    planner: str
    seed: int
    pair: int
    start_x: int
    start_y: int
    goal_x: int
    goal_y: int
    heading: int
    success: int  # 1 or 0
    length: float | None  # None when it failed
    astar_length: float | None  # the static A* optimum, None if A* found no path
    length_ratio: float | None  # length / astar_length, over successes
    turns: int
    steps: int
    collisions: int
    seconds: float
    reason: str | None  # why a plan failed

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in ROW_FIELDS}


@dataclass(frozen=True)
class MovingColumns:
    """The extra columns: re-plans, steps spent waiting, length minus the static A* optimum, and
    ``impossible``: 1 when an obstacle alone keeps every robot from the goal for ever
    (:func:`~qnav.evaluate.feasibility.blocking_obstacle`), else 0."""

    replans: int
    waits: int
    extra_length: float | None
    impossible: int = 0


@dataclass(frozen=True)
class SensedColumns:
    """The extra column of a run where the robot learned the map as it drove (``known =
    "sensed"``): the share of the true map's free cells it had sensed by the end."""

    seen: float | None


@dataclass(frozen=True)
class DecisionColumns:
    """Who decided the steps of a learned planner's plan (or ``global-local``'s), in steps: the
    Q-table, the network, the goal-seeking rule, the loop breaker's escapes and (``global-local``
    only, else ``None``) its route follower; they sum to ``steps``. ``shield_vetoes``: the steps
    whose first choice the shield refused (:class:`~qnav.planners.result.Decisions`)."""

    decided_table: int
    decided_network: int
    decided_rule: int
    decided_escape: int
    decided_route: int | None
    shield_vetoes: int


ROW_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Row))
DYNAMIC_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(MovingColumns))
DECISION_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(DecisionColumns))
SENSED_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SensedColumns))
_EXTRA_FIELDS = DYNAMIC_FIELDS + DECISION_FIELDS + SENSED_FIELDS


def _cell_type(hint: Any) -> type:
    """The type a cell holds: ``float`` for ``float | None``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if args else hint


_TYPES: dict[str, type] = {
    name: _cell_type(hint)
    for cls in (Row, MovingColumns, DecisionColumns, SensedColumns)
    for name, hint in typing.get_type_hints(cls).items()
}


def columns(rows: Sequence[dict[str, Any]]) -> tuple[str, ...]:
    """The columns of a table of ``rows``: :data:`ROW_FIELDS`, then each extra column (of
    :data:`DYNAMIC_FIELDS`, :data:`DECISION_FIELDS`, then :data:`SENSED_FIELDS`) some row has."""
    return ROW_FIELDS + tuple(f for f in _EXTRA_FIELDS if any(f in r for r in rows))


def csv_text(rows: Sequence[dict[str, Any]]) -> str:
    """``rows`` as CSV text (``None`` as an empty cell)."""
    buf = io.StringIO()
    fields = columns(rows)
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in fields})
    return buf.getvalue()


def parse_cell(key: str, value: str) -> Any:
    """One CSV cell read back by its column's type (an empty cell is ``None``)."""
    if value == "":
        return None
    kind = _TYPES.get(key, str)
    return kind(value) if kind in (int, float) else value


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of one CSV file written by :func:`csv_text`, with numbers parsed."""
    with path.open(newline="") as fh:
        return [{k: parse_cell(k, v) for k, v in r.items()} for r in csv.DictReader(fh)]

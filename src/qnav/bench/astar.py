"""``qnav bench astar``: qnav's A* against pyastar2d and scipy's Dijkstra on the same queries.

Each peer runs the same start/goal pairs (the last ``queries`` lines of each map's ``.scen``)
in the same process, interleaved round by round so that machine noise hits all alike; the
best round counts. Setup (building the planner for a map, compiling) is timed separately.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from qnav.planners.astar import AStar
from qnav.planners.dijkstra import Dijkstra
from qnav.robot.motion import path_length
from qnav.world.builtin import BUILTINS, builtin_scen_path, load_builtin
from qnav.world.grid import Cell, Grid
from qnav.world.movingai import ScenarioLine, read_scen

DEFAULT_MAPS = tuple(name for name, entry in BUILTINS.items() if entry.scen)


@dataclass
class PeerTiming:
    """One planner's figures on one map."""

    name: str
    ms_per_query: float
    setup_ms: float
    exact: int  # queries whose length matched the .scen optimum
    queries: int
    note: str = ""


@dataclass
class MapBench:
    """All planners on one map."""

    map: str
    size: str
    queries: int
    peers: list[PeerTiming] = field(default_factory=list)

    def peer(self, name: str) -> PeerTiming | None:
        return next((p for p in self.peers if p.name == name), None)


QueryFn = Callable[[Cell, Cell], float]


def _pyastar2d(grid: Grid) -> QueryFn | None:
    try:
        import pyastar2d
    except ImportError:
        return None
    weights = np.where(grid.free, 1.0, np.inf).astype(np.float32)

    def query(start: Cell, goal: Cell) -> float:
        path = pyastar2d.astar_path(weights, (start[1], start[0]), (goal[1], goal[0]), allow_diagonal=True)
        if path is None:
            return float("inf")
        return path_length([(int(c), int(r)) for r, c in path])

    return query


def _time_rounds(fn: QueryFn, lines: Sequence[ScenarioLine]) -> tuple[float, list[float]]:
    t0 = time.perf_counter()
    lengths = [fn(s.start, s.goal) for s in lines]
    return time.perf_counter() - t0, lengths


def bench_map(name: str, queries: int = 200, rounds: int = 3, peers: bool = True) -> MapBench:
    """Time every planner on the last ``queries`` lines of built-in map ``name``'s ``.scen``."""
    grid = load_builtin(name)
    scen = builtin_scen_path(name)
    assert scen is not None
    lines = read_scen(scen)[-queries:]
    contenders: list[tuple[str, Callable[[], QueryFn | None], str]] = [
        ("qnav-astar", lambda: (lambda a: lambda s, g: a.plan(s, g).length)(AStar(grid)), ""),
    ]
    if peers:
        contenders.append(
            ("pyastar2d", lambda: _pyastar2d(grid), "C++ core; cuts corners, so not octile-optimal")
        )
        contenders.append(
            (
                "scipy-dijkstra",
                lambda: (lambda d: lambda s, g: d.plan(s, g).length)(Dijkstra(grid)),
                "settles the whole map per query",
            )
        )
    built: list[tuple[str, QueryFn, float, str]] = []
    result = MapBench(name, f"{grid.width}x{grid.height}", len(lines))
    for label, make, note in contenders:
        t0 = time.perf_counter()
        fn = make()
        if fn is None:
            result.peers.append(
                PeerTiming(
                    label,
                    float("nan"),
                    0.0,
                    0,
                    len(lines),
                    "not installed: pip install 'qnav[bench]'",
                )
            )
            continue
        fn(lines[0].start, lines[0].goal)  # compile / warm caches outside the timed rounds
        built.append((label, fn, (time.perf_counter() - t0) * 1000, note))
    best = {label: float("inf") for label, *_ in built}
    exact = {label: 0 for label, *_ in built}
    for _ in range(rounds):
        for label, fn, _setup, _note in built:
            seconds, lengths = _time_rounds(fn, lines)
            best[label] = min(best[label], seconds)
            exact[label] = sum(
                abs(length - s.optimal_length) <= s.tolerance
                for length, s in zip(lengths, lines, strict=True)
            )
    for label, _fn, setup, note in built:
        result.peers.append(
            PeerTiming(label, best[label] / len(lines) * 1000, setup, exact[label], len(lines), note)
        )
    order = {label: i for i, (label, *_rest) in enumerate(contenders)}
    result.peers.sort(key=lambda p: order[p.name])
    return result


def bench_astar(
    maps: Sequence[str] = DEFAULT_MAPS,
    queries: int = 200,
    rounds: int = 3,
    progress: Callable[[str], None] | None = None,
) -> list[MapBench]:
    """:func:`bench_map` for each of ``maps``."""
    out = []
    for name in maps:
        if progress:
            progress(name)
        out.append(bench_map(name, queries, rounds))
    return out

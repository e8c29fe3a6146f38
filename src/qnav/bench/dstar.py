"""``qnav bench dstar``: D* Lite's time per sensed drive against replanning from scratch and against
python-motion-planning's D* Lite, on the same queries in the same run.

Every contender drives the same robot (:func:`qnav.planners.sensed.drive`: the map sensed through
the same window, the same turns, the same step budget) on the same seeded pairs of each map; only
the route source differs:

- ``dstar-lite``: qnav's D* Lite, repaired incrementally (:class:`~qnav.planners.sensed.DStarRoute`);
- ``astar-scratch``: qnav's A* planned from scratch on the known map whenever a sensed wall cuts
  the route (:class:`~qnav.planners.sensed.AStarRoute`);
- ``pmp-dstar-lite``: python-motion-planning 1.1's ``DStarLite`` (pure Python; its 2.x releases
  have no D* Lite), fed the same sensing: the cells the window shows blocked join its obstacle
  set, ``km`` and ``start`` move as its own mouse handler moves them, its ``updateVertex`` runs on
  each new wall's neighbours and its ``computeShortestPath`` repairs. Its route is read from its
  g values by the paper's rule (``argmin c + g``; its own ``extractPath`` takes ``argmin g`` and
  stops after 1000 cells). Its planner is built on a map one cell wider each side (its grid has a
  wall border). Being pure Python it runs on maps of at most :data:`PEER_MAX_CELLS` cells.

Times: ``drive`` is the whole run per pair, ``plan`` only the time inside the route source (the
first plan and every repair); each pair's fastest of ``rounds`` rounds counts, the contenders
taking turns on each pair. A ratio is a contender's time over ``dstar-lite``'s on the same pairs
(median over median, mean over mean): how many times longer it takes.
"""

from __future__ import annotations

import contextlib
import math
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from qnav.bench.plan import far_pairs
from qnav.planners.astar import AStar
from qnav.planners.sensed import AStarRoute, DStarRoute, RouteSource, drive
from qnav.robot.knowledge import BLOCKED, Knowledge
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.builtin import load_builtin
from qnav.world.grid import Cell

#: The maps timed by default: shipped maps of 32 to 64 cells a side. (maze512-32-9 is a choice
#: too, for a few pairs: there replanning from scratch takes some 20-40 s a drive.)
DEFAULT_MAPS = ("random-32-32-10", "room-32-32-4", "maze-32-32-2", "random-64-64-20")
#: The largest map the pure-Python peer is run on.
PEER_MAX_CELLS = 64 * 64


class _Timed:
    """A route source that keeps the time spent inside it."""

    def __init__(self, inner: RouteSource) -> None:
        self.inner, self.name, self.seconds = inner, inner.name, 0.0

    @property
    def expansions(self) -> int:
        return self.inner.expansions

    def begin(self, knowledge: Knowledge, start: Cell, goal: Cell):
        t0 = time.perf_counter()
        out = self.inner.begin(knowledge, start, goal)
        self.seconds += time.perf_counter() - t0
        return out

    def repair(self, cell: Cell, changed: np.ndarray, rest: list[Cell]):
        t0 = time.perf_counter()
        out = self.inner.repair(cell, changed, rest)
        self.seconds += time.perf_counter() - t0
        return out


class PmpRoute:
    """python-motion-planning's D* Lite as a route source (see the module docstring)."""

    name = "pmp-dstar-lite"

    def __init__(self) -> None:
        from python_motion_planning.global_planner.graph_search.d_star_lite import DStarLite
        from python_motion_planning.utils import Grid as PmpGrid

        self._cls, self._grid_cls = DStarLite, PmpGrid
        self.expansions = 0

    def begin(self, knowledge: Knowledge, start: Cell, goal: Cell) -> list[Cell] | None:
        h, w = knowledge.shape
        env = self._grid_cls(w + 2, h + 2)  # its border is a wall
        self._known = knowledge.known
        for y, x in np.argwhere(knowledge.known == BLOCKED).tolist():
            env.obstacles.add((x + 1, y + 1))
        self._p = self._cls((start[0] + 1, start[1] + 1), (goal[0] + 1, goal[1] + 1), env)
        _close_its_figure(self._p)
        self._last = self._p.start
        self._compute()
        return self._route()

    def _compute(self) -> None:
        with contextlib.suppress(ValueError):  # its queue ran empty: the goal is cut off
            self._p.computeShortestPath()
        self.expansions = len(self._p.EXPAND)

    def _route(self) -> list[Cell] | None:
        p = self._p
        node, out = p.start, [(p.start.x - 1, p.start.y - 1)]
        while node != p.goal:
            if len(out) > self._known.size or not math.isfinite(node.g):
                return None
            node = min(p.getNeighbor(node), key=lambda n: p.cost(node, n) + n.g)
            out.append((node.x - 1, node.y - 1))
        return out

    def repair(self, cell: Cell, changed: np.ndarray, rest: list[Cell]) -> list[Cell] | None:
        p, w = self._p, self._known.shape[1]
        walls = [(int(i) % w + 1, int(i) // w + 1) for i in changed if self._known.flat[i] == BLOCKED]
        if not walls:
            return rest
        p.start = p.map[(cell[0] + 1, cell[1] + 1)]
        p.km += p.h(self._last, p.start)
        self._last = p.start
        for c in walls:
            p.obstacles.add(c)
        for c in walls:
            for n in p.getNeighbor(p.map[c]):
                p.updateVertex(n)
        self._compute()
        return self._route()


def _close_its_figure(planner: object) -> None:
    """python-motion-planning's planners open a pyplot figure to draw on when made; the bench
    draws nothing, and a figure left open in the caller's pyplot would outlive the run."""
    fig = getattr(getattr(planner, "plot", None), "fig", None)
    pyplot = sys.modules.get("matplotlib.pyplot")  # pmp loaded it to make the figure; qnav never does
    if fig is not None and pyplot is not None:
        pyplot.close(fig)


def _pmp_available() -> bool:
    try:
        from python_motion_planning.global_planner.graph_search.d_star_lite import DStarLite  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass
class Contender:
    """One route source's figures on one map (times in milliseconds per pair)."""

    name: str
    pairs: int = 0
    successes: int = 0
    same_length: int = 0  # pairs driven exactly as long as dstar-lite drove them
    drive_median_ms: float = math.nan
    drive_mean_ms: float = math.nan
    plan_median_ms: float = math.nan
    plan_mean_ms: float = math.nan
    ratio_plan_median: float = math.nan  # its plan time over dstar-lite's on the same pairs
    ratio_plan_mean: float = math.nan
    ratio_drive_median: float = math.nan
    ratio_drive_mean: float = math.nan
    length_ratio_median: float = math.nan  # driven length over the true optimum
    replans_mean: float = math.nan
    note: str = ""


@dataclass
class MapDStar:
    map: str
    size: str
    pairs: int
    seed: int
    sense_radius: int
    rounds: int
    contenders: list[Contender] = field(default_factory=list)


def bench_map(
    name: str,
    pairs: int = 20,
    seed: int = 0,
    rounds: int = 3,
    radius: int = WINDOW_RADIUS,
    peers: bool = True,
) -> MapDStar:
    """Time the contenders on ``pairs`` seeded far pairs of built-in map ``name``."""
    grid = load_builtin(name)
    queries = far_pairs(grid, pairs, seed)
    astar = AStar(grid)
    optimum = [astar.plan(s, g).length for s, g, _ in queries]
    makers: list[tuple[str, Callable[[], RouteSource]]] = [
        ("dstar-lite", DStarRoute),
        ("astar-scratch", AStarRoute),
    ]
    notes = {"dstar-lite": "", "astar-scratch": "qnav A* from scratch when the route is cut"}
    if peers and grid.free.size <= PEER_MAX_CELLS and _pmp_available():
        makers.append(("pmp-dstar-lite", PmpRoute))
        notes["pmp-dstar-lite"] = "python-motion-planning 1.1, pure Python"
    out = MapDStar(name, f"{grid.width}x{grid.height}", len(queries), seed, radius, rounds)
    for (s, g, h), _ in zip(queries[:1], range(1), strict=False):  # warm-up: compile everything
        for _label, make in makers:
            drive(grid, s, g, make(), Knowledge.unseen(grid.shape, radius), h)
    drive_s = {label: [] for label, _ in makers}
    plan_s = {label: [] for label, _ in makers}
    results = {label: [] for label, _ in makers}
    for i, (s, g, h) in enumerate(queries):
        best_drive = dict.fromkeys(drive_s, math.inf)
        best_plan = dict.fromkeys(drive_s, math.inf)
        for r in range(rounds):
            for k in range(len(makers)):
                label, make = makers[(i + r + k) % len(makers)]
                source = _Timed(make())
                t0 = time.perf_counter()
                res = drive(
                    grid, s, g, source, Knowledge.unseen(grid.shape, radius), h, astar_length=optimum[i]
                )
                best_drive[label] = min(best_drive[label], time.perf_counter() - t0)
                best_plan[label] = min(best_plan[label], source.seconds)
                if r == 0:
                    results[label].append(res)
        for label in drive_s:
            drive_s[label].append(best_drive[label])
            plan_s[label].append(best_plan[label])
    ours = results["dstar-lite"]
    for label, _ in makers:
        runs = results[label]
        c = Contender(label, len(runs), sum(r.success for r in runs), note=notes[label])
        c.same_length = sum(a.success and a.length == b.length for a, b in zip(runs, ours, strict=True))
        c.drive_median_ms, c.drive_mean_ms = _ms(drive_s[label])
        c.plan_median_ms, c.plan_mean_ms = _ms(plan_s[label])
        ref_drive, ref_plan = _ms(drive_s["dstar-lite"]), _ms(plan_s["dstar-lite"])
        c.ratio_drive_median, c.ratio_drive_mean = (
            c.drive_median_ms / ref_drive[0],
            c.drive_mean_ms / ref_drive[1],
        )
        c.ratio_plan_median, c.ratio_plan_mean = c.plan_median_ms / ref_plan[0], c.plan_mean_ms / ref_plan[1]
        ratios = [r.length_ratio for r in runs if r.length_ratio is not None]
        c.length_ratio_median = statistics.median(ratios) if ratios else math.nan
        c.replans_mean = float(np.mean([r.replans for r in runs]))
        out.contenders.append(c)
    if peers and not any(label == "pmp-dstar-lite" for label, _ in makers):
        why = (
            f"not run: more than {PEER_MAX_CELLS} cells (pure Python)"
            if grid.free.size > PEER_MAX_CELLS
            else "not installed: pip install 'qnav[bench]'"
        )
        out.contenders.append(Contender("pmp-dstar-lite", note=why))
    return out


def _ms(seconds: Sequence[float]) -> tuple[float, float]:
    return 1e3 * statistics.median(seconds), 1e3 * float(np.mean(seconds))


def bench_dstar(
    maps: Sequence[str] = DEFAULT_MAPS,
    pairs: int = 20,
    seed: int = 0,
    rounds: int = 3,
    radius: int = WINDOW_RADIUS,
    progress: Callable[[str], None] | None = None,
) -> list[MapDStar]:
    """:func:`bench_map` for each of ``maps``."""
    out = []
    for name in maps:
        if progress:
            progress(name)
        out.append(bench_map(name, pairs, seed, rounds, radius))
    return out


def to_json(results: Sequence[MapDStar]) -> list[dict[str, object]]:
    """The results as JSON-ready dictionaries (NaN as ``None``)."""

    def clean(d: dict) -> dict:
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}

    return [{**asdict(m), "contenders": [clean(asdict(c)) for c in m.contenders]} for m in results]


def format_dstar(results: Sequence[MapDStar]) -> str:
    """The results as a text table, one row per map and contender."""
    lines = [
        f"{'map':16} {'size':>7} {'contender':15} {'plan ms':>9} {'x D* Lite':>9} {'drive ms':>9} "
        f"{'x D* Lite':>9} {'success':>8} {'same len':>8} {'len/opt':>7} {'replans':>7}  note"
    ]
    for m in results:
        for c in m.contenders:
            if not c.pairs:
                lines.append(f"{m.map:16} {m.size:>7} {c.name:15} {'-':>9}{'':>21}{'-':>9}{'':>41}  {c.note}")
                continue
            lines.append(
                f"{m.map:16} {m.size:>7} {c.name:15} {c.plan_median_ms:>9.2f} {c.ratio_plan_median:>8.2f}x "
                f"{c.drive_median_ms:>9.2f} {c.ratio_drive_median:>8.2f}x {c.successes:>3}/{c.pairs:<4} "
                f"{c.same_length:>3}/{c.pairs:<4} {c.length_ratio_median:>7.3f} {c.replans_mean:>7.1f}"
                f"  {c.note}"
            )
    first = results[0] if results else None
    if first is not None:
        lines.append(
            f"sensed through a {2 * first.sense_radius + 1}x{2 * first.sense_radius + 1} window; medians "
            f"over pairs, each pair's fastest of {first.rounds} rounds; x D* Lite: median over "
            "dstar-lite's median on the same pairs"
        )
    return "\n".join(lines)

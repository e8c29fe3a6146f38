"""Benchmark suites: maps x training regimes x planners x seeds, described in TOML, run resumably.

A suite file::

    name = "smoke"
    description = "seconds; used by the tests"
    seeds = [0, 1]
    planners = ["hybrid", "qlearning", "ann", "astar"]

    [[regimes]]
    name = "self"              # train on the test map itself
    kind = "self"
    episodes = 2000            # Q-learning episode cap
    start_goal = "random"
    cycles = 3                 # cap on hybrid cycles
    epochs = 300               # network training epochs

    [[regimes]]
    name = "generated"         # train on generated maps only, test on the suite's maps
    kind = "generated"
    maps = 8                   # how many random fields
    size = "20x20"
    density = 0.2
    episodes = 3000

    [[maps]]
    map = "builtin:paper-20x20"
    pairs = 20                 # seeded random start/goal pairs

    [[maps]]
    map = "builtin:arena"
    scen = "builtin"           # the map's shipped .scen (or a path); `limit` lines
    limit = 40
    # map_pair = true          # with random pairs: the map's own S and G as pair 0

    [[maps]]
    random = { size = "24x24", density = 0.25 }   # a seeded random field per seed
    pairs = 20

    [[maps]]
    map = "builtin:random-32-32-10"
    pairs = 20
    obstacles = { count = 8, period = 4, kind = "mixed", size = 2 }   # moving obstacles

A map entry with ``obstacles`` (the fields of :class:`qnav.world.obstacles.ObstacleSpec`:
``count``, ``period`` in steps, ``kind`` ``blink``/``walk``/``patrol``/``mixed``, ``size``, the
largest block side in cells, and ``placement`` ``path``/``uniform``) runs its pairs among moving
obstacles (:mod:`qnav.evaluate.dynamic`): every planner of the suite that can (``hybrid``,
``qlearning``, ``ann``, and the A* robots ``astar-replan`` and ``astar-once``) on the same
schedule per pair, drawn from the job's seed and the pair's index. Static planners (``astar``,
``dijkstra``) are skipped on such maps and the A* robots on maps without obstacles. Its rows
gain ``replans``, ``waits`` and ``extra_length`` (length minus the static A* optimum); the
printed summary gets a moving-obstacle table, and the run writes ``moving.gif`` (on the first
such map, the first seed's pair with the longest A* path, every robot side by side).

Every job has a key (map, regime, seed, and a digest of their settings); it trains once and plans
every pair with every planner,
giving one result row per plan with the key plus the planner. A finished job's rows are written
atomically to ``jobs/KEY.csv`` with its record in ``jobs/KEY.json``, so a killed run resumes
where it stopped; a job that raises is recorded with its error and the others go on.
``results.csv`` (tidy, one row per plan) and ``summary.json`` are rebuilt from the job files.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import tomllib
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.evaluate.dynamic import ALL_DYNAMIC, SEARCH_ROBOTS
from qnav.fileio import atomic_write_bytes, read_text
from qnav.world.grid import Cell, Grid
from qnav.world.obstacles import ObstacleSpec

if TYPE_CHECKING:
    from qnav.learn.model import Model

ROW_FIELDS = (
    "map",
    "regime",
    "planner",
    "seed",
    "pair",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "heading",
    "success",
    "length",
    "astar_length",
    "length_ratio",
    "turns",
    "steps",
    "collisions",
    "seconds",
    "reason",
)
#: Extra columns of the rows of maps with moving obstacles. Each is written only when some row has
#: it (a static ``global-local`` row has ``replans`` alone), so suites without obstacles keep their
#: tables as they were.
DYNAMIC_FIELDS = ("replans", "waits", "extra_length")
#: Planners on static maps whose rows also count replans.
REPLANNING = ("global-local",)


@dataclass(frozen=True)
class Regime:
    """How the model of a job is trained."""

    name: str
    kind: str = "self"  # "self" | "generated"
    episodes: int = 5000
    start_goal: str = "random"
    cycles: int = 5
    epochs: int = 300
    maps: int = 8
    size: str = "20x20"
    density: float = 0.2


@dataclass(frozen=True)
class MapSpec:
    """One test map of a suite and where its start/goal pairs come from."""

    label: str
    map: str | None = None
    random_size: str | None = None
    random_density: float = 0.2
    pairs: int = 20
    scen: str | None = None
    limit: int | None = None
    map_pair: bool = False
    obstacles: ObstacleSpec | None = None

    def planners(self, planners: Sequence[str]) -> list[str]:
        """Those of ``planners`` that run on this map: with obstacles, the ones that can drive
        among them; without, all but the A* robots that need them."""
        if self.obstacles is None:
            return [p for p in planners if p not in SEARCH_ROBOTS]
        return [p for p in planners if p in ALL_DYNAMIC]


@dataclass(frozen=True)
class Suite:
    """A parsed suite file."""

    name: str
    description: str
    seeds: tuple[int, ...]
    planners: tuple[str, ...]
    regimes: tuple[Regime, ...]
    maps: tuple[MapSpec, ...]
    source: str = ""

    def jobs(self) -> list[tuple[MapSpec, Regime, int]]:
        return [(m, r, s) for r in self.regimes for m in self.maps for s in self.seeds]


def _size(text: str, where: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ArgumentError(f"{where}: size {text!r} is not WxH") from None
    if w < 4 or h < 4:
        raise ArgumentError(f"{where}: size {text!r} must be at least 4x4")
    return w, h


def parse_suite(text: str, where: str = "<suite>") -> Suite:
    """Parse a suite's TOML text (see the module docstring)."""
    from qnav.planners.registry import ALL_PLANNERS

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ArgumentError(f"{where}: not valid TOML: {exc}") from None
    known = {"name", "description", "seeds", "planners", "regimes", "maps"}
    bad = sorted(set(data) - known)
    if bad:
        raise ArgumentError(f"{where}: unknown key(s) {', '.join(bad)}; known: {', '.join(sorted(known))}")
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ArgumentError(f"{where}: seeds must be a non-empty list of integers >= 0")
    planners = data.get("planners", ["hybrid", "qlearning", "ann", "astar"])
    names = (*ALL_PLANNERS, *SEARCH_ROBOTS)
    if not isinstance(planners, list) or not planners or any(p not in names for p in planners):
        raise ArgumentError(f"{where}: planners must be a list of {', '.join(names)}")
    regimes = []
    for i, r in enumerate(data.get("regimes", [{"name": "self"}])):
        label = f"{where}: regimes[{i}]"
        if not isinstance(r, dict) or "name" not in r:
            raise ArgumentError(f"{label}: needs a name")
        fields = {f.name for f in dataclasses.fields(Regime)}
        extra = sorted(set(r) - fields)
        if extra:
            raise ArgumentError(f"{label}: unknown key(s) {', '.join(extra)}")
        try:
            regime = Regime(**r)
        except TypeError as exc:
            raise ArgumentError(f"{label}: {exc}") from None
        if regime.kind not in ("self", "generated"):
            raise ArgumentError(f"{label}: kind must be 'self' or 'generated'")
        if min(regime.episodes, regime.cycles, regime.maps, regime.epochs) < 1 or not 0 <= regime.density < 1:
            raise ArgumentError(f"{label}: episodes, cycles, epochs, maps must be >= 1 and density in [0, 1)")
        if regime.start_goal not in ("auto", "fixed", "random"):
            raise ArgumentError(f"{label}: start_goal must be auto, fixed or random")
        _size(regime.size, label)
        regimes.append(regime)
    if len({r.name for r in regimes}) != len(regimes):
        raise ArgumentError(f"{where}: regime names must differ")
    maps = []
    for i, m in enumerate(data.get("maps", [])):
        label = f"{where}: maps[{i}]"
        if not isinstance(m, dict):
            raise ArgumentError(f"{label}: must be a table")
        extra = sorted(set(m) - {"map", "random", "pairs", "scen", "limit", "label", "map_pair", "obstacles"})
        if extra:
            raise ArgumentError(f"{label}: unknown key(s) {', '.join(extra)}")
        if ("map" in m) == ("random" in m):
            raise ArgumentError(f"{label}: give exactly one of map = ... or random = {{size, density}}")
        pairs, limit = m.get("pairs", 20), m.get("limit")
        if (
            not isinstance(pairs, int)
            or pairs < 1
            or (limit is not None and (not isinstance(limit, int) or limit < 1))
        ):
            raise ArgumentError(f"{label}: pairs and limit must be integers >= 1")
        obstacles = _obstacles(m.get("obstacles"), label)
        if "random" in m:
            rnd = m["random"]
            if not isinstance(rnd, dict) or "size" not in rnd:
                raise ArgumentError(f"{label}: random needs a size")
            _size(rnd["size"], label)
            density = float(rnd.get("density", 0.2))
            name = m.get("label", f"random-{rnd['size']}-{density:g}")
            maps.append(MapSpec(name, None, rnd["size"], density, pairs, obstacles=obstacles))
        else:
            spec = str(m["map"])
            name = m.get("label", spec.removeprefix("builtin:").rsplit("/", 1)[-1].rsplit(".", 1)[0])
            maps.append(
                MapSpec(
                    name,
                    spec,
                    None,
                    0.2,
                    pairs,
                    m.get("scen"),
                    limit,
                    bool(m.get("map_pair", False)),
                    obstacles,
                )
            )
    if not maps:
        raise ArgumentError(f"{where}: a suite needs at least one [[maps]] entry")
    if len({m.label for m in maps}) != len(maps):
        raise ArgumentError(f"{where}: map labels must differ (give label = ... to tell them apart)")
    for p in planners:
        if not any(p in m.planners([p]) for m in maps):
            need = "a map with obstacles = {...}" if p in SEARCH_ROBOTS else "a map without obstacles"
            raise ArgumentError(f"{where}: planner {p} needs {need}")
    return Suite(
        str(data.get("name", Path(where).stem)),
        str(data.get("description", "")),
        tuple(seeds),
        tuple(dict.fromkeys(planners)),
        tuple(regimes),
        tuple(maps),
        where,
    )


def _obstacles(value: object, label: str) -> ObstacleSpec | None:
    """A map entry's ``obstacles = {...}`` table as an :class:`ObstacleSpec`."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ArgumentError(f"{label}: obstacles must be a table like {{ count = 8, period = 4 }}")
    known = {f.name for f in dataclasses.fields(ObstacleSpec)}
    extra = sorted(set(value) - known)
    if extra:
        raise ArgumentError(
            f"{label}: obstacles: unknown key(s) {', '.join(extra)}; known: {', '.join(sorted(known))}"
        )
    try:
        return ObstacleSpec(**value)
    except ArgumentError as exc:
        raise ArgumentError(f"{label}: obstacles: {exc}") from None


SHIPPED = ("smoke", "paper", "movingai", "moving", "large")


def load_suite(name_or_path: str) -> Suite:
    """A shipped suite by name (``smoke``, ``paper``, ``movingai``, ``moving``, ``large``) or a
    suite file."""
    if name_or_path in SHIPPED:
        path = Path(str(resources.files("qnav") / "bench" / "suites" / f"{name_or_path}.toml"))
    else:
        path = Path(name_or_path)
        if not path.suffix:
            raise ArgumentError(
                f"--suite: {name_or_path!r} is neither a shipped suite ({', '.join(SHIPPED)}) "
                "nor a .toml file"
            )
    return parse_suite(read_text(path, error=ArgumentError), str(path))


# -- running ------------------------------------------------------------------------------------


def job_key(spec: MapSpec, regime: Regime, seed: int) -> str:
    """A file-safe key of a job: its map, regime and seed, readable, plus a digest of the map's and
    regime's full settings, so that editing a suite never reuses a result made under the old ones."""
    fields = dataclasses.asdict(spec)
    if spec.obstacles is None:  # absent, not null: the keys of suites without obstacles stay as they were
        del fields["obstacles"]
    settings = json.dumps([fields, dataclasses.asdict(regime), seed], sort_keys=True)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in f"{spec.label}__{regime.name}__s{seed}")
    return f"{safe}-{hashlib.sha1(settings.encode()).hexdigest()[:8]}"


def _test_map(spec: MapSpec, seed: int):  # type: ignore[no-untyped-def]
    from qnav.world.generators import random_field
    from qnav.world.load import load_map

    if spec.map is not None:
        return load_map(spec.map)
    w, h = _size(spec.random_size or "20x20", spec.label)
    return random_field(w, h, spec.random_density, seed=10_007 * seed + 17, single_component=True)


def _pairs(spec: MapSpec, grid, seed: int):  # type: ignore[no-untyped-def]
    from qnav.evaluate.compare import random_pairs
    from qnav.world.builtin import builtin_scen_path
    from qnav.world.movingai import check_scen_fits, read_scen

    if spec.scen is None:
        pairs = random_pairs(grid, spec.pairs, seed)
        if spec.map_pair:  # the map's own start and goal first (the paper's single query)
            if grid.start is None or grid.goal is None:
                raise ArgumentError(f"{spec.label}: map_pair = true but the map stores no start and goal")
            pairs = [(grid.start, grid.goal, int(np.random.default_rng(seed).integers(8))), *pairs]
        return pairs
    path = builtin_scen_path(spec.map) if spec.scen == "builtin" else Path(spec.scen)
    if path is None:
        raise ArgumentError(f"{spec.label}: scen = 'builtin' but {spec.map} has no shipped .scen")
    lines = read_scen(path)[: spec.limit]
    check_scen_fits(lines, grid, str(path))
    headings = np.random.default_rng(seed).integers(8, size=len(lines))
    return [(s.start, s.goal, int(h)) for s, h in zip(lines, headings, strict=True)]


def _training_maps(regime: Regime, grid, seed: int):  # type: ignore[no-untyped-def]
    from qnav.world.generators import random_field

    if regime.kind == "self":
        return [grid]
    w, h = _size(regime.size, regime.name)
    return [
        random_field(w, h, regime.density, seed=1_000_003 * seed + i, single_component=True)
        for i in range(regime.maps)
    ]


def run_job(spec: MapSpec, regime: Regime, seed: int, planners: Sequence[str]) -> dict[str, Any]:
    """Train one model and plan every pair with every planner; returns the job record with its
    rows and its training curves. Pure: the same arguments give the same result."""
    from qnav.evaluate.compare import evaluate
    from qnav.learn.hybrid import HybridConfig, run_pipeline
    from qnav.learn.network import NetworkConfig
    from qnav.learn.qlearning import QLearningConfig, TrainConfig
    from qnav.planners.registry import make_planner

    grid = _test_map(spec, seed)
    pairs = _pairs(spec, grid, seed)
    planners = spec.planners(planners)
    learned = [p for p in planners if p not in ("astar", "dijkstra", *SEARCH_ROBOTS)]
    model, training = None, {}
    curves: dict[str, list[float]] = {}
    if learned:
        config = TrainConfig(learning=QLearningConfig(episodes=regime.episodes, start_goal=regime.start_goal))
        hybrid = HybridConfig(max_cycles=regime.cycles, network=NetworkConfig(epochs=regime.epochs))
        pipeline = run_pipeline(_training_maps(regime, grid, seed), config, hybrid, seed)
        model = pipeline.model
        t = pipeline.training
        training = {
            "episodes": t.episodes,
            "converged": t.converged,
            "states": t.states,
            "training_collisions": t.training_collisions,
            "train_seconds": t.seconds,
            "agreement_paper": pipeline.agreement["paper"].train,
            "agreement_backprop": pipeline.agreement["backprop"].train,
            "cycles": len(pipeline.cycles),
        }
        curves = {k: t.stats[k].tolist() for k in ("success", "steps", "return")}
    record = {
        "status": "done",
        "map": spec.label,
        "regime": regime.name,
        "seed": seed,
        "training": training,
    }
    if spec.obstacles is not None:
        return {
            **record,
            **_moving_job_parts(spec, regime, seed, planners, grid, pairs, model),
            "curves": curves,
        }
    evaluation = evaluate(grid, [make_planner(p, model) for p in planners], pairs)
    rows = []
    for name in planners:
        for i, (res, ref, (s, g, h)) in enumerate(
            zip(evaluation.results[name], evaluation.reference, pairs, strict=True)
        ):
            ratio = res.length / ref.length if res.success and ref.success and ref.length > 0 else None
            astar = ref.length if ref.success else None
            # Only a re-planning planner has the column, so other suites' CSVs keep theirs.
            extra = {"replans": res.replans} if name in REPLANNING else {}
            rows.append(_row(spec, regime, name, seed, i, (s, g, h), res, astar, ratio, **extra))
    paths = {name: [list(c) for c in evaluation.results[name][0].cells] for name in planners}
    return {
        **record,
        "rows": rows,
        "curves": curves,
        "gallery": {"start": list(pairs[0][0]), "goal": list(pairs[0][1]), "paths": paths},
    }


def _row(
    spec: MapSpec,
    regime: Regime,
    planner: str,
    seed: int,
    pair: int,
    query: tuple[Cell, Cell, int],
    res: Any,
    astar_length: float | None,
    ratio: float | None,
    **extra: Any,
) -> dict[str, Any]:
    """One row of results.csv: one plan (or one run among moving obstacles)."""
    (sx, sy), (gx, gy), heading = query
    return {
        "map": spec.label,
        "regime": regime.name,
        "planner": planner,
        "seed": seed,
        "pair": pair,
        "start_x": sx,
        "start_y": sy,
        "goal_x": gx,
        "goal_y": gy,
        "heading": heading,
        "success": int(res.success),
        "length": res.length if res.success else None,
        "astar_length": astar_length,
        "length_ratio": ratio,
        "turns": res.turns,
        "steps": res.steps,
        "collisions": res.collisions,
        "seconds": res.seconds,
        "reason": res.reason,
        **extra,
    }


def _moving_job_parts(
    spec: MapSpec,
    regime: Regime,
    seed: int,
    planners: Sequence[str],
    grid: Grid,
    pairs: Sequence[tuple[Cell, Cell, int]],
    model: Model | None,
) -> dict[str, Any]:
    """Run ``planners`` on ``pairs`` among the moving obstacles of ``spec`` and return the parts of
    the job record they make:

    - ``rows``: one result row per planner and pair, with ``replans``, ``waits`` and
      ``extra_length``;
    - ``gallery``: every planner's cells on pair 0 (as static maps' records have it);
    - ``moving``: the run the animation shows: the pair with the longest static A* path (the
      most room for obstacles), its schedule seed, and every planner's poses and outcome.
    """
    from qnav.evaluate.dynamic import evaluate_dynamic, schedule_seed

    assert spec.obstacles is not None
    evaluation = evaluate_dynamic(grid, planners, pairs, spec.obstacles, model=model, seed=seed)
    rows = []
    for name in planners:
        for i, (res, (s, g, h)) in enumerate(zip(evaluation.results[name], pairs, strict=True)):
            ref = res.astar_length if np.isfinite(res.astar_length) else None
            extra = {"replans": res.replans, "waits": res.waits, "extra_length": res.extra_length}
            rows.append(_row(spec, regime, name, seed, i, (s, g, h), res, ref, res.length_ratio, **extra))
    first = {name: evaluation.results[name][0] for name in planners}
    refs = [r.astar_length if np.isfinite(r.astar_length) else -1.0 for r in evaluation.results[planners[0]]]
    k = int(np.argmax(refs))
    shown = {name: evaluation.results[name][k] for name in planners}
    return {
        "rows": rows,
        "gallery": {
            "start": list(pairs[0][0]),
            "goal": list(pairs[0][1]),
            "paths": {name: [list(c) for c in r.cells] for name, r in first.items()},
        },
        "moving": {
            "pair": k,
            "start": list(pairs[k][0]),
            "goal": list(pairs[k][1]),
            "heading": pairs[k][2],
            "schedule_seed": schedule_seed(seed, k),
            "poses": {name: [list(p) for p in r.poses] for name, r in shown.items()},
            "outcomes": {
                name: r.reason.split(":")[0] if r.reason else "arrived" for name, r in shown.items()
            },
        },
    }


def _csv_text(rows: Sequence[dict[str, Any]]) -> str:
    buf = io.StringIO()
    # Each extra column on its own: only the columns some row has.
    fields = ROW_FIELDS + tuple(f for f in DYNAMIC_FIELDS if any(f in r for r in rows))
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in fields})
    return buf.getvalue()


@dataclass
class SuiteRun:
    """What a run of a suite did: the jobs it ran now, skipped as finished, and that failed."""

    suite: Suite
    out: Path
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)


BACKENDS = ("local", "serial", "ray")


def _error_record(spec: MapSpec, regime: Regime, seed: int, exc: BaseException) -> dict[str, Any]:
    return {
        "status": "error",
        "map": spec.label,
        "regime": regime.name,
        "seed": seed,
        "error": f"{type(exc).__name__}: {exc}",
        "traceback": "".join(traceback.format_exception(exc, limit=5)),
    }


def _results(
    todo: list[tuple[str, MapSpec, Regime, int]],
    planners: Sequence[str],
    job: Callable[..., dict[str, Any]],
    backend: str,
    workers: int | None,
    address: str | None,
):  # -> iterator of (key, record), in completion order
    """Run the jobs on ``backend``; every job yields its record, an error record if it raised."""
    if backend == "serial" or not todo:
        for key, spec, regime, seed in todo:
            try:
                yield key, job(spec, regime, seed, planners)
            except Exception as exc:  # one job's fault is recorded; the others go on
                yield key, _error_record(spec, regime, seed, exc)
    elif backend == "local":
        import concurrent.futures as cf
        import multiprocessing
        import os

        n = workers or min(len(todo), os.cpu_count() or 1)
        # spawn, not fork: numba and BLAS threads do not survive a fork cleanly.
        with cf.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {
                pool.submit(job, spec, regime, seed, planners): (key, spec, regime, seed)
                for key, spec, regime, seed in todo
            }
            for fut in cf.as_completed(futures):
                key, spec, regime, seed = futures[fut]
                try:
                    yield key, fut.result()
                except Exception as exc:
                    yield key, _error_record(spec, regime, seed, exc)
    elif backend == "ray":
        try:
            import ray
        except ImportError:
            raise ArgumentError("--backend ray needs ray: pip install 'qnav[distributed]'") from None
        started = not ray.is_initialized()
        if started:
            ray.init(
                address=address,
                num_cpus=workers if address is None else None,
                include_dashboard=False,
                log_to_driver=False,
                ignore_reinit_error=True,
            )
        try:
            remote = ray.remote(job)
            refs = {
                remote.remote(spec, regime, seed, planners): (key, spec, regime, seed)
                for key, spec, regime, seed in todo
            }
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                key, spec, regime, seed = refs[done[0]]
                try:
                    yield key, ray.get(done[0])
                except Exception as exc:
                    yield key, _error_record(spec, regime, seed, exc)
        finally:
            if started:
                ray.shutdown()
    else:
        raise ArgumentError(f"--backend: {backend!r} is not one of {', '.join(BACKENDS)}")


def run_suite(
    suite: Suite,
    out: Path,
    progress: Callable[[str], None] | None = None,
    job: Callable[..., dict[str, Any]] = run_job,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
) -> SuiteRun:
    """Run every job of ``suite`` not finished in ``out``, then rebuild ``results.csv`` and
    ``summary.json``.

    ``backend``: ``"local"`` (a process pool of ``workers`` processes, default one per core),
    ``"serial"`` (in this process) or ``"ray"`` (a Ray cluster at ``address``, or a local Ray
    with ``workers`` CPUs). Jobs are pure, so every backend gives the same keys and results.
    """
    if backend not in BACKENDS:
        raise ArgumentError(f"--backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    jobs_dir = out / "jobs"
    jobs_dir.mkdir(parents=True, exist_ok=True)
    run = SuiteRun(suite, out)
    todo = []
    for spec, regime, seed in suite.jobs():
        key = job_key(spec, regime, seed)
        record_path = jobs_dir / f"{key}.json"
        if record_path.exists():
            try:
                if json.loads(record_path.read_text()).get("status") == "done":
                    run.skipped.append(key)
                    continue
            except (OSError, ValueError):
                pass  # a damaged record is redone
        todo.append((key, spec, regime, seed))
    for key, record in _results(todo, suite.planners, job, backend, workers, address):
        if progress:
            progress(key)
        if record.get("status") == "done":
            run.ran.append(key)
            atomic_write_bytes(jobs_dir / f"{key}.csv", _csv_text(record.pop("rows")).encode(), force=True)
        else:
            run.failed[key] = record["error"]
        # The record last: its presence is what marks the job finished.
        atomic_write_bytes(jobs_dir / f"{key}.json", (json.dumps(record) + "\n").encode(), force=True)
    order = {key: i for i, (key, *_rest) in enumerate(todo)}
    run.ran.sort(key=order.__getitem__)
    from qnav.bench.stats import summarise

    rows = collect_rows(out, suite)
    records = load_records(out, suite)
    atomic_write_bytes(out / "results.csv", _csv_text(rows).encode(), force=True)
    summary = summarise(suite, rows, records)
    atomic_write_bytes(out / "summary.json", (json.dumps(summary, indent=2) + "\n").encode(), force=True)
    write_figures(suite, summary, records, out)
    return run


def write_figures(
    suite: Suite, summary: dict[str, Any], records: Sequence[dict[str, Any]], out: Path
) -> None:
    """``summary.png`` (success and length ratio with intervals), ``gallery.png`` (each map's first
    pair, every planner) and ``curves.png`` (learning curves across seeds); with moving obstacles
    also ``moving.gif`` (:func:`write_moving_gif`)."""
    from qnav.plot.maps import save_figure
    from qnav.plot.suite import plot_gallery, plot_seed_curves, plot_summary

    save_figure(plot_summary(summary), out / "summary.png", force=True)
    first_seed = suite.seeds[0]
    specs = {m.label: m for m in suite.maps}
    items = [
        (f"{r['map']} / {r['regime']}", _test_map(specs[r["map"]], first_seed), r["gallery"])
        for r in records
        if r.get("status") == "done" and r["seed"] == first_seed and r["map"] in specs
    ]
    save_figure(plot_gallery(items), out / "gallery.png", force=True)
    save_figure(plot_seed_curves(records), out / "curves.png", force=True)
    moving = next(
        (
            r
            for r in records
            if r.get("status") == "done" and r["seed"] == first_seed and r.get("moving") and r["map"] in specs
        ),
        None,
    )
    if moving is not None:
        write_moving_gif(specs[moving["map"]], moving, out / "moving.gif")


def write_moving_gif(spec: MapSpec, record: dict[str, Any], path: Path) -> Path:
    """``moving.gif``: one pair of a job among its moving obstacles (the one with the longest static
    A* path), every robot side by side."""
    from qnav.planners.astar import AStar
    from qnav.plot.dynamic import animate_dynamic

    assert spec.obstacles is not None
    grid = _test_map(spec, record["seed"])
    m = record["moving"]
    start, goal = tuple(m["start"]), tuple(m["goal"])
    route = AStar(grid).plan(start, goal).cells
    schedule = spec.obstacles.schedule(grid, start, goal, m["schedule_seed"], route=route)
    runs = {k: [tuple(p) for p in v] for k, v in m["poses"].items()}
    return animate_dynamic(schedule, runs, path, outcomes=m.get("outcomes"), force=True)


def suite_keys(suite: Suite) -> list[str]:
    """The job keys of ``suite``, in run order."""
    return [job_key(m, r, s) for m, r, s in suite.jobs()]


def load_records(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The records of ``suite``'s jobs in ``out/jobs``, finished or failed. Files of other jobs
    (say, from before the suite was edited) are left out."""
    records = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.json"
        try:
            records.append(json.loads(p.read_text()))
        except (OSError, ValueError):
            continue
    return records


def collect_rows(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The result rows of ``suite``'s finished jobs in ``out``, with numbers parsed."""
    rows = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.csv"
        if not p.is_file():
            continue
        with p.open(newline="") as fh:
            for r in csv.DictReader(fh):
                rows.append({k: _parse(k, v) for k, v in r.items()})
    return rows


_INTS = {
    "seed",
    "pair",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "heading",
    "success",
    "turns",
    "steps",
    "collisions",
    "replans",
    "waits",
}
_FLOATS = {"length", "astar_length", "length_ratio", "seconds", "extra_length"}


def _parse(key: str, value: str) -> Any:
    if value == "":
        return None
    if key in _INTS:
        return int(value)
    if key in _FLOATS:
        return float(value)
    return value

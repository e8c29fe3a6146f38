"""The figures of a suite run, drawn from what :func:`qnav.bench.suite.run_suite` returns.

``summary.png`` (success and length ratio with intervals), ``gallery.png`` (each map's first pair,
every planner, on the first seed), ``curves.png`` (learning curves across seeds) and, when a map
has moving obstacles, ``moving.gif`` (:func:`write_moving_gif`); and the report a suite asks for
with ``report = ...`` (:func:`write_report`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from qnav.bench.suite import MapSpec, Suite, SuiteRun, job_map


def draw_suite_figures(run: SuiteRun, out_dir: Path | None = None) -> list[Path]:
    """Write the figures of ``run`` into ``out_dir`` (default: the run's folder), overwriting
    earlier ones; returns the files written, in the order above."""
    from qnav.plot.figure import save_figure
    from qnav.plot.suite import plot_gallery, plot_seed_curves, plot_summary

    out = run.out if out_dir is None else Path(out_dir)
    suite, records = run.suite, run.records
    written = [save_figure(plot_summary(run.summary), out / "summary.png", force=True)]
    first_seed = suite.seeds[0]
    specs = {m.label: m for m in suite.maps}
    items = [
        (f"{r['map']} / {r['regime']}", job_map(specs[r["map"]], first_seed), r["gallery"])
        for r in records
        if r.get("status") == "done" and r["seed"] == first_seed and r["map"] in specs
    ]
    written.append(save_figure(plot_gallery(items), out / "gallery.png", force=True))
    written.append(save_figure(plot_seed_curves(records), out / "curves.png", force=True))
    moving = next(
        (
            r
            for r in records
            if r.get("status") == "done" and r["seed"] == first_seed and r.get("moving") and r["map"] in specs
        ),
        None,
    )
    if moving is not None:
        written.append(write_moving_gif(specs[moving["map"]], moving, out / "moving.gif"))
    return written


def write_moving_gif(spec: MapSpec, record: dict[str, Any], path: Path) -> Path:
    """``moving.gif``: one pair of a job among its moving obstacles (the one with the longest static
    A* path, as the job's record keeps it), every robot side by side."""
    from qnav.planners.astar import AStar
    from qnav.plot.moving import animate_dynamic

    assert spec.obstacles is not None
    grid = job_map(spec, record["seed"])
    m = record["moving"]
    start, goal = tuple(m["start"]), tuple(m["goal"])
    route = AStar(grid).plan(start, goal).path
    schedule = spec.obstacles.schedule(grid, start, goal, m["schedule_seed"], route=route)
    runs = {k: [tuple(p) for p in v] for k, v in m["poses"].items()}
    return animate_dynamic(schedule, runs, path, outcomes=m.get("outcomes"), force=True)


def write_report(suite: Suite, out: Path) -> list[Path]:
    """The report ``suite.report`` names, from ``out/results.csv``, into ``out`` (replaced: it is
    part of the results folder): ``generalise.md`` and ``generalise.png``
    (:mod:`qnav.report.generalise`), or ``unknown.md`` (:mod:`qnav.report.unknown`); none: ``[]``."""
    from qnav.bench.suite.rows import read_rows

    if suite.report is None:
        return []
    rows = read_rows(out / "results.csv")
    if suite.report == "generalise":
        from qnav.report.generalise import draw_kinds, tables

        (out / "generalise.md").write_text(tables(rows))
        return [out / "generalise.md", draw_kinds(rows, out / "generalise.png")]
    from qnav.report.unknown import report

    (out / "unknown.md").write_text(report(rows, suite.maps))
    return [out / "unknown.md"]

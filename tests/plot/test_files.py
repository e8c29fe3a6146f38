"""Every public picture of qnav.plot, drawn on small real maps: each writes a valid, non-empty
PNG or GIF of a plausible size, and none leaves a figure open in pyplot's manager."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from qnav.bench.scaling import Fit, PlanTiming, ScalingResult, SizeResult
from qnav.planners.global_local import GlobalLocalResult
from qnav.planners.registry import make_planner
from qnav.planners.result import PlanResult
from qnav.plot.curves import plot_curves
from qnav.plot.figure import new_figure, save_figure
from qnav.plot.global_local import plot_global_local
from qnav.plot.map_drawing import draw_map, plot_map
from qnav.plot.moving import animate_dynamic
from qnav.plot.paths import LEGEND_PX, MIN_FRAME_WIDTH, TITLE_PX, animate_run, plot_side_by_side
from qnav.plot.scaling import plot_scaling, save_scaling
from qnav.plot.suite import plot_gallery, plot_seed_curves, plot_summary
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSchedule

PNG = b"\x89PNG\r\n\x1a\n"
ROOM = load_map("builtin:empty-room")  # 16x16
PAPER = load_map("builtin:paper-20x20")
START, GOAL = (2, 2), (13, 13)


def _astar(grid, start=START, goal=GOAL) -> PlanResult:
    r = make_planner("astar").plan(grid, start, goal, 0)
    assert r.success
    return r


def _driven(r: PlanResult) -> PlanResult:
    """``r`` with a pose (heading 0) per cell, as a learned planner reports it."""
    r.poses = [(x, y, 0) for x, y in r.path]
    return r


def _stats(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "steps": rng.integers(5, 60, n),
        "return": rng.normal(0.0, 1.0, n),
        "success": rng.random(n) < np.linspace(0.1, 0.9, n),
        "max_dq": np.abs(rng.normal(0.0, 1.0, n)) / np.arange(1, n + 1),
        "new_states": rng.integers(0, 5, n),
    }


def _scaling() -> ScalingResult:
    sizes = [
        SizeResult(
            side=s,
            cells=s * s,
            free_cells=int(0.8 * s * s),
            steps=10_000,
            train_seconds=0.01 * s,
            peak_mb=0.1 * s,
            states=50 * s,
            episodes=30 * s,
            converged=s < 32,
            episode_cap=2000,
            converge_seconds=0.1,
            converge_distance=1.3 * s,
            pairs=4,
            plans=[PlanTiming(p, 1e-5 * s * (i + 1), 1.0) for i, p in enumerate(("astar", "qlearning"))],
        )
        for s in (16, 32, 64)
    ]
    fits = [
        Fit("steps_per_second", "side", -1.0, 13.0, 0.99, 3),
        Fit("episodes", "side", 1.0, 3.4, 0.98, 3),
        Fit("plan_seconds_astar", "side", 1.0, -11.5, 0.97, 3),
        Fit("peak_mb", "side", 1.0, -2.3, 1.0, 3),
    ]
    return ScalingResult([16, 32, 64], 10_000, 2000, 4, 0, sizes, fits, 12.0)


def _summary() -> dict:
    entries = [
        {
            "regime": reg,
            "map": m,
            "planner": p,
            "success_rate": 0.75,
            "success_ci": [0.5, 1.0],
            "length_ratio_mean": 1.1,
            "length_ratio_ci": [1.0, 1.3],
        }
        for reg in ("self", "generated")
        for m in ("empty-room", "paper-20x20")
        for p in ("astar", "qlearning", "hybrid")
    ]
    return {"suite": "t", "entries": entries}


def _gallery() -> list:
    rooms = _astar(ROOM)
    paper = _astar(PAPER, (1, 1), (18, 18))
    return [
        ("empty-room / self", ROOM, {"start": START, "goal": GOAL, "paths": {"astar": rooms.path}}),
        ("paper / self", PAPER, {"start": (1, 1), "goal": (18, 18), "paths": {"astar": paper.path}}),
        ("empty-room / generated", ROOM, {"start": START, "goal": GOAL, "paths": {}}),
    ]


def _seed_records() -> list:
    return [
        {
            "status": "done",
            "map": "empty-room",
            "regime": "self",
            "curves": {"success": list(_stats(300)["success"])},
        }
        for _ in range(2)
    ]


def _global_local() -> Figure:
    r = _astar(ROOM)
    gl = GlobalLocalResult(
        "global-local",
        True,
        r.path,
        length=r.length,
        steps=len(r.path) - 1,
        route=r.path,
        waypoints=r.path[4::4],
        replan_cells=[r.path[5]],
        replans=1,
        recoveries=1,
        recovery_cells=[r.path[7]],
    )
    return plot_global_local(ROOM, gl, START, GOAL, zoom=4)


def _schedule() -> ObstacleSchedule:
    return ObstacleSchedule.generate(ROOM, START, GOAL, seed=3, count=3, placement="uniform")


def _draw_map_figure() -> Figure:
    fig = new_figure((4, 4))
    draw_map(fig.subplots(), ROOM, start=START, goal=GOAL, paths={"astar": _astar(ROOM).path})
    return fig


# name -> (a figure, the smallest and largest plausible (width, height) in pixels at 120 dpi)
FIGURES: dict[str, tuple[Callable[[], Figure], tuple[int, int], tuple[int, int]]] = {
    "plot_map": (
        lambda: plot_map(ROOM, start=START, goal=GOAL, paths={"astar": _astar(ROOM).path}),
        (500, 500),
        (700, 700),
    ),
    "draw_map": (_draw_map_figure, (400, 400), (560, 560)),
    "plot_curves": (lambda: plot_curves(_stats(2000), title="t"), (1000, 650), (1200, 800)),
    "plot_side_by_side": (
        lambda: plot_side_by_side(
            ROOM, {"astar": _astar(ROOM), "failed": PlanResult("x", False, reason="loop: x")}, START, GOAL
        ),
        (800, 400),
        (960, 520),
    ),
    "plot_global_local": (_global_local, (1400, 600), (1700, 720)),
    "plot_scaling": (lambda: plot_scaling(_scaling()), (1250, 950), (1400, 1100)),
    # two regimes, each's success and length panels one above the other
    "plot_summary": (lambda: plot_summary(_summary()), (900, 1250), (1100, 1400)),
    "plot_gallery": (lambda: plot_gallery(_gallery()), (1200, 400), (1400, 520)),
    "plot_seed_curves": (lambda: plot_seed_curves(_seed_records()), (780, 440), (900, 520)),
}


def _check_png(path: Path, smallest: tuple[int, int], largest: tuple[int, int]) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 2000
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
        assert smallest[0] <= w <= largest[0] and smallest[1] <= h <= largest[1], im.size
        # not a blank page: the picture has dark pixels (text, walls, lines) and white ones
        grey = np.asarray(im.convert("L"))
        assert grey.min() < 60 and grey.max() > 240


@pytest.mark.parametrize("name", list(FIGURES))
def test_each_figure_saves_a_valid_png_and_leaves_no_figure_open(name, tmp_path):
    make, smallest, largest = FIGURES[name]
    fig = make()
    assert isinstance(fig, Figure) and fig.axes
    assert plt.get_fignums() == []  # pyplot never saw it
    out = save_figure(fig, tmp_path / f"{name}.png")
    assert out == tmp_path / f"{name}.png"
    _check_png(out, smallest, largest)
    assert plt.get_fignums() == []


def test_save_scaling_writes_the_scaling_png(tmp_path):
    out = save_scaling(_scaling(), tmp_path / "scaling.png")
    _check_png(out, (1250, 950), (1400, 1100))
    assert plt.get_fignums() == []
    with pytest.raises(Exception, match="exists"):
        save_scaling(_scaling(), out)  # refuses to overwrite without force
    save_scaling(_scaling(), out, force=True)


def test_save_figure_closes_a_pyplot_figure_it_is_given(tmp_path):
    fig = plt.figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [1, 0])
    assert plt.get_fignums()
    with Image.open(save_figure(fig, tmp_path / "p.png", dpi=50)) as im:
        assert im.size == (100, 100)
    assert plt.get_fignums() == []


def _gif_frames(path: Path) -> tuple[tuple[int, int], int]:
    data = path.read_bytes()
    assert data[:6] == b"GIF89a" and len(data) > 500
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.size, im.n_frames


def test_animate_run_writes_a_gif_a_frame_per_pose(tmp_path):
    r = _driven(_astar(ROOM))
    size, frames = _gif_frames(animate_run(ROOM, r, GOAL, tmp_path / "run.gif", scale=8))
    assert size == (MIN_FRAME_WIDTH, TITLE_PX + 16 * 8 + LEGEND_PX) and frames == len(r.poses)
    assert plt.get_fignums() == []


def test_animate_dynamic_writes_a_gif_panel_per_run(tmp_path):
    r = _driven(_astar(ROOM))
    runs = {"astar": r.poses, "stays": r.poses[:1]}
    out = animate_dynamic(_schedule(), runs, tmp_path / "moving.gif", outcomes={"astar": "arrived"}, scale=6)
    (w, h), frames = _gif_frames(out)
    assert w >= 2 * 16 * 6 and 16 * 6 < h < 16 * 6 + 60
    # every step, then a pause on the end (which Pillow may merge into the last frame)
    assert len(r.poses) <= frames <= len(r.poses) + 8
    assert plt.get_fignums() == []

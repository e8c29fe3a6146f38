"""Moving-obstacle schedules: seeded, never on the start, the goal or the robot, walls unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError, InvalidPose
from qnav.planners.astar import AStar
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import (
    SCHEDULE_KINDS,
    Obstacle,
    ObstacleSchedule,
    ObstacleSpec,
)

from ..strategies import grids_with_pair

RANDOM = load_map("builtin:random-32-32-10")
ROOM = load_map("builtin:empty-room")
START, GOAL = (2, 29), (30, 3)
#: The static A* paths the obstacles start on (the caller plans them: the world knows no planner).
ROUTE = AStar(RANDOM).plan(START, GOAL).path
ROOM_ROUTE = AStar(ROOM).plan((1, 1), (14, 14)).path


def _layouts(schedule: ObstacleSchedule, steps: int) -> list[np.ndarray]:
    """The layouts at t = 0 .. steps with no robot."""
    world = schedule.world()
    out = [world.free.copy()]
    for _ in range(steps):
        world.step(None)
        out.append(world.free.copy())
    return out


def _robot_run(schedule: ObstacleSchedule, steps: int, seed: int):
    """A robot doing a seeded random walk among the obstacles (it only ever steps onto a cell free
    at that time, or stands still), the world stepped after each of its steps: the layouts (one
    per time step, ``t = 0`` first) and the robot's cell at each time step."""
    rng = np.random.default_rng(seed)
    world = schedule.world()
    x, y = schedule.start
    layouts, cells = [world.free.copy()], [(x, y)]
    h, w = world.free.shape
    for _ in range(steps):
        dx, dy = (int(v) for v in rng.integers(-1, 2, size=2))
        if 0 <= x + dx < w and 0 <= y + dy < h and world.free[y + dy, x + dx]:
            x, y = x + dx, y + dy
        world.step((x, y))
        layouts.append(world.free.copy())
        cells.append((x, y))
    return layouts, cells


def test_the_same_seed_gives_the_same_schedule_and_layouts():
    a = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=3, count=8, period=2, size=2)
    b = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=3, count=8, period=2, size=2)
    c = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=4, count=8, period=2, size=2)
    assert a == b and a != c and len(a.obstacles) == 8
    la, lb, lc = _layouts(a, 120), _layouts(b, 120), _layouts(c, 120)
    assert all(np.array_equal(x, y) for x, y in zip(la, lb, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(la, lc, strict=True))


def test_obstacles_move_only_on_ticks_and_report_exactly_the_changed_cells():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=1, count=10, period=3, size=2)
    world = schedule.world()
    moved_ticks = 0
    for t in range(1, 150):
        before = world.free.copy()
        changed = world.step(START)
        after = world.free
        expect = np.flatnonzero(before != after)
        assert np.array_equal(changed, expect)
        if t % 3:
            assert changed.size == 0
        moved_ticks += changed.size > 0
    assert moved_ticks > 20  # the obstacles really do move


def test_never_on_start_goal_or_robot_and_the_walls_never_change():
    for seed in range(6):
        schedule = ObstacleSchedule.generate(
            RANDOM, START, GOAL, route=ROUTE, seed=seed, count=14, period=1, size=3, placement="uniform"
        )
        layouts, robot = _robot_run(schedule, 300, seed)
        assert len(set(robot)) > 10  # the robot got about
        for t, free in enumerate(layouts):
            assert free[START[1], START[0]] and free[GOAL[1], GOAL[0]]
            assert not (free & ~RANDOM.free).any()  # only free cells are ever covered
            x, y = robot[t]
            assert free[y, x], f"an obstacle moved onto the robot at t={t}"
        assert len({f.tobytes() for f in layouts}) > 50  # and the obstacles moved


def test_path_placement_starts_obstacles_on_the_static_path():
    path = set(AStar(RANDOM).plan(START, GOAL).path)
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=10, size=1)
    assert all(o.cell in path for o in schedule.obstacles)
    uniform = ObstacleSchedule.generate(
        RANDOM, START, GOAL, route=ROUTE, seed=0, count=10, placement="uniform"
    )
    assert not all(o.cell in path for o in uniform.obstacles)


@pytest.mark.parametrize("kind", SCHEDULE_KINDS)
def test_every_kind_generates_obstacles_of_that_kind(kind):
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=2, count=9, kind=kind)
    kinds = {o.kind for o in schedule.obstacles}
    assert kinds == {"blink", "walk", "patrol"} if kind == "mixed" else kinds == {kind}


def test_free_at_replays_in_any_order():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=5, count=8, period=2)
    fresh = _layouts(schedule, 60)
    for t in (40, 10, 60, 0, 33):
        assert np.array_equal(schedule.free_at(t), fresh[t])
    assert not schedule.free_at(10).flags.writeable


def test_a_blink_waits_for_the_robot_to_leave_before_appearing():
    cell = (5, 5)
    blink = Obstacle("blink", cell, on=3, off=1, phase=3)  # absent; due to appear at tick 1
    schedule = ObstacleSchedule(ROOM, (1, 1), (14, 14), (blink,), period=1)
    world = schedule.world()
    assert world.free[5, 5]
    world.step(cell)  # the robot stands on it: it stays away
    assert world.free[5, 5]
    world.step(cell)
    assert world.free[5, 5]
    world.step((4, 5))  # the robot has left
    assert not world.free[5, 5]


def test_a_patrol_turns_back_at_walls_and_waits_for_the_robot():
    patrol = Obstacle("patrol", (2, 4), axis=(-1, 0), span=5)  # heads west into the wall at x = 0
    schedule = ObstacleSchedule(ROOM, (10, 10), (14, 14), (patrol,), period=1)
    world = schedule.world()
    xs = []
    for _ in range(6):
        world.step(None)
        xs.append(world.obstacle_cells()[0][0][0])
    assert xs == [1, 1, 2, 3, 4, 5]  # reaches x = 1, bounces off the wall, walks back
    world.step((6, 4))  # the robot stands where it would go next: it waits
    assert world.obstacle_cells()[0] == [(5, 4)]
    world.step((9, 9))
    assert world.obstacle_cells()[0] == [(6, 4)]


def test_a_walk_stays_within_its_span():
    walk = Obstacle("walk", (8, 8), size=(2, 2), span=2)
    schedule = ObstacleSchedule(ROOM, (1, 1), (14, 14), (walk,), period=1, seed=9)
    world = schedule.world()
    seen = set()
    for _ in range(400):
        world.step(None)
        (x, y), *_ = world.obstacle_cells()[0]
        assert max(abs(x - 8), abs(y - 8)) <= 2
        seen.add((x, y))
    assert len(seen) > 10


@pytest.mark.parametrize(
    ("kwargs", "fault"),
    [
        ({"count": -1}, "count -1 must be in 0..1000"),
        ({"period": 0}, "period 0 must be >= 1"),
        ({"kind": "swarm"}, "kind 'swarm' is not one of"),
        ({"size": 0}, "size 0 must be in 1..4"),
        ({"size": 5}, "size 5 must be in 1..4"),
        ({"placement": "corners"}, "placement 'corners' is not one of"),
        ({"seed": -2}, "seed -2 must be >= 0"),
        ({"count": 2.5}, "count 2.5 must be an integer"),
    ],
)
def test_bad_arguments_are_one_line_argument_errors(kwargs, fault):
    args = {"seed": 0, **kwargs}
    with pytest.raises(ArgumentError, match=fault) as err:
        ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, **args)
    assert "\n" not in str(err.value)


def test_bad_cells_are_refused():
    with pytest.raises(InvalidPose, match="start"):
        ObstacleSchedule.generate(ROOM, (0, 0), (5, 5), seed=0, route=())
    with pytest.raises(ArgumentError, match=r"obstacles\[0\] .* covers the start or the goal"):
        ObstacleSchedule(ROOM, (1, 1), (5, 5), (Obstacle("walk", (1, 1)),))
    with pytest.raises(ArgumentError, match=r"obstacles\[0\] .* covers a wall"):
        ObstacleSchedule(ROOM, (1, 1), (5, 5), (Obstacle("blink", (0, 3)),))
    with pytest.raises(ArgumentError, match="axis"):
        Obstacle("patrol", (3, 3), axis=(1, 1))
    with pytest.raises(ArgumentError, match="phase"):
        Obstacle("blink", (3, 3), on=2, off=2, phase=4)


def test_the_spec_is_the_generator():
    spec = ObstacleSpec(count=5, period=2, kind="walk", size=2)
    assert spec.schedule(RANDOM, START, GOAL, 7, route=ROUTE) == ObstacleSchedule.generate(
        RANDOM, START, GOAL, route=ROUTE, seed=7, count=5, period=2, kind="walk", size=2
    )
    assert spec.to_dict()["kind"] == "walk"
    assert ObstacleSpec(count=0).schedule(RANDOM, START, GOAL, 0, route=ROUTE).obstacles == ()


@given(
    grids_with_pair(max_side=16),
    st.integers(0, 2**31 - 1),
    st.integers(0, 10),
    st.sampled_from(SCHEDULE_KINDS),
    st.integers(1, 3),
    st.integers(1, 3),
    st.sampled_from(["path", "uniform"]),
)
def test_property_no_obstacle_ever_covers_start_goal_robot_or_a_wall(
    case, seed, count, kind, size, period, placement
):
    grid, start, goal = case
    if start == goal:  # a run needs somewhere to go
        with pytest.raises(ArgumentError, match="must differ"):
            ObstacleSchedule.generate(grid, start, goal, seed=seed, count=count, route=())
        return
    try:
        schedule = ObstacleSchedule.generate(
            grid,
            start,
            goal,
            seed=seed,
            count=count,
            period=period,
            kind=kind,
            size=size,
            placement=placement,
            route=AStar(grid).plan(start, goal).path,
        )
    except ArgumentError as exc:  # a map too crowded for an obstacle is refused, never mis-built
        msg = str(exc)
        assert (
            "no free cell can hold an obstacle" in msg or "free cells besides the start and the goal" in msg
        )
        assert count > 0
        return
    layouts, robot = _robot_run(schedule, 60, seed)
    for free, (x, y) in zip(layouts, robot, strict=True):
        assert free[start[1], start[0]] and free[goal[1], goal[0]]
        assert not (free & ~grid.free).any()
        assert free[y, x]


def test_a_huge_count_is_refused_at_once_and_a_count_must_fit_the_map():
    with pytest.raises(ArgumentError, match=r"count 99999999999 must be in 0\.\.1000"):
        ObstacleSpec(count=99999999999)
    free = ROOM.free_count - 2  # every free cell but the start and the goal: 194
    with pytest.raises(
        ArgumentError, match=rf"count {free + 1}: the map empty-room has only {free} free cells"
    ) as err:
        ObstacleSchedule.generate(ROOM, (1, 1), (14, 14), route=ROOM_ROUTE, seed=0, count=free + 1)
    assert "\n" not in str(err.value)
    full = ObstacleSchedule.generate(ROOM, (1, 1), (14, 14), route=ROOM_ROUTE, seed=0, count=free)
    assert len(full.obstacles) == free


def test_the_suite_refuses_a_huge_count_on_a_real_map():
    from qnav.bench.suite import parse_suite

    text = '[[maps]]\nmap = "builtin:empty-room"\nobstacles = { count = 99999999999 }\n'
    with pytest.raises(ArgumentError, match=r"maps\[0\]: obstacles: count 99999999999 must be in 0\.\.1000"):
        parse_suite(text, "huge.toml")


@pytest.mark.parametrize(
    ("make", "fault"),
    [
        (lambda: Obstacle("walk", "ab"), r"obstacle cell 'ab' must be a cell \(x, y\) of two integers"),
        (lambda: Obstacle("walk", None), r"obstacle cell None must be a cell"),
        (lambda: Obstacle("walk", (1.0, 2)), r"obstacle cell \(1\.0, 2\) must be a cell"),
        (lambda: Obstacle("walk", (True, 2)), r"obstacle cell \(True, 2\) must be a cell"),
        (lambda: Obstacle("walk", (1, 2, 3)), r"obstacle cell \(1, 2, 3\) must be a cell .* not 3 values"),
        (lambda: Obstacle("walk", (3, 3), size=2), r"obstacle size 2 must be a pair \(width, height\)"),
        (lambda: Obstacle("walk", (3, 3), size=(2, 5)), r"obstacle size \(height\) 5 must be in 1\.\.4"),
        (lambda: Obstacle("blink", (3, 3), axis="xy"), r"obstacle axis 'xy' must be a pair \(dx, dy\)"),
        (
            lambda: Obstacle("walk", (3, 3), axis=(3, 3)),
            r"obstacle axis \(3, 3\) must be \(0, 0\) for a walk",
        ),
        (lambda: Obstacle("blink", (3, 3), span=2), r"obstacle span 2 must be 0 for a blink"),
        (lambda: Obstacle("walk", (3, 3), span=-1), r"obstacle span -1 must be >= 0"),
        (
            lambda: Obstacle("patrol", (3, 3), axis=(1, 0), span=0),
            r"obstacle span 0 must be >= 1 for a patrol",
        ),
        (
            lambda: Obstacle("patrol", (3, 3), axis=(1, 0), span=2, direction=1.0),
            r"direction 1\.0 must be 1 or -1",
        ),
        (
            lambda: Obstacle("patrol", (3, 3), axis=(1, 0), span=2, direction=True),
            r"direction True must be 1 or -1",
        ),
        (
            lambda: Obstacle("patrol", (3, 3), axis=(1, 0), span=2, direction=0),
            r"direction 0 must be 1 or -1",
        ),
        (lambda: Obstacle(None, (3, 3)), r"obstacle kind None is not one of"),
        (
            lambda: ObstacleSchedule(ROOM, (1, 1), (5, 5), obstacles=None),
            r"obstacles must be a sequence of Obstacle",
        ),
        (
            lambda: ObstacleSchedule(ROOM, (1, 1), (5, 5), obstacles=("walk",)),
            r"obstacles\[0\] must be an Obstacle",
        ),
        (lambda: ObstacleSchedule(ROOM, (1, 1), (1, 1)), r"start and goal \(1, 1\) must differ"),
        (lambda: ObstacleSchedule(ROOM, "1,1", (5, 5)), r"start '1,1' must be a cell"),
        (
            lambda: ObstacleSchedule.generate("builtin:empty-room", (1, 1), (5, 5), seed=0, route=()),
            r"grid must be a Grid .* got str 'builtin:empty-room'",
        ),
        (
            lambda: ObstacleSchedule.generate(ROOM, "1,1", (5, 5), seed=0, route=()),
            r"start '1,1' must be a cell",
        ),
        (
            lambda: ObstacleSchedule.generate(ROOM, (1, 1, 1), (5, 5), seed=0, route=()),
            r"start \(1, 1, 1\) must be a cell",
        ),
        (
            lambda: ObstacleSchedule.generate(ROOM, (1, 1), (5.5, 5), seed=0, route=()),
            r"goal \(5\.5, 5\) must be a cell",
        ),
        (
            lambda: ObstacleSchedule.generate(ROOM, (1, 1), (1, 1), seed=0, route=()),
            r"start and goal \(1, 1\) must differ",
        ),
    ],
)
def test_bad_obstacle_and_schedule_arguments_name_the_argument(make, fault):
    with pytest.raises(ArgumentError, match=fault) as err:
        make()
    assert "\n" not in str(err.value)


def test_numpy_cells_are_cells_and_a_patrol_of_span_one_stays_within_it():
    o = Obstacle("patrol", np.array([3, 4]), size=(np.int64(1), 1), axis=(np.int32(0), 1), span=1)
    assert o.cell == (3, 4) and type(o.cell[0]) is int and o.axis == (0, 1)
    schedule = ObstacleSchedule(ROOM, np.array([1, 1]), (14, 14), (o,), period=1)
    assert schedule.start == (1, 1)
    world = schedule.world()
    ys = []
    for _ in range(12):
        world.step(None)
        ys.append(world.obstacle_cells()[0][0][1])
    assert set(ys) == {3, 4, 5}  # one cell either side, never further


def test_the_digest_and_the_replay_cache_are_not_constructor_arguments():
    import dataclasses

    names = {f.name for f in dataclasses.fields(ObstacleSchedule) if f.init}
    assert names == {"grid", "start", "goal", "obstacles", "period", "seed"}
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=1, count=4)
    schedule.free_at(30)  # fills the cache
    again = dataclasses.replace(schedule)
    assert again == schedule and again.map_digest == RANDOM.digest()
    assert hash(again) == hash(schedule)


def test_path_placement_uses_the_route_it_is_given():
    # A hand-made route along row 5 of the empty room: every obstacle starts on its inner cells.
    route = [(x, 5) for x in range(1, 15)]
    schedule = ObstacleSchedule.generate(ROOM, (1, 5), (14, 5), seed=0, count=6, route=route)
    inner = {c for c in route if min(abs(c[0] - 1), abs(c[0] - 14)) > 2}
    assert all(o.cell in inner for o in schedule.obstacles)
    # No route (no path): uniform placement, as for a path too short to hold obstacles.
    none = ObstacleSchedule.generate(ROOM, (1, 5), (14, 5), seed=0, count=6, route=())
    assert none == ObstacleSchedule.generate(
        ROOM, (1, 5), (14, 5), seed=0, count=6, placement="uniform", route=route
    )


def test_the_obstacle_modules_import_no_planner():
    import subprocess
    import sys

    code = (
        "import sys, qnav.world.obstacle_schedule; "
        "print(any(m.startswith('qnav.planners') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_path_placement_without_a_route_is_refused_and_uniform_needs_none():
    with pytest.raises(ArgumentError, match=r"placement 'path' needs route="):
        ObstacleSpec(count=3).schedule(RANDOM, START, GOAL, 0)
    uniform = ObstacleSpec(count=3, placement="uniform")
    assert uniform.schedule(RANDOM, START, GOAL, 0) == uniform.schedule(RANDOM, START, GOAL, 0, route=ROUTE)

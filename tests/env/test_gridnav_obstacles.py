"""``qnav/GridNav-v0`` among moving obstacles: the window, the SCP mask and collisions follow the
current obstacles; the locally patched per-cell arrays equal a full recomputation; without a
schedule nothing changes."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from qnav.env import ENV_ID, GridNavEnv
from qnav.errors import ArgumentError, InvalidPose
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.scp import allowed_mask
from qnav.planners.astar import AStar
from qnav.robot import Action, Heading, Pose
from qnav.robot.map_arrays import MapSet
from qnav.robot.motion import can_advance, move_masks
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import window_masks
from qnav.world.grid import Grid
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import Obstacle, ObstacleSchedule

RANDOM = load_map("builtin:random-32-32-10")
ROOM = load_map("builtin:empty-room")
START, GOAL = (2, 29), (30, 3)
ROUTE = AStar(RANDOM).plan(START, GOAL).path  # the static A* path the obstacles start on


def _window(free: np.ndarray, x: int, y: int) -> list[int]:
    """The 24 window values (1 free) around ``(x, y)`` in the observation's order."""
    h, w = free.shape
    out = []
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            if dx or dy:
                xx, yy = x + dx, y + dy
                out.append(int(0 <= xx < w and 0 <= yy < h and free[yy, xx]))
    return out


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_patched_arrays_equal_a_full_recomputation(corner_cutting):
    schedule = ObstacleSchedule.generate(
        RANDOM, START, GOAL, route=ROUTE, seed=2, count=16, period=1, size=3, placement="uniform"
    )
    live = LiveMaps(MapSet.build([RANDOM], corner_cutting), schedule, corner_cutting)
    changes = 0
    for _ in range(120):
        free = live.free
        assert np.array_equal(live.moves.reshape(RANDOM.shape), move_masks(free, corner_cutting))
        assert np.array_equal(live.windows.reshape(RANDOM.shape), window_masks(free))
        changes += live.advance(START).size
    assert changes > 100
    static = MapSet.build([RANDOM], corner_cutting)  # the map set's own arrays are untouched
    plain = LiveMaps(static)
    assert plain.moves is static.moves and np.array_equal(
        static.windows.reshape(RANDOM.shape), window_masks(RANDOM.free)
    )


def test_a_cell_that_becomes_blocked_ahead_removes_forward_from_the_mask():
    # The robot faces east toward the goal; a blink appears on the cell ahead at t = 1.
    blink = Obstacle("blink", (4, 8), on=3, off=1, phase=3)
    schedule = ObstacleSchedule(ROOM, (3, 8), (12, 8), (blink,), period=1)
    env = GridNavEnv(obstacles=schedule)
    assert env.grid is ROOM
    obs, info = env.reset(seed=0, options={"heading": Heading.EAST})
    assert info["pose"] == (3, 8, 0)
    assert info["action_mask"][Action.FORWARD] == 1 and info["action_mask"].sum() == 1
    window_ahead = 2 + 12  # the window cell at (+1, 0): index 12 of 24, after the 2 rotation bits
    assert obs[window_ahead] == 1
    obs, _, terminated, _, info = env.step(Action.LEFT45)  # t = 1: the obstacle appears
    assert not terminated and not env.free[8, 4]
    obs, _, terminated, _, info = env.step(Action.RIGHT45)  # facing it again
    assert info["pose"] == (3, 8, 0)
    assert obs[window_ahead] == 0
    assert info["action_mask"][Action.FORWARD] == 0  # blocked ahead: rotations only
    assert info["action_mask"][[Action.LEFT45, Action.RIGHT45, Action.REVERSE]].all()
    _, _, terminated, _, info = env.step(Action.FORWARD)  # drive into it regardless
    assert terminated and info["collision"] and info["pose"] == (3, 8, 0)


def test_window_mask_and_collisions_follow_the_obstacles_on_a_real_map():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=4, count=12, period=1, size=2)
    env = GridNavEnv(RANDOM, obstacles=schedule)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=1)
    assert info["pose"][:2] == START and info["goal"] == GOAL
    blocked_ahead = collisions = 0
    for _ in range(400):
        x, y, h = info["pose"]
        free = env.free.copy()
        assert obs[2:26].tolist() == _window(free, x, y)
        expected = allowed_mask(Grid(free), Pose(x, y, Heading(h)), GOAL)
        assert np.array_equal(info["action_mask"], expected)
        blocked_ahead += expected[Action.FORWARD] == 0
        action = int(rng.integers(6))  # any moving action, the mask notwithstanding
        obs, _, terminated, truncated, info = env.step(action)
        if action == Action.FORWARD:  # a collision exactly when the world it acted in blocked it
            assert info["collision"] == (not can_advance(free, x, y, h, False))
        else:
            assert not info["collision"]
        collisions += info["collision"]
        if terminated or truncated:
            obs, info = env.reset()
    assert blocked_ahead > 20 and collisions > 0


def test_the_env_checker_passes_with_obstacles():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=8, period=2)
    env = gym.make(ENV_ID, obstacles=schedule, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    assert env.unwrapped.grid is RANDOM


def test_without_obstacles_or_with_none_everything_is_as_before():
    actions = np.random.default_rng(5).integers(6, size=300)
    empty = ObstacleSchedule(RANDOM, START, GOAL)

    def trace(env: GridNavEnv, options: dict) -> list:
        out = []
        obs, info = env.reset(seed=3, options={"start": START, "goal": GOAL, "heading": 2, **options})
        for a in actions:
            obs, r, terminated, truncated, info = env.step(int(a))
            out.append((obs.tolist(), r, terminated, truncated, info["pose"], info["action_mask"].tolist()))
            if terminated or truncated:
                obs, info = env.reset(options={"start": START, "goal": GOAL, "heading": 2})
        return out

    plain = trace(GridNavEnv(RANDOM), {})
    assert plain == trace(GridNavEnv(RANDOM, obstacles=empty), {})
    assert plain == trace(GridNavEnv(RANDOM, obstacles=empty), {"obstacles": None})
    moving = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=10, period=1, size=2)
    assert plain != trace(GridNavEnv(RANDOM, obstacles=moving), {})


def test_schedule_options_are_checked():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=3)
    env = GridNavEnv(RANDOM)
    _, info = env.reset(seed=0, options={"obstacles": schedule})
    assert info["pose"][:2] == START and env.obstacles is schedule
    _, info = env.reset(seed=0)  # the schedule stays in force
    assert info["pose"][:2] == START
    with pytest.raises(ArgumentError, match="differs from the obstacle schedule's start"):
        env.reset(options={"start": (1, 1)})
    with pytest.raises(ArgumentError, match="made for the map random-32-32-10, not empty-room"):
        env.reset(options={"map": ROOM, "obstacles": schedule})
    with pytest.raises(ArgumentError, match="ObstacleSchedule"):
        env.reset(options={"obstacles": "lots"})
    env.reset(options={"map": ROOM})  # a new map drops the schedule
    assert env.obstacles is None
    with pytest.raises(ArgumentError, match="made for the map"):
        GridNavEnv(ROOM, obstacles=schedule)


def test_render_shows_obstacles():
    blink = Obstacle("blink", (5, 5), size=(2, 1), on=5, off=1)
    schedule = ObstacleSchedule(ROOM, (1, 1), (14, 14), (blink,))
    env = GridNavEnv(obstacles=schedule, render_mode="ansi")
    env.reset(seed=0)
    assert env.render().splitlines()[5][5:7] == "oo"
    img = GridNavEnv(obstacles=schedule, render_mode="rgb_array", scale=1)
    img.reset(seed=0)
    assert tuple(img.render()[5, 5]) == (240, 150, 40)


def test_the_corner_rule_of_the_config_applies_to_obstacles():
    # A diagonal past an obstacle's corner: illegal without corner cutting, legal with it.
    blink = Obstacle("blink", (5, 4), on=5, off=1)
    schedule = ObstacleSchedule(ROOM, (4, 4), (12, 12), (blink,))
    for cc, expect in ((False, 0), (True, 1)):
        env = GridNavEnv(obstacles=schedule, config=TrainConfig(learning=QLearningConfig(corner_cutting=cc)))
        _, info = env.reset(seed=0, options={"heading": Heading.SOUTHEAST})
        assert info["action_mask"][Action.FORWARD] == expect


def test_a_refused_reset_leaves_the_environment_as_it_was():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=6, period=1)
    env = GridNavEnv(RANDOM, obstacles=schedule)
    first, _ = env.reset(seed=0)
    with pytest.raises(ArgumentError, match="made for the map random-32-32-10, not empty-room"):
        env.reset(options={"map": ROOM, "obstacles": schedule})
    assert env.grid is RANDOM and env.obstacles is schedule
    obs, info = env.reset(seed=0)  # a plain reset works again, on the old map and schedule
    assert info["pose"][:2] == START and info["goal"] == GOAL and np.array_equal(obs, first)
    for _ in range(5):
        env.step(Action.LEFT45)
    assert not np.array_equal(env.free, RANDOM.free)  # the schedule still runs
    with pytest.raises(ArgumentError, match=r"options\['heading'\]"):
        env.reset(options={"map": ROOM, "heading": "east"})
    assert env.grid is RANDOM and env.obstacles is schedule
    plain = GridNavEnv(ROOM)
    plain.reset(seed=0)
    wall = tuple(int(v) for v in np.argwhere(~RANDOM.free)[0][::-1])
    with pytest.raises(InvalidPose, match="start"):
        plain.reset(options={"map": RANDOM, "start": wall})  # a wall of the new map
    assert plain.grid is ROOM and plain.max_episode_steps == GridNavEnv(ROOM).max_episode_steps
    _, info = plain.reset(options={"start": (1, 1), "goal": (14, 14), "heading": 0})
    assert info["pose"] == (1, 1, 0)


def test_a_schedule_given_alone_runs_on_its_own_map():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=6, period=1)
    env = GridNavEnv(ROOM)
    _, info = env.reset(seed=0, options={"obstacles": schedule})
    assert env.grid is RANDOM and env.obstacles is schedule
    assert info["pose"][:2] == START and info["goal"] == GOAL
    assert env.max_episode_steps == GridNavEnv(RANDOM).max_episode_steps
    assert np.array_equal(env.free, schedule.free_at(0))
    env.reset(options={"obstacles": None})  # removed: the map stays
    assert env.grid is RANDOM and env.obstacles is None


@pytest.mark.parametrize(
    ("options", "fault"),
    [
        ({"start": 5}, r"options\['start'\] 5 must be a cell \(x, y\) of two integers"),
        ({"start": "1,1"}, r"options\['start'\] '1,1' must be a cell"),
        ({"start": (1, 1, 1)}, r"options\['start'\] \(1, 1, 1\) must be a cell"),
        ({"goal": (14.9, 14.2)}, r"options\['goal'\] \(14\.9, 14\.2\) must be a cell"),
        ({"goal": (True, 3)}, r"options\['goal'\] \(True, 3\) must be a cell"),
        ({"heading": "east"}, r"options\['heading'\] 'east' must be an integer heading"),
        ({"heading": 1.5}, r"options\['heading'\] 1\.5 must be an integer heading"),
        ({"obstacles": "lots"}, r"options\['obstacles'\] must be an ObstacleSchedule"),
    ],
)
def test_bad_reset_options_are_one_line_argument_errors(options, fault):
    env = GridNavEnv(ROOM)
    with pytest.raises(ArgumentError, match=fault) as err:
        env.reset(seed=0, options=options)
    assert "\n" not in str(err.value)
    _, info = env.reset(
        seed=0, options={"start": np.array([1, 1]), "goal": (np.int64(14), 14), "heading": 10}
    )
    assert info["pose"] == (1, 1, 2) and info["goal"] == (14, 14)  # numpy ints are fine; heading mod 8


def test_one_map_check_for_schedules_and_qnav_errors_in_live_maps():
    schedule = ObstacleSchedule.generate(RANDOM, START, GOAL, route=ROUTE, seed=0, count=3)
    with pytest.raises(
        ArgumentError, match="the schedule was made for the map random-32-32-10, not empty-room"
    ):
        LiveMaps(MapSet.build([ROOM]), schedule)
    with pytest.raises(
        ArgumentError, match="the schedule was made for the map random-32-32-10, not empty-room"
    ):
        GridNavEnv(ROOM, obstacles=schedule)
    with pytest.raises(ArgumentError, match="a map set of one map"):
        LiveMaps(MapSet.build([ROOM, RANDOM]))

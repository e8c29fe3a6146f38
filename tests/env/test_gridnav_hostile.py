"""The environment's arguments checked the way files are: reset options, scale, step budget and
actions refused with one-line ArgumentErrors; render frames bounded on big maps; check_env passes."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from qnav.env.gridnav import MAX_FRAME_PIXELS, MAX_SCALE, MAX_SCALED_PIXELS, GridNavEnv
from qnav.errors import ArgumentError
from qnav.world.grid import Grid

ROOM = "builtin:empty-room"


def _one_line(exc: pytest.ExceptionInfo[ArgumentError], *words: str) -> None:
    text = str(exc.value)
    assert "\n" not in text and text.strip()
    for word in words:
        assert word in text, text


@pytest.mark.parametrize(
    "options, words",
    [
        ({"strat": (1, 1)}, ("strat", "unknown")),
        ({"map": ROOM, "seed": 3, "x": 1}, ("seed", "x")),
        ({1: 2}, ("unknown",)),
    ],
)
def test_reset_refuses_unknown_option_keys_and_leaves_the_env_as_it_was(options, words):
    env = GridNavEnv(ROOM)
    _, before = env.reset(seed=0)
    with pytest.raises(ArgumentError) as exc:
        env.reset(seed=1, options=options)
    _one_line(exc, *words)
    assert env._pose == before["pose"] and env._goal == before["goal"]


def test_reset_refuses_options_that_are_not_a_dict():
    with pytest.raises(ArgumentError, match="dict"):
        GridNavEnv(ROOM).reset(options=[("start", (1, 1))])  # type: ignore[arg-type]


@pytest.mark.parametrize("scale", [0, -3, MAX_SCALE + 1, 2.5, "4", True, 10**12])
def test_scale_must_be_a_bounded_positive_integer(scale):
    with pytest.raises(ArgumentError) as exc:
        GridNavEnv(ROOM, render_mode="rgb_array", scale=scale)  # type: ignore[arg-type]
    _one_line(exc, "scale")


@pytest.mark.parametrize("steps", [0, -1, 1.5, "10", True, 10**15])
def test_max_episode_steps_must_be_a_bounded_positive_integer(steps):
    with pytest.raises(ArgumentError) as exc:
        GridNavEnv(ROOM, max_episode_steps=steps)  # type: ignore[arg-type]
    _one_line(exc, "max_episode_steps")


@pytest.mark.parametrize(
    "action", [1.5, 2.0, -1, 7, 10**20, "1", None, True, np.float64(1.0), np.array([1, 2])]
)
def test_step_refuses_a_non_integer_or_out_of_range_action(action):
    env = GridNavEnv(ROOM)
    env.reset(seed=0)
    pose = env._pose
    with pytest.raises(ArgumentError) as exc:
        env.step(action)  # type: ignore[arg-type]
    _one_line(exc, "action")
    assert env._pose == pose and env._steps == 0  # nothing moved


@pytest.mark.parametrize("action", [1, np.int64(1), np.int8(1), np.array(1), np.array([1])])
def test_step_takes_an_integer_in_any_of_its_usual_forms(action):
    env = GridNavEnv(ROOM)
    env.reset(seed=0, options={"start": (3, 3), "goal": (10, 10), "heading": 0})
    obs, *_ = env.step(action)
    assert env._steps == 1 and obs.shape == (28,)


def test_check_env_still_passes():
    check_env(GridNavEnv(ROOM).unwrapped, skip_render_check=True)
    check_env(GridNavEnv(ROOM, render_mode="rgb_array", scale=4).unwrapped)


@pytest.mark.parametrize("side", [100, 1000, 3000])
@pytest.mark.parametrize("scale", [None, MAX_SCALE])
def test_render_frames_are_bounded_on_big_maps(side, scale):
    free = np.ones((side, side // 2), dtype=bool)
    env = GridNavEnv(Grid(free, name=f"big{side}"), render_mode="rgb_array", scale=scale)
    env.reset(seed=0)
    frame = env.render()
    limit = MAX_FRAME_PIXELS if scale is None else MAX_SCALED_PIXELS
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.shape[2] == 3
    assert max(frame.shape[:2]) <= limit
    assert max(frame.shape[:2]) >= min(side, limit) // 2  # every cell (or most) still shown
    assert (frame == (230, 40, 40)).all(axis=2).any()  # the robot is drawn


def test_a_512_map_renders_within_1024_pixels_by_default_and_the_scale_overrides():
    free = np.ones((512, 300), dtype=bool)
    env = GridNavEnv(Grid(free, name="tall"), render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (1024, 600, 3)  # type: ignore[union-attr]
    env = GridNavEnv(Grid(free, name="tall"), render_mode="rgb_array", scale=5)
    env.reset(seed=0)
    assert env.render().shape == (512 * 5, 300 * 5, 3)  # type: ignore[union-attr]
    small = GridNavEnv(ROOM, render_mode="rgb_array")  # 16x16: the default 12 px a cell
    small.reset(seed=0)
    assert small.render().shape == (16 * 12, 16 * 12, 3)  # type: ignore[union-attr]


def test_small_maps_render_at_the_asked_scale():
    env = GridNavEnv(ROOM, render_mode="rgb_array", scale=7)
    env.reset(seed=0)
    assert env.render().shape == (16 * 7, 16 * 7, 3)  # type: ignore[union-attr]

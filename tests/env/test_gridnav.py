"""``qnav/GridNav-v0``: the Gymnasium contract, its options, and one set of rules shared with the
compiled training loop (replayed transition by transition)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

from qnav.env import ENV_ID, GridNavEnv
from qnav.env.gridnav import HEADING_ARROWS
from qnav.errors import ArgumentError, InvalidPose
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.reward import RewardConfig
from qnav.learn.scp import allowed_mask
from qnav.learn.state import StateConfig, features
from qnav.robot import Action, Heading, Pose
from qnav.world.ascii import format_ascii, parse_ascii
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map

ROOM = parse_ascii(
    """
.....
.#...
.....
"""
)


@pytest.mark.parametrize(
    ("spec", "render_mode"),
    [
        (None, None),
        (None, "rgb_array"),
        (None, "ansi"),
        ("builtin:ten-by-ten", None),
        ("builtin:empty-16-16", None),
    ],
    ids=["default", "rgb_array", "ansi", "ros", "movingai"],
)
def test_gymnasium_env_checker_passes_with_warnings_as_errors(spec, render_mode):
    kwargs = {"render_mode": render_mode} if spec is None else {"map": spec}
    env = gym.make(ENV_ID, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    expected = "paper-20x20" if spec is None else spec.split(":")[1]
    assert env.unwrapped.grid.name == expected


def test_spaces_and_every_observation_in_them():
    env = gym.make(ENV_ID, map="builtin:four-rooms").unwrapped
    assert env.observation_space == spaces.MultiDiscrete([2] * 26 + [6, 6])
    assert env.observation_space.dtype == np.int64
    assert env.action_space == spaces.Discrete(7)
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    seen = 0
    for _ in range(600):
        assert obs.dtype == np.int64 and obs.shape == (28,)
        assert env.observation_space.contains(obs)
        assert np.array_equal(obs, features(info["state_key"]))
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        seen += 1
        if terminated or truncated:
            obs, info = env.reset()
    assert seen == 600


def test_reset_options_are_honoured(tmp_path):
    env = GridNavEnv(ROOM)
    obs, info = env.reset(seed=1, options={"start": (0, 2), "goal": (4, 0), "heading": 10})
    assert info["pose"] == (0, 2, 2) and info["goal"] == (4, 0)
    assert obs.tolist()[:2] == [0, 1]  # facing north, the goal 63 deg to the right
    assert info["distance"] == pytest.approx(np.hypot(4, 2))
    assert not info["success"] and not info["collision"]
    # A map as a Grid, as builtin:NAME and as a path.
    path = tmp_path / "strip.txt"
    path.write_text(format_ascii(parse_ascii("S..#\n...G\n")))
    for spec, name in [
        (parse_ascii("....\n....\n", name="tiny"), "tiny"),
        ("builtin:corridor", "corridor"),
        (str(path), "strip"),
    ]:
        _, info = env.reset(seed=2, options={"map": spec})
        assert env.grid.name == name
        assert env.grid.is_free(info["pose"][:2]) and env.grid.is_free(info["goal"])
    assert env.max_episode_steps == QLearningConfig().step_budget(env.grid)
    # One end given: the other is drawn from the cells joined to it, never the same cell.
    split = parse_ascii("..#...\n..#...\n")
    for seed in range(40):
        _, info = env.reset(seed=seed, options={"map": split, "start": (0, 1)})
        assert info["goal"][0] < 2 and info["goal"] != (0, 1)
        _, info = env.reset(seed=seed, options={"goal": (5, 0)})
        assert info["pose"][0] > 2 and info["pose"][:2] != (5, 0)


def test_seeds_reproduce():
    env = GridNavEnv("builtin:paper-20x20")
    first = [env.reset(seed=s)[1] for s in range(10)]
    again = [env.reset(seed=s)[1] for s in range(10)]
    assert [(i["pose"], i["goal"]) for i in first] == [(i["pose"], i["goal"]) for i in again]
    assert len({(i["pose"], i["goal"]) for i in first}) == 10
    a = GridNavEnv("builtin:paper-20x20")
    b = GridNavEnv("builtin:paper-20x20")
    a.reset(seed=7)
    b.reset(seed=7)
    pairs = [(a.reset()[1]["goal"], b.reset()[1]["goal"]) for _ in range(5)]
    assert all(x == y for x, y in pairs)


@pytest.mark.parametrize(
    ("options", "fault"),
    [
        ({"start": (1, 1), "goal": (4, 0)}, r"start \(1,1\) is on a blocked cell"),
        ({"start": (9, 0), "goal": (4, 0)}, r"start \(9,0\) is outside"),
        ({"start": (0, 0), "goal": (1, 1)}, "goal"),
        ({"start": (-1, 0)}, "outside"),
        ({"map": parse_ascii("..#.\n####\n"), "start": (3, 0)}, "joined to no other"),
    ],
)
def test_bad_start_or_goal_is_invalid_pose(options, fault):
    with pytest.raises(InvalidPose, match=fault):
        GridNavEnv(ROOM).reset(seed=0, options=options)


def test_bad_action_and_render_mode():
    env = GridNavEnv(ROOM)
    env.reset(seed=0)
    with pytest.raises(ArgumentError, match="Discrete"):
        env.step(7)
    with pytest.raises(ArgumentError, match="render_mode"):
        GridNavEnv(ROOM, render_mode="rgb")


# -- episode ends ---------------------------------------------------------------------------------


UNSHAPED = TrainConfig(reward=RewardConfig(shaping="none"))  # move 1, turn 0.25, goal 10, collision 1000


def test_terminated_on_reaching_the_goal():
    env = GridNavEnv(ROOM, UNSHAPED)
    env.reset(options={"start": (0, 0), "goal": (3, 0), "heading": Heading.EAST})
    rewards = []
    for i in range(3):
        _, reward, terminated, truncated, info = env.step(Action.FORWARD)
        rewards.append(reward)
        assert terminated == (i == 2) and not truncated
    assert info["success"] and not info["collision"] and info["pose"] == (3, 0, 0)
    assert rewards == [-1.0, -1.0, 9.0]  # the goal bonus once, on the last step


def test_terminated_on_a_collision():
    env = GridNavEnv(ROOM, UNSHAPED)
    env.reset(options={"start": (0, 1), "goal": (4, 2), "heading": Heading.EAST})
    assert env.action_mask()[Action.FORWARD] == 0  # the shield would not allow it...
    _, reward, terminated, truncated, info = env.step(Action.FORWARD)  # ...but the env obeys
    assert terminated and not truncated
    assert info["collision"] and not info["success"] and info["pose"] == (0, 1, 0)
    assert reward == -UNSHAPED.reward.collision_penalty  # the penalty alone, no distance moved
    env.reset(options={"start": (0, 0), "goal": (4, 2), "heading": Heading.NORTH})
    _, reward, terminated, _, info = env.step(Action.FORWARD)
    assert (
        terminated and info["collision"] and reward == -UNSHAPED.reward.collision_penalty
    )  # off the map too


def test_truncated_at_max_episode_steps():
    env = GridNavEnv(ROOM, max_episode_steps=5)
    env.reset(options={"start": (0, 0), "goal": (4, 2), "heading": 0})
    for i in range(5):
        _, _, terminated, truncated, _ = env.step(Action.LEFT45)
        assert not terminated and truncated == (i == 4)
    default = GridNavEnv(ROOM)
    assert default.max_episode_steps == 4 * (5 + 3)


def test_info_action_mask_is_the_scp_mask():
    rng = np.random.default_rng(3)
    for seed in range(8):
        grid = random_field(9, 9, 0.3, seed=seed, single_component=True)
        cc = seed % 2 == 1
        env = GridNavEnv(grid, TrainConfig(learning=QLearningConfig(corner_cutting=cc)))
        _, info = env.reset(seed=seed)
        for _ in range(60):
            x, y, h = info["pose"]
            expected = allowed_mask(grid, Pose(x, y, Heading(h)), info["goal"], corner_cutting=cc)
            assert info["action_mask"].dtype == env.action_masks().dtype == np.bool_
            assert np.array_equal(info["action_mask"], expected)
            assert np.array_equal(env.action_mask(), expected)
            allowed = np.flatnonzero(info["action_mask"])
            _, _, terminated, truncated, info = env.step(int(rng.choice(allowed)))
            assert not info["collision"]
            if terminated or truncated:
                _, info = env.reset()


# -- rendering ------------------------------------------------------------------------------------


def test_render_rgb_array_and_ansi():
    env = GridNavEnv(ROOM, render_mode="rgb_array", scale=4)
    env.reset(options={"start": (0, 2), "goal": (4, 0), "heading": Heading.NORTH})
    img = env.render()
    assert img.shape == (3 * 4, 5 * 4, 3) and img.dtype == np.uint8
    assert tuple(img[2 * 4, 0]) == (230, 40, 40)  # the robot
    assert tuple(img[0, 4 * 4 + 3]) == (40, 200, 60)  # the goal
    assert tuple(img[1 * 4 + 1, 1 * 4 + 1]) == (30, 30, 30)  # the obstacle
    text_env = GridNavEnv(ROOM, render_mode="ansi")
    text_env.reset(options={"start": (0, 2), "goal": (4, 0), "heading": Heading.NORTH})
    assert text_env.render().splitlines() == ["....G", ".#...", HEADING_ARROWS[2] + "...."]
    text_env.step(Action.FORWARD)
    text_env.step(Action.RIGHT90)
    assert text_env.render().splitlines() == ["....G", HEADING_ARROWS[0] + "#...", "+...."]
    assert GridNavEnv(ROOM).render() is None


# -- one definition of the rules --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("scp", "encoder"),
    [(True, "paper"), (False, "paper"), (True, "full"), (False, "paper-heading")],
)
def test_the_env_replays_the_training_loop_exactly(scp, encoder):
    grids = [
        random_field(10, 10, 0.2, seed=1, single_component=True),
        random_field(12, 8, 0.3, seed=2, single_component=True),
        load_map("builtin:four-rooms"),
    ]
    # Without the shield episodes are short (they end in walls), so run more of them.
    episodes = 150 if scp else 600
    learning = QLearningConfig(episodes=episodes, scp=scp, epsilon=0.3, start_goal="random", tolerance=0.0)
    config = TrainConfig(state=StateConfig(encoder=encoder), learning=learning)
    result = train(grids, config, seed=9, trace_capacity=100_000)
    trace = result.trace
    assert len(trace) == result.steps
    if not scp:
        assert result.training_collisions > 0
    envs = [GridNavEnv(g, config) for g in grids]
    bounds = np.searchsorted(trace[:, 5], np.arange(result.episodes + 1))
    checked = 0
    for ep in range(result.episodes):
        m = int(result.stats["map"][ep])
        env = envs[m]
        x, y, heading, gx, gy = (int(v) for v in result.starts[ep])
        _, info = env.reset(seed=ep, options={"start": (x, y), "goal": (gx, gy), "heading": heading})
        rows = trace[bounds[ep] : bounds[ep + 1]]
        assert len(rows) == result.stats["steps"][ep]
        terminated = truncated = False
        for key, action, reward, next_key, ended, _ in rows:
            assert info["state_key"] == int(key)
            if scp:
                assert info["action_mask"][int(action)] == 1
            _, r, terminated, truncated, info = env.step(int(action))
            assert r == reward  # exactly: the same compiled function computed both
            assert info["state_key"] == int(next_key)
            assert terminated == bool(ended)
            checked += 1
        assert info["success"] == bool(result.stats["success"][ep])
        assert info["collision"] == bool(result.stats["collision"][ep])
        assert truncated == (not terminated and len(rows) == config.learning.step_budget(grids[m]))
    assert checked == result.steps > 1000

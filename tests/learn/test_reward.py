"""The reward: the potential, its shaping, and each cost and bonus counted once where it belongs."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.reward import RING_BITS, RewardConfig, potential, step_reward
from qnav.learn.state import StateConfig
from qnav.learn.transition import make_rules, sense, transition
from qnav.planners.astar import AStar
from qnav.robot import Action, Heading, Pose, heading_towards, step
from qnav.robot.map_arrays import MapSet
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid

from ..strategies import grids_with_pair

ALL_FREE = np.uint32(2**24 - 1)
SQRT2 = math.sqrt(2.0)


class Driver:
    """Steps a robot with :func:`qnav.learn.transition.transition`, the learner's own rules."""

    def __init__(self, grid: Grid, reward: RewardConfig, gamma: float = 1.0) -> None:
        self.view = MapSet.build([grid]).view()
        self.rules = make_rules(StateConfig(), reward, gamma)

    def phi(self, x: int, y: int, h: int, goal: tuple[int, int]) -> float:
        return float(sense(self.view, self.rules, x, y, h, goal[0], goal[1])[2])

    def run(self, x: int, y: int, h: int, goal: tuple[int, int], actions) -> list[tuple]:
        """``(reward, moved, collided, reached)`` per action, stopping at a terminal step."""
        out = []
        phi = self.phi(x, y, h, goal)
        for a in actions:
            x, y, h, moved, hit, reached, _key, _rel, phi, r = transition(
                self.view, self.rules, x, y, h, int(a), goal[0], goal[1], phi
            )
            out.append((float(r), float(moved), bool(hit), bool(reached)))
            if hit or reached:
                break
        return out


def path_actions(grid: Grid, start: tuple[int, int], heading: int, goal: tuple[int, int]) -> list[Action]:
    """Actions that drive the A* path: turn left 45 until facing the next cell, then forward."""
    cells = AStar(grid).plan(start, goal).path
    actions = []
    for (x0, y0), (x1, y1) in itertools.pairwise(cells):
        want = int(heading_towards(x1 - x0, y1 - y0))
        while heading != want:
            actions.append(Action.LEFT45)
            heading = (heading + 1) % 8
        actions.append(Action.FORWARD)
    return actions


# -- the potential --------------------------------------------------------------------------------


def test_potential_known_values():
    params = RewardConfig().array()  # w_distance 1, w_bearing 0.5, w_clearance 0.25
    assert potential(params, 3.0, 90.0, ALL_FREE) == pytest.approx(-3.25)
    assert potential(params, 3.0, 90.0, np.uint32(0)) == pytest.approx(-3.5)
    assert potential(params, 0.0, 0.0, ALL_FREE) == 0.0
    # Only the 8 cells around the robot count, not the outer ring of the window.
    assert potential(params, 2.0, 10.0, RING_BITS) == potential(params, 2.0, 10.0, ALL_FREE)


@given(
    st.floats(0, 700),
    st.floats(1e-6, 100),
    st.floats(-179, 179),
    st.floats(1e-3, 1),
    st.integers(0, 2**24 - 1),
)
def test_potential_grows_when_nearer_facing_and_clearer(d, further, rel, turn, window):
    params = RewardConfig().array()
    w = np.uint32(window)
    phi = potential(params, d, rel, w)
    assert phi > potential(params, d + further, rel, w)
    assert phi > potential(params, d, math.copysign(abs(rel) + turn, rel), w)
    assert phi == potential(params, d, -rel, w)
    ring = int(RING_BITS)
    if window & ring != ring:
        assert potential(params, d, rel, np.uint32(window | ring)) > phi


def test_potential_on_real_poses():
    grid = parse_ascii(
        """
........
........
..#.....
........
"""
    )
    drive = Driver(grid, RewardConfig())
    goal = (7, 0)
    assert drive.phi(5, 1, 0, goal) > drive.phi(2, 1, 0, goal)  # nearer
    assert drive.phi(3, 1, 1, goal) > drive.phi(3, 1, 5, goal)  # facing the goal, not away
    # Clearer: (4, 3) and (2, 3) are both 3 below their goal, facing east (90 deg off), on the
    # bottom row (3 ring cells outside); (2, 3) also has the obstacle (2, 2) beside it.
    assert drive.phi(4, 3, 0, (4, 0)) == pytest.approx(-3 - 0.5 * 90 / 180 - 0.25 * 3 / 8)
    assert drive.phi(2, 3, 0, (2, 0)) == pytest.approx(-3 - 0.5 * 90 / 180 - 0.25 * 4 / 8)


# -- shaping ------------------------------------------------------------------------------------

ONLY_POTENTIAL = {
    "move_cost": 0.0,
    "turn_cost": 0.0,
    "step_cost": 0.0,
    "goal_bonus": 0.0,
    "collision_penalty": 0.0,
}


@given(grids_with_pair(max_side=14), st.integers(0, 7), st.integers(0, 2**32 - 1))
def test_potential_shaping_telescopes(case, heading, seed):
    grid, start, goal = case
    assume(start != goal and AStar(grid).plan(start, goal).success)
    drive = Driver(grid, RewardConfig(**ONLY_POTENTIAL))
    phi0 = drive.phi(*start, heading, goal)
    # Random driving with no shield: it ends at the goal, in a wall, or after 60 steps.
    actions = np.random.default_rng(seed).integers(0, 6, size=60)
    steps = drive.run(*start, heading, goal, actions)
    total = sum(s[0] for s in steps)
    if steps[-1][2] or steps[-1][3]:
        assert total == pytest.approx(-phi0, abs=1e-9)
    else:
        assert total == pytest.approx(drive.phi(*_end(grid, start, heading, actions), goal) - phi0, abs=1e-9)
    # Along the shortest path to the goal the shaped terms sum to -phi(start) too.
    path = drive.run(*start, heading, goal, path_actions(grid, start, heading, goal))
    assert path[-1][3]
    assert sum(s[0] for s in path) == pytest.approx(-phi0, abs=1e-9)


def _end(grid: Grid, start: tuple[int, int], heading: int, actions) -> tuple[int, int, int]:
    """Where ``actions`` leave the robot (none of them collides), by the robot's own move rule."""
    pose = Pose(*start, Heading(heading))
    for a in actions:
        pose = step(grid, pose, Action(int(a))).pose
    return pose.x, pose.y, int(pose.heading)


def test_shaping_difference_and_none():
    grid = parse_ascii("......\n.#....\n......\n")
    start, heading, goal = (0, 2), 0, (5, 0)
    actions = path_actions(grid, start, heading, goal)
    weights = dict(ONLY_POTENTIAL)
    difference = Driver(grid, RewardConfig(shaping="difference", **weights))
    steps = difference.run(*start, heading, goal, actions)
    # The paper's plain R(s') - R(s): the potential at the goal is not forced to 0.
    expected = difference.phi(*goal, 0, goal) - difference.phi(*start, heading, goal)
    assert steps[-1][3]
    assert sum(s[0] for s in steps) == pytest.approx(expected, abs=1e-12)
    none = Driver(grid, RewardConfig(shaping="none", **weights))
    assert all(s[0] == 0.0 for s in none.run(*start, heading, goal, actions))


# -- costs and bonuses ------------------------------------------------------------------------------

# Weights of distinct binary magnitudes, so a sum shows which terms are in it.
WEIGHTS = RewardConfig(
    shaping="none", move_cost=1.0, turn_cost=0.25, step_cost=0.125, goal_bonus=16.0, collision_penalty=64.0
)


GOAL_MAP = parse_ascii(
    """
....#
#...G
.....
"""
)


@pytest.mark.parametrize(
    ("x", "y", "heading", "action", "moved", "reward"),
    [
        (1, 1, 6, Action.FORWARD, 1.0, -1.0 - 0.125),  # south, orthogonal
        (1, 1, 7, Action.FORWARD, SQRT2, -SQRT2 - 0.125),  # south-east, diagonal
        (1, 1, 0, Action.LEFT45, 0.0, -0.25 - 0.125),
        (1, 1, 0, Action.RIGHT45, 0.0, -0.25 - 0.125),
        (1, 1, 0, Action.LEFT90, 0.0, -0.25 - 0.125),
        (1, 1, 0, Action.RIGHT90, 0.0, -0.25 - 0.125),
        (1, 1, 0, Action.REVERSE, 0.0, -0.25 - 0.125),
        (1, 1, 0, Action.STOP, 0.0, -0.25 - 0.125),  # waiting: charged as a turn, no distance
        (3, 1, 0, Action.FORWARD, 1.0, -1.0 - 0.125 + 16.0),  # east into the goal (4, 1)
        (3, 2, 1, Action.FORWARD, SQRT2, -SQRT2 - 0.125 + 16.0),  # north-east into the goal
        (3, 1, 1, Action.FORWARD, 0.0, -0.125 - 64.0),  # north-east into the wall (4, 0): no move
        (1, 1, 4, Action.FORWARD, 0.0, -0.125 - 64.0),  # west into the wall (0, 1)
        (0, 0, 2, Action.FORWARD, 0.0, -0.125 - 64.0),  # off the map
    ],
)
def test_each_cost_and_bonus_once(x, y, heading, action, moved, reward):
    ((r, distance, hit, reached),) = Driver(GOAL_MAP, WEIGHTS).run(x, y, heading, GOAL_MAP.goal, [action])
    assert r == pytest.approx(reward, abs=1e-12)
    assert distance == moved
    assert hit == (reward < -60)
    assert reached == (reward > 10)


def test_step_reward_terms_are_independent():
    params = WEIGHTS.array()
    base = step_reward(params, 1.0, 0.0, 0.0, 0.0, False, False, False)
    assert base == -0.125
    assert step_reward(params, 1.0, 0.0, 0.0, 1.0, False, False, False) - base == -1.0
    assert step_reward(params, 1.0, 0.0, 0.0, 0.0, True, False, False) - base == -0.25
    assert step_reward(params, 1.0, 0.0, 0.0, 0.0, False, True, False) - base == 16.0
    assert step_reward(params, 1.0, 0.0, 0.0, 0.0, False, False, True) - base == -64.0
    # Potential shaping: gamma * phi' - phi, with phi' = 0 at the end of an episode.
    shaped = RewardConfig(**ONLY_POTENTIAL).array()
    assert step_reward(shaped, 0.5, -4.0, -2.0, 1.0, False, False, False) == 3.0
    assert step_reward(shaped, 0.5, -4.0, -2.0, 1.0, False, True, False) == 4.0
    assert step_reward(shaped, 0.5, -4.0, -2.0, 0.0, False, False, True) == 4.0


def test_training_returns_are_exactly_the_counted_costs():
    """With no shaping, every episode's return is -length - turns - steps + bonus - penalty."""
    grids = [random_field(10, 10, 0.25, seed=s, single_component=True) for s in range(3)]
    config = TrainConfig(
        reward=WEIGHTS, learning=QLearningConfig(episodes=300, scp=False, epsilon=0.3, max_steps=40)
    )
    result = train(grids, config, seed=3)
    s = result.stats
    expected = (
        -1.0 * s["length"]
        - 0.25 * s["turns"]
        - 0.125 * s["steps"]
        + 16.0 * s["success"]
        - 64.0 * s["collision"]
    )
    assert np.allclose(s["return"], expected, rtol=0, atol=1e-9)
    assert s["success"].sum() > 0 and s["collision"].sum() > 0


# -- configuration ----------------------------------------------------------------------------------

WEIGHT_NAMES = (
    "w_distance",
    "w_bearing",
    "w_clearance",
    "move_cost",
    "turn_cost",
    "step_cost",
    "goal_bonus",
    "collision_penalty",
)


@pytest.mark.parametrize("name", WEIGHT_NAMES)
@pytest.mark.parametrize("value", [-0.5, float("nan"), float("inf"), "1"])
def test_reward_config_rejects_bad_weights(name, value):
    with pytest.raises(ArgumentError, match=name):
        RewardConfig(**{name: value})


def test_reward_config_rejects_unknown_shaping():
    with pytest.raises(ArgumentError, match="bogus"):
        RewardConfig(shaping="bogus")


def test_reward_config_array_order():
    config = RewardConfig(shaping="difference", **{n: float(i + 1) for i, n in enumerate(WEIGHT_NAMES)})
    assert config.array().tolist() == [1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    assert RewardConfig(w_distance=0).array()[1] == 0.0

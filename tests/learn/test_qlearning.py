"""Tabular Q-learning under the SCP: reproducibility, the paper's map, collisions without the
shield, many maps, random endpoints, the step budget, and optimality against value iteration."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.errors import ArgumentError, InvalidPose
from qnav.learn.qlearning import STAT_FIELDS, QLearningConfig, TrainConfig, train
from qnav.learn.state import StateConfig
from qnav.learn.transition import allowed, sense, transition
from qnav.planners.astar import AStar
from qnav.robot.map_arrays import MapSet
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
KEY, ACTION, REWARD, NEXT_KEY, TERMINATED, EPISODE = range(6)


def random_maps(n: int, size: int = 12, density: float = 0.2) -> list[Grid]:
    return [random_field(size, size, density, seed=s, single_component=True) for s in range(n)]


def episode_rows(trace: np.ndarray, episode: int) -> np.ndarray:
    return trace[trace[:, EPISODE] == episode]


# -- reproducibility --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("grids", "learning"),
    [
        ([PAPER], QLearningConfig()),
        (random_maps(3), QLearningConfig(episodes=400, start_goal="random", epsilon=0.5)),
    ],
    ids=["paper-fixed", "random-maps"],
)
def test_same_seed_same_table_other_seed_another(grids, learning):
    config = TrainConfig(learning=learning)
    a = train(grids, config, seed=11, trace_capacity=5000)
    b = train(grids, config, seed=11, trace_capacity=5000)
    c = train(grids, config, seed=12)
    for x, y in zip(a.table.export(), b.table.export(), strict=True):
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes()
    for name in STAT_FIELDS:
        assert a.stats[name].tobytes() == b.stats[name].tobytes(), name
    assert a.starts.tobytes() == b.starts.tobytes()
    assert a.trace.tobytes() == b.trace.tobytes()
    assert (a.episodes, a.states, a.converged) == (b.episodes, b.states, b.converged)
    other = c.table.export()
    assert any(
        x.shape != y.shape or x.tobytes() != y.tobytes() for x, y in zip(a.table.export(), other, strict=True)
    )
    assert c.starts.shape != a.starts.shape or c.starts.tobytes() != a.starts.tobytes()


# -- the paper's map with the defaults -------------------------------------------------------------


def test_paper_map_with_defaults_converges_without_collisions():
    result = train(PAPER, seed=0, trace_capacity=400_000)
    assert result.converged
    assert result.training_collisions == 0
    assert 100 <= result.episodes < QLearningConfig().episodes
    assert 500 <= result.states <= 5000
    # Converged means the last `patience` episodes changed no Q entry by more than `tolerance`.
    assert np.all(result.stats["max_dq"][-10:] <= 0.05)
    assert result.stats["max_dq"][:10].max() > 0.05
    # Every episode started on S = (1, 18) and aimed at G = (18, 1) of the map.
    assert np.all(result.starts[:, [0, 1, 3, 4]] == [1, 18, 18, 1])
    assert set(result.starts[:, 2].tolist()) == set(range(8))
    # By the end it reaches the goal nearly every time.
    tail = result.stats["success"][-len(result.stats["success"]) // 10 :]
    assert tail.mean() >= 0.9
    # The states counted are the table's rows, and the trace saw every one of them.
    assert result.states == len(result.table) == int(result.stats["new_states"].sum())
    trace = result.trace
    assert len(trace) == result.steps
    assert len(set(trace[:, KEY].tolist()) | set(trace[:, NEXT_KEY].tolist())) == result.states
    summary = result.summary()
    assert summary["training_collisions"] == 0 and summary["states"] == result.states
    assert summary["steps"] == int(result.stats["steps"].sum()) and summary["steps_per_second"] > 0


# -- without the shield --------------------------------------------------------------------------


def test_without_the_scp_collisions_happen_and_end_their_episode():
    config = TrainConfig(learning=QLearningConfig(scp=False, epsilon=0.3, episodes=1000))
    result = train(PAPER, config, seed=5, trace_capacity=400_000)
    collided = result.stats["collision"].astype(bool)
    assert result.training_collisions == collided.sum() > 0
    assert not np.any(collided & result.stats["success"].astype(bool))
    trace = result.trace
    assert len(trace) == result.steps  # the whole run is in the trace
    for ep in range(result.episodes):
        rows = episode_rows(trace, ep)
        assert len(rows) == result.stats["steps"][ep]
        # Nothing before the last step ended the episode...
        assert not rows[:-1, TERMINATED].any()
        if collided[ep]:
            # ...and the collision is the last step: forward into a wall, the pose unchanged.
            last = rows[-1]
            assert last[TERMINATED] == 1 and last[ACTION] == 0 and last[NEXT_KEY] == last[KEY]
    # Collisions come at different times, not only on the first step.
    assert len(set(result.stats["steps"][collided].tolist())) > 1


# -- many maps, random endpoints, the step budget -------------------------------------------------


def test_training_on_several_maps_uses_every_map_with_joined_random_endpoints():
    grids = [*random_maps(4, size=12, density=0.25), load_map("builtin:four-rooms")]
    config = TrainConfig(learning=QLearningConfig(episodes=600, tolerance=0.0))
    result = train(grids, config, seed=2)
    assert result.episodes == 600
    used = result.stats["map"].astype(int)
    assert set(used.tolist()) == set(range(len(grids)))
    assert [m["sha256"] for m in result.maps] == [g.digest() for g in grids]
    planners = [AStar(g) for g in grids]
    for ep in range(result.episodes):
        grid = grids[used[ep]]
        x, y, heading, gx, gy = result.starts[ep].tolist()
        assert grid.is_free((x, y)) and grid.is_free((gx, gy))
        assert (x, y) != (gx, gy)
        assert 0 <= heading < 8
        assert planners[used[ep]].plan((x, y), (gx, gy)).success, (grid.name, (x, y), (gx, gy))
    # Random endpoints really vary.
    assert len({tuple(s) for s in result.starts.tolist()}) > 500


def test_the_step_budget_is_respected_and_timeouts_are_not_successes():
    config = TrainConfig(learning=QLearningConfig(episodes=400, max_steps=12, start_goal="random"))
    result = train(random_maps(1, size=10), config, seed=4, trace_capacity=10_000)
    steps, success = result.stats["steps"], result.stats["success"].astype(bool)
    assert steps.max() == 12
    timeout = ~success & ~result.stats["collision"].astype(bool)
    assert timeout.sum() > 200 and success.sum() > 15
    assert np.all(steps[timeout] == 12)
    # A timeout's last step is not terminal (the time limit is not a state of the task).
    for ep in np.flatnonzero(timeout)[:50]:
        rows = episode_rows(result.trace, ep)
        assert len(rows) == 12 and not rows[:, TERMINATED].any()
    for ep in np.flatnonzero(success):
        rows = episode_rows(result.trace, ep)
        assert len(rows) == steps[ep] <= 12 and rows[-1, TERMINATED] == 1


def test_the_default_budget_is_steps_per_side_times_width_plus_height():
    corridor = load_map("builtin:corridor")  # 30x7
    config = TrainConfig(learning=QLearningConfig(episodes=300, steps_per_side=1))
    assert config.learning.step_budget(corridor) == 37
    result = train(corridor, config, seed=1)
    assert result.stats["steps"].max() == 37


def test_fixed_endpoints_and_their_errors():
    grid = parse_ascii("......\n.##...\n......\n")
    config = TrainConfig(learning=QLearningConfig(episodes=50, start_goal="fixed"))
    result = train(grid, config, seed=0, start=(0, 2), goal=(5, 0), heading=3)
    assert np.all(result.starts == [0, 2, 3, 5, 0])
    with pytest.raises(ArgumentError, match="start_goal"):
        train(grid, TrainConfig(learning=QLearningConfig(start_goal="random")), start=(0, 2), goal=(5, 0))
    with pytest.raises(ArgumentError, match="same cell"):
        train(grid, config, start=(0, 2), goal=(0, 2))
    with pytest.raises(InvalidPose, match="blocked"):
        train(grid, config, start=(1, 1), goal=(5, 0))
    with pytest.raises(ArgumentError, match="needs a start and goal"):
        train(grid, config)


# -- correctness: the learner finds the optimal policy of its own problem ---------------------


class ValueIteration:
    """V* over every (cell, heading) of one map with a fixed goal, by value iteration over the
    learner's own rules: the SCP's allowed actions, :func:`transition`'s reward and next pose."""

    def __init__(self, grid: Grid, goal: tuple[int, int], config: TrainConfig) -> None:
        view = MapSet.build([grid]).view()
        rules = config.rules()
        gamma = rules.gamma
        w, h = grid.width, grid.height
        n = w * h * 8
        self.succ = np.full((n, 7), -2, dtype=np.int64)  # -2 not allowed, -1 the goal
        self.reward = np.zeros((n, 7))
        self.keys = np.full(n, -1, dtype=np.int64)
        self.width = w
        for x, y in grid.free_cells().tolist():
            if (x, y) == goal:
                continue
            for heading in range(8):
                s = self.index(x, y, heading)
                key, rel, phi = sense(view, rules, x, y, heading, *goal)
                self.keys[s] = key
                mask = allowed(view, x, y, heading, rel, True)
                for a in range(7):
                    if not (mask >> a) & 1:
                        continue
                    x2, y2, h2, _, hit, reached, _, _, _, r = transition(
                        view, rules, x, y, heading, a, *goal, phi
                    )
                    assert not hit  # the SCP never drives into a wall
                    self.succ[s, a] = -1 if reached else self.index(x2, y2, h2)
                    self.reward[s, a] = r
        value = np.full(n, -np.inf)
        for _ in range(n + 1):  # optimal paths are simple, so this many sweeps suffice
            nxt = np.where(self.succ == -1, 0.0, value[np.maximum(self.succ, 0)])
            q = np.where(self.succ == -2, -np.inf, self.reward + gamma * nxt)
            new = q.max(axis=1)
            if np.array_equal(new, value):
                break
            value = new
        else:
            raise AssertionError("value iteration did not reach its fixed point")
        self.value = value

    def index(self, x: int, y: int, heading: int) -> int:
        return (y * self.width + x) * 8 + heading

    def greedy_return(self, table, s: int) -> float:
        """Follow the table's greedy choice (argmax over allowed, tried actions) to the goal."""
        total, steps = 0.0, 0
        while s != -1:
            row = table.row(int(self.keys[s]))
            assert row >= 0, f"state {s} never seen"
            tried = (self.succ[s] != -2) & (table.visits[row] > 0)
            assert tried.any(), f"no allowed action tried in state {s}"
            a = int(np.argmax(np.where(tried, table.q[row], -np.inf)))
            total += self.reward[s, a]
            s = int(self.succ[s, a])
            steps += 1
            assert steps <= len(self.keys), "the greedy policy loops"
        return total


CORRECTNESS_MAPS = {
    "open-6x6": "......\n......\n......\n......\n......\n......\n",
    "blocks-6x6": "......\n.##...\n.##.#.\n....#.\n.#....\n......\n",
    "wall-7x5": ".......\n.#####.\n.....#.\n####.#.\n.......\n",
}

# Exact Q*: with deterministic moves, alpha = 1 makes each update a Bellman backup, and the
# paper's purely random exploration (epsilon = 1) keeps trying every allowed action. A tolerance
# of 0 stops only after 2000 episodes in which no Q entry changed at all.
EXACT = QLearningConfig(
    episodes=30_000,
    start_goal="fixed",
    alpha="constant",
    alpha_constant=1.0,
    epsilon=1.0,
    tolerance=0.0,
    patience=2000,
)
# The default falling rate (visits, power 0.8, scale 50) with epsilon 0.5. Note: with the default
# epsilon 0.2 the greedy route on "blocks-6x6" was a little worse than optimal for some seeds
# even after 30,000 episodes (by 0.16): values start at 0, far below the true ones (about
# -phi(s) + goal bonus), so a detour that exploration has not walked end to end looks poor.
DEFAULT_RATE = QLearningConfig(
    episodes=30_000, start_goal="fixed", epsilon=0.5, tolerance=1e-4, patience=2000
)


def test_value_iteration_agrees_with_a_hand_computed_value():
    grid = parse_ascii(CORRECTNESS_MAPS["open-6x6"])
    vi = ValueIteration(grid, (5, 0), TrainConfig(state=StateConfig(encoder="full")))
    # From (0, 5) facing north-east: 5 diagonal steps, no turn, the goal dead ahead all the way.
    # The return is -phi(start) - 5 sqrt(2) + 10, and phi(start) = -5 sqrt(2) - 0.25 * 5/8 (5 of
    # the 8 cells around the corner are outside the map).
    assert vi.value[vi.index(0, 5, 1)] == pytest.approx(10 + 0.25 * 5 / 8, abs=1e-12)
    # Facing away (south-west): reverse (turn cost 0.25), then the same run; the potential there
    # is lower by the bearing term 0.5 * 180/180, which the return gives back.
    assert vi.value[vi.index(0, 5, 5)] == pytest.approx(10 + 0.25 * 5 / 8 + 0.5 - 0.25, abs=1e-12)


@pytest.mark.parametrize("learning", [EXACT, DEFAULT_RATE], ids=["alpha1-random", "visits-eps0.5"])
@pytest.mark.parametrize("name", CORRECTNESS_MAPS)
def test_greedy_policy_is_optimal_against_value_iteration(name, learning):
    grid = parse_ascii(CORRECTNESS_MAPS[name], name=name)
    start, goal = (0, grid.height - 1), (grid.width - 1, 0)
    config = TrainConfig(state=StateConfig(encoder="full"), learning=learning)
    vi = ValueIteration(grid, goal, config)
    result = train(grid, config, seed=1, start=start, goal=goal)  # heading random per episode
    assert result.training_collisions == 0
    assert set(result.starts[:, 2].tolist()) == set(range(8))
    for heading in range(8):
        s = vi.index(*start, heading)
        optimal = vi.value[s]
        assert np.isfinite(optimal)
        assert vi.greedy_return(result.table, s) == pytest.approx(optimal, abs=1e-6), heading
        if learning is EXACT:
            row = result.table.row(int(vi.keys[s]))
            tried = (vi.succ[s] != -2) & (result.table.visits[row] > 0)
            assert result.table.q[row][tried].max() == pytest.approx(optimal, abs=1e-9)
    if learning is EXACT:
        assert result.converged


def test_the_learning_rate_table_follows_the_loops_own_formula():
    """Counts inside the table and past it get alpha from one formula, evaluated one way."""
    from qnav.learn.qlearning import learning_rate

    for cfg in (QLearningConfig(), QLearningConfig(alpha_power=0.6, alpha_scale=7.0)):
        table = cfg.alpha_table(1 << 13)
        for n in (0, 1, 49, 50, 4095, 4096, 5000, (1 << 13) - 1):
            assert table[n] == learning_rate(n, 0, cfg.alpha_power, cfg.alpha_scale, cfg.alpha_constant)
        assert np.all(np.diff(table) < 0) and table[0] == 1.0
    constant = QLearningConfig(alpha="constant", alpha_constant=0.3).alpha_table(100)
    assert np.all(constant == 0.3)

"""Tabular Q-learning under the supplied control policy (paper Section IV, eq. 7).

    Q(s,a) <- (1 - alpha_n) Q(s,a) + alpha_n [r + gamma max_a' Q(s',a')]

``alpha_n`` falls with n, the number of earlier updates of (s, a):
``alpha_n = (1 + n/scale)**-power`` (power in (0.5, 1] keeps the Robbins-Monro conditions); a
constant alpha is an option. The max
runs over the actions the SCP allows in s' (the shielded action set, the one the robot really
has there); with the SCP off, over all six moving actions.

An episode (the paper's "training cycle") runs from a start until the goal (success), a collision
(failure, possible only with the SCP off) or the step budget (timeout, bootstrapped: a time
limit is not a terminal state). Training stops after ``patience`` consecutive unchanged
episodes, or at ``episodes``. Which episode counts as unchanged is the stopping rule
(:data:`STOP_RULES`): ``dq``, no Q entry moved by more than ``tolerance`` (strict: every first
update of a pair resets it, so it waits for exploration to run dry); ``policy``, no state was
added and no update changed its state's greedy action a*(s) (the paper's "unchanged for three
consecutive cycles", read on the table's states and its optimal actions); ``states``, no state
was added (the paper's "the size of the state table ... was same", alone).

Everything per step runs in one compiled function, :func:`qnav.learn.episodes.run_episodes`;
this module holds the settings and :func:`train`, which calls it.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.endpoints import episode_endpoints
from qnav.learn.episodes import (
    ALPHA_CONSTANT,
    STAT_FIELDS,
    EpisodeBuffers,
    EpisodeMaps,
    Learning,
    NetArrays,
    Stat,
    Stop,
    TableArrays,
    Trace,
    learning_rate,
    learning_rates,
    run_episodes,
)
from qnav.learn.geodesic import new_field, new_walls
from qnav.learn.network import Network
from qnav.learn.reward import RewardConfig
from qnav.learn.rng import make_state
from qnav.learn.state import StateConfig
from qnav.learn.stop_rules import STOP_RULES
from qnav.learn.table import QTable
from qnav.learn.transition import Rules, make_rules
from qnav.robot.actions import N_ACTIONS
from qnav.robot.known_modes import KNOWN_MODES
from qnav.robot.map_arrays import MapSet
from qnav.world.grid import Cell, Grid

log = logging.getLogger(__name__)

__all__ = [
    "DEFAULT_PATIENCE",
    "STAT_FIELDS",
    "STOPPED_BY_BUDGET",
    "STOPPED_BY_CAP",
    "STOP_RULES",
    "QLearningConfig",
    "TrainConfig",
    "TrainResult",
    "learning_rate",
    "train",
]


#: Each rule's patience when ``QLearningConfig.patience`` is ``None``: 10 episodes for ``dq``
#: (its old default), the paper's "three consecutive cycles" for the others.
DEFAULT_PATIENCE: dict[str, int] = {"dq": 10, "policy": 3, "states": 3}

#: ``TrainResult.stop_rule`` when the episode cap, not a rule, ended training.
STOPPED_BY_CAP = "episodes"

#: ``TrainResult.stop_rule`` when the environment-step budget (``train(step_budget=...)``) ended it.
STOPPED_BY_BUDGET = "steps"


@dataclass(frozen=True)
class QLearningConfig:
    """Learning settings. The defaults, and why:

    Attributes:
        episodes: the cap on training episodes.
        gamma: discount factor in (0, 1]. Default 1: the task is a shortest path with costs, and
            with gamma < 1 spinning in place forever can cost less, discounted, than paying for
            a long path (measured: greedy policies that loop).
        alpha: ``"visits"`` (the paper's falling rate, alpha_n = (1 + n/alpha_scale)**-alpha_power
            after n earlier updates of (s, a)) or ``"constant"``.
        alpha_power, alpha_scale: shape of the falling rate. The plain 1/(1+n)**p falls so fast
            that values far from the goal stop moving long before they are right; a scale of 50
            keeps alpha near 1 for the first visits and still satisfies Robbins-Monro.
        alpha_constant: the rate when ``alpha = "constant"``.
        epsilon: chance of a random action among the SCP's allowed ones, else the greedy one.
            1.0 is the paper's random exploration inside the SCP (exactly the SCP's own rule:
            a random rotation when blocked ahead, forward toward a goal within 45 degrees, else
            a random moving action); the default 0.2 follows the greedy route and refines it,
            and stops sooner on the paper map under every rule (docs/measurements.md).
        scp: explore under the SCP (no collisions); off gives epsilon-greedy over all moves,
            where collisions happen and end the episode.
        max_steps: step budget per episode; ``None`` gives ``steps_per_side * (width + height)``.
        steps_per_side: see ``max_steps``.
        stop_rule: which episode counts as unchanged, a name of :data:`STOP_RULES`: ``"dq"``
            (no |delta Q| above ``tolerance``), ``"policy"`` (no new state, no changed greedy
            action) or ``"states"`` (no new state). The default here stays ``"dq"`` (so suites,
            the demo and saved results keep their numbers; it waits for exploration to run dry
            and hits the cap on 32x32 maps with random starts and goals); ``qnav train``
            defaults to ``"states"``, the one rule of the three that ends training there
            (docs/measurements.md).
        tolerance: with ``stop_rule = "dq"``, the largest |delta Q| of an episode still counted
            as unchanged.
        patience: how many consecutive unchanged episodes mean converged; ``None`` gives the
            rule's own (:data:`DEFAULT_PATIENCE`: 10 for ``dq``, the paper's 3 for the others).
        start_goal: ``"fixed"`` (the given start and goal, else the map's own ``S``/``G``: the
            paper's setting), ``"random"`` (a new joined start and goal every episode), or
            ``"auto"``: fixed when a start and goal are given or every map has ``S`` and ``G``.
        corner_cutting: the move rule's corner-cutting switch.
        q_init: value of a state-action pair never updated.
        goal_radius: with random starts and goals, > 0 draws the goal first and then a start at
            most this path distance (cells, along the free cells) from it: the short legs
            global-local asks the policy to drive. 0 (default): any two joined cells.
        known: what the reward's path-distance potential (``RewardConfig.w_geodesic``) is taken
            over: ``"full"`` (default), the true map; ``"sensed"``, the map the robot believes
            in the episode, the walls its 5x5 window has shown it and every other cell free (the
            freespace assumption D* Lite and global-local plan under with ``--known sensed``), so
            a step toward what turns out to be a dead end is charged when the window shows it.
            Starts and goals are drawn on the true map either way.
    """

    episodes: int = 5000
    gamma: float = 1.0
    alpha: str = "visits"
    alpha_power: float = 0.8
    alpha_scale: float = 50.0
    alpha_constant: float = 0.1
    epsilon: float = 0.2
    scp: bool = True
    max_steps: int | None = None
    steps_per_side: int = 4
    stop_rule: str = "dq"
    tolerance: float = 0.05
    patience: int | None = None
    start_goal: str = "auto"
    corner_cutting: bool = False
    q_init: float = 0.0
    goal_radius: float = 0.0
    known: str = "full"

    def __post_init__(self) -> None:
        checks = [
            (self.episodes >= 1, "episodes must be at least 1"),
            (0 < self.gamma <= 1, "gamma must be in (0, 1]"),
            (self.alpha in ("visits", "constant"), "alpha must be 'visits' or 'constant'"),
            (0 < self.alpha_power <= 1, "alpha_power must be in (0, 1]"),
            (self.alpha_scale > 0, "alpha_scale must be > 0"),
            (0 < self.alpha_constant <= 1, "alpha_constant must be in (0, 1]"),
            (0 <= self.epsilon <= 1, "epsilon must be in [0, 1]"),
            (self.max_steps is None or self.max_steps >= 1, "max_steps must be at least 1"),
            (self.steps_per_side >= 1, "steps_per_side must be at least 1"),
            (self.stop_rule in STOP_RULES, f"stop_rule must be one of {', '.join(STOP_RULES)}"),
            (self.tolerance >= 0, "tolerance must be >= 0"),
            (self.patience is None or self.patience >= 1, "patience must be at least 1"),
            (
                self.start_goal in ("auto", "random", "fixed"),
                "start_goal must be 'auto', 'random' or 'fixed'",
            ),
            (math.isfinite(self.q_init), "q_init must be finite"),
            (
                # 1.5 so that every start region holds a cell that near (a diagonal step away)
                math.isfinite(self.goal_radius) and (self.goal_radius == 0 or self.goal_radius >= 1.5),
                "goal_radius must be 0 (off) or at least 1.5 cells",
            ),
            (self.known in KNOWN_MODES, f"known must be one of {', '.join(KNOWN_MODES)}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ArgumentError(f"Q-learning config: {message}")

    @property
    def stop_patience(self) -> int:
        """``patience``, or the stopping rule's own when it is ``None``."""
        return self.patience if self.patience is not None else DEFAULT_PATIENCE[self.stop_rule]

    def alpha_table(self, size: int = 1 << 16) -> np.ndarray:
        """alpha_n for n = 0 .. size-1, which the compiled loop looks up (pow is slow). The
        entries come from the loop's own :func:`learning_rate`, so a count in the table and one
        past it follow one formula, evaluated the same way on every processor (numpy's
        vectorised pow differs from the scalar one in the last bit)."""
        return learning_rates(size, *self._alpha_args())

    def _alpha_args(self) -> tuple[int, float, float, float]:
        mode = ALPHA_CONSTANT if self.alpha == "constant" else 0
        return mode, self.alpha_power, self.alpha_scale, self.alpha_constant

    def step_budget(self, grid: Grid) -> int:
        """The step budget of an episode on ``grid``."""
        return (
            self.max_steps if self.max_steps is not None else self.steps_per_side * (grid.width + grid.height)
        )


@dataclass(frozen=True)
class TrainConfig:
    """Everything that shapes a training run: state encoding, reward and learning settings."""

    state: StateConfig = field(default_factory=StateConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    learning: QLearningConfig = field(default_factory=QLearningConfig)

    def rules(self) -> Rules:
        """The compiled rules' view of this config (:class:`~qnav.learn.transition.Rules`)."""
        return make_rules(self.state, self.reward, self.learning.gamma)


@dataclass
class TrainResult:
    """What a training run produced and measured.

    ``stats`` maps each of :data:`STAT_FIELDS` to a per-episode array (learning curves);
    ``starts`` is ``(episodes, 5)``: start x, y, heading, goal x, goal y of each episode.
    ``stop_rule`` is the name of the rule that ended training, or :data:`STOPPED_BY_CAP`.
    """

    table: QTable
    config: TrainConfig
    seed: int
    maps: list[dict[str, object]]
    stats: dict[str, np.ndarray]
    starts: np.ndarray
    converged: bool
    seconds: float
    trace: np.ndarray | None = None
    stop_rule: str = STOPPED_BY_CAP

    @property
    def episodes(self) -> int:
        return int(self.starts.shape[0])

    @property
    def states(self) -> int:
        """Distinct states seen (the paper's 1021)."""
        return len(self.table)

    @property
    def steps(self) -> int:
        return int(self.stats["steps"].sum())

    @property
    def training_collisions(self) -> int:
        return int(self.stats["collision"].sum())

    @property
    def timeouts(self) -> int:
        """Episodes that ended on the step budget (neither the goal nor a collision)."""
        return int(np.sum((self.stats["success"] == 0) & (self.stats["collision"] == 0)))

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else float("nan")

    def summary(self) -> dict[str, object]:
        """The figures ``qnav train`` prints."""
        return {
            "converged": self.converged,
            "stop_rule": self.stop_rule,
            "episodes": self.episodes,
            "states": self.states,
            "training_collisions": self.training_collisions,
            "successes": int(self.stats["success"].sum()),
            "timeouts": self.timeouts,
            "steps": self.steps,
            "seconds": self.seconds,
            "steps_per_second": self.steps_per_second,
        }


def train(
    grids: Grid | Sequence[Grid],
    config: TrainConfig | None = None,
    seed: int = 0,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    heading: int | None = None,
    table: QTable | None = None,
    trace_capacity: int = 0,
    network: Network | None = None,
    progress: Callable[[int, dict[str, float]], None] | None = None,
    chunk: int = 16,
    step_budget: int | None = None,
) -> TrainResult:
    """Q-learning on ``grids`` (one map or many) until convergence or the episode cap.

    Args:
        grids: the training maps; each episode picks one at random.
        config: all settings (defaults: :class:`TrainConfig`).
        seed: every random choice flows from it; the same seed gives a byte-identical table.
        start, goal, heading: with ``start_goal="fixed"``, the episode start (heading random if
            ``None``) and goal; default the map's own ``S``/``G``.
        table: continue training this table (the hybrid cycle) instead of a new one.
        trace_capacity: record up to this many transitions (key, action, reward, next key,
            terminated, episode) in ``result.trace``, to check the environment against.
        network: with a network, episodes are guided by it in states the table has not tried
            (the hybrid cycle, :mod:`qnav.learn.hybrid`); exploration and updates are otherwise the same.
        progress: called after each chunk of episodes with the episodes done so far and the
            last chunk's success rate and mean steps.
        step_budget: stop once this many environment steps (all episodes together) are spent;
            the last episode is cut at the budget (a timeout: bootstrapped, as a time limit is
            not a terminal state), so ``result.steps`` never exceeds it. ``None``: no budget
            (the episodes and results are exactly those of a run without one).
    """
    grids = [grids] if isinstance(grids, Grid) else list(grids)
    config = config or TrainConfig()
    cfg = config.learning
    if step_budget is not None and step_budget < 0:
        raise ArgumentError(f"step budget {step_budget} must be >= 0")
    maps = MapSet.build(grids, cfg.corner_cutting)
    fixed_start, fixed_goal = episode_endpoints(grids, cfg.start_goal, start, goal, heading)
    budgets = np.array([cfg.step_budget(g) for g in grids], dtype=np.int64)
    orig_budgets = budgets.copy()
    continued = table
    table = table if table is not None else QTable(4096, cfg.q_init)
    stats = np.zeros((cfg.episodes, len(STAT_FIELDS)), dtype=np.float64)
    starts = np.zeros((cfg.episodes, 5), dtype=np.int64)
    trace = np.zeros((trace_capacity, 6), dtype=np.float64)
    trace_len = np.zeros(1, dtype=np.int64)
    rng, calm = make_state(seed), np.zeros(1, dtype=np.int64)
    done, converged = 0, False
    table.reserve(int(budgets.max()) + 1)
    episode_maps = EpisodeMaps(
        maps.moves,
        maps.windows,
        maps.offset,
        maps.width,
        maps.height,
        maps.free,
        maps.free_offset,
        maps.region_start,
        maps.region_end,
        fixed_start,
        fixed_goal,
        budgets,
    )
    mode, power, scale, constant = cfg._alpha_args()
    guided = cfg.goal_radius > 0 or config.reward.w_geodesic > 0  # path distances needed
    sensed = cfg.known == "sensed"
    if sensed and not config.reward.w_geodesic > 0:
        raise ArgumentError(
            "Q-learning config: known = 'sensed' changes only the path-distance potential, "
            "which is off: set the reward's w_geodesic above 0"
        )
    cells = int((maps.width * maps.height).max())
    learning = Learning(
        config.rules(),
        cfg.alpha_table(),
        mode,
        power,
        scale,
        constant,
        cfg.epsilon,
        cfg.scp,
        cfg.tolerance,
        cfg.stop_patience,
        int(STOP_RULES[cfg.stop_rule]),
        float(cfg.goal_radius),
        float(config.reward.w_geodesic),
        new_field(cells if guided else 0),
        sensed,
        cfg.corner_cutting,
        new_walls(cells if sensed else 0),
    )
    if network is not None:
        weights = (network.w1, network.b1, network.w2, network.b2)
    else:
        weights = (np.zeros((1, 28)), np.zeros(1), np.zeros((7, 1)), np.zeros(7))
    net = NetArrays(
        network is not None,
        *weights,
        network is not None and network.rule == "paper",
        np.zeros((3, max(28, weights[0].shape[0], N_ACTIONS))),
    )

    def run(want: int) -> tuple[int, int]:
        # The table's arrays are taken anew each call: reserve() may have replaced them.
        arrays = TableArrays(table.keys, table.q, table.visits, table.size)
        out = EpisodeBuffers(
            calm, rng, stats[done : done + want], starts[done : done + want], trace, trace_len
        )
        return run_episodes(episode_maps, arrays, learning, net, out, want)

    run(0)  # compile, or load the cached machine code, outside the timed part
    # A continued table (a hybrid cycle's few episodes) logs at DEBUG: the cycles report themselves.
    level = logging.INFO if continued is None else logging.DEBUG
    log.log(
        level,
        "q-learning on %d map(s): at most %d episodes, stop rule %s, seed %d",
        len(grids),
        cfg.episodes,
        cfg.stop_rule,
        seed,
    )
    t0 = time.perf_counter()
    longest = int(budgets.max())
    spent = 0  # environment steps so far (counted only under a step budget)
    while done < cfg.episodes and not converged:
        want = min(chunk, cfg.episodes - done)
        if step_budget is not None:
            left = step_budget - spent
            if left <= 0:
                break
            # Whole chunks while even all-timeout episodes fit; then one episode at a time,
            # each cut to what is left (every map's budget capped in place: the loop reads it).
            want = min(want, max(1, left // longest))
            np.minimum(orig_budgets, left, out=budgets)
        table.reserve(int(budgets.max()) + 1)
        t_chunk = time.perf_counter()
        traced = int(trace_len[0])
        ran, code = run(want)
        trace[traced : trace_len[0], Trace.EPISODE] += (
            done  # the compiled loop numbers this call's episodes from 0
        )
        # Grow the chunks while they are short, so call overhead stays negligible.
        if time.perf_counter() - t_chunk < 0.05:
            chunk = min(chunk * 2, 1 << 16)
        if step_budget is not None:
            spent += int(stats[done : done + ran, Stat.STEPS].sum())
        done += ran
        converged = code == Stop.CONVERGED
        if progress is not None and ran:
            recent = stats[done - ran : done]
            progress(
                done,
                {
                    "success": float(recent[:, Stat.SUCCESS].mean()),
                    "steps": float(recent[:, Stat.STEPS].mean()),
                    "states": float(len(table)),
                },
            )
    seconds = time.perf_counter() - t0
    by_budget = _cap_reason(done, cfg.episodes, step_budget) == STOPPED_BY_BUDGET
    why = "step budget" if by_budget else "episode cap"
    log.log(
        level,
        "q-learning %s after %d episodes: %d states, %.2f s",
        f"converged ({cfg.stop_rule})" if converged else f"stopped by its {why}",
        done,
        len(table),
        seconds,
    )
    return TrainResult(
        table=table,
        config=config,
        seed=seed,
        maps=[
            {"name": g.name, "source": g.source, "sha256": g.digest(), "width": g.width, "height": g.height}
            for g in grids
        ],
        stats={name: stats[:done, i].copy() for i, name in enumerate(STAT_FIELDS)},
        starts=starts[:done].copy(),
        converged=converged,
        seconds=seconds,
        trace=trace[: trace_len[0]].copy() if trace_capacity else None,
        stop_rule=cfg.stop_rule if converged else _cap_reason(done, cfg.episodes, step_budget),
    )


def _cap_reason(done: int, episodes: int, step_budget: int | None) -> str:
    """What ended an unconverged run: the step budget, unless the episode cap came first."""
    return STOPPED_BY_BUDGET if step_budget is not None and done < episodes else STOPPED_BY_CAP

"""Tabular Q-learning under the supplied control policy (paper Section IV, eq. 7; SPEC section 5).

    Q(s,a) <- (1 - alpha_n) Q(s,a) + alpha_n [r + gamma max_a' Q(s',a')]

``alpha_n`` falls with n, the number of earlier updates of (s, a):
``alpha_n = (1 + n/scale)**-power`` (power in (0.5, 1] keeps the Robbins-Monro conditions); a
constant alpha is an option. The max
runs over the actions the SCP allows in s' (the shielded action set, the one the robot really
has there); with the SCP off, over all six moving actions.

An episode (the paper's "training cycle") runs from a start until the goal (success), a collision
(failure, possible only with the SCP off) or the step budget (timeout, bootstrapped: a time
limit is not a terminal state). Training stops when no Q entry changed by more than
``tolerance`` during ``patience`` consecutive episodes, or at ``episodes``.

Everything per step runs in one compiled function with the state as an integer, the Q-table as
numpy arrays (:mod:`qnav.learn.table`) and the maps precomputed (:mod:`qnav.learn.mapset`): no
Python work per step.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numba
import numba.core.cpu
import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.dynamics import allowed, sense_toward, transition_toward
from qnav.learn.mapset import MapSet
from qnav.learn.network import Network, scores_into
from qnav.learn.reward import RewardConfig
from qnav.learn.rng import make_state, rand_below, rand_unit
from qnav.learn.scp import FORWARD_ONLY
from qnav.learn.state import StateConfig, encode_sensed, goal_direction, goal_distance
from qnav.learn.table import QTable, find_or_insert
from qnav.robot.actions import N_ACTIONS
from qnav.world.grid import Cell, Grid

STOP_CONVERGED = 1
STOP_TABLE_FULL = 2


@dataclass(frozen=True)
class QLearningConfig:
    """Learning settings (SPEC section 5). The defaults, and why:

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
            1.0 is the paper's purely random exploration; the default 0.2 follows the greedy
            route and refines it, and converged about three times sooner in our runs.
        scp: explore under the SCP (no collisions); off gives epsilon-greedy over all moves,
            where collisions happen and end the episode.
        max_steps: step budget per episode; ``None`` gives ``steps_per_side * (width + height)``.
        steps_per_side: see ``max_steps``.
        tolerance: largest |delta Q| of an episode still counted as unchanged.
        patience: how many consecutive unchanged episodes mean converged.
        start_goal: ``"fixed"`` (the given start and goal, else the map's own ``S``/``G``: the
            paper's setting), ``"random"`` (a new joined start and goal every episode), or
            ``"auto"``: fixed when a start and goal are given or every map has ``S`` and ``G``.
        corner_cutting: the move rule's corner-cutting switch.
        q_init: value of a state-action pair never updated.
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
    tolerance: float = 0.05
    patience: int = 10
    start_goal: str = "auto"
    corner_cutting: bool = False
    q_init: float = 0.0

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
            (self.tolerance >= 0, "tolerance must be >= 0"),
            (self.patience >= 1, "patience must be at least 1"),
            (
                self.start_goal in ("auto", "random", "fixed"),
                "start_goal must be 'auto', 'random' or 'fixed'",
            ),
            (math.isfinite(self.q_init), "q_init must be finite"),
        ]
        for ok, message in checks:
            if not ok:
                raise ArgumentError(f"Q-learning config: {message}")

    def alpha_table(self, size: int = 1 << 16) -> np.ndarray:
        """alpha_n for n = 0 .. size-1, which the compiled loop looks up (pow is slow). The
        entries come from the loop's own :func:`learning_rate`, so a count in the table and one
        past it follow one formula, evaluated the same way on every processor (numpy's
        vectorised pow differs from the scalar one in the last bit)."""
        return _learning_rates(size, *self._alpha_args())

    def _alpha_args(self) -> tuple[int, float, float, float]:
        return 1 if self.alpha == "constant" else 0, self.alpha_power, self.alpha_scale, self.alpha_constant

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


# -- the compiled loop -------------------------------------------------------------------------


@numba.njit(cache=True, nogil=True, inline="always")
def learning_rate(n: int, mode: int, power: float, scale: float, constant: float) -> float:
    """alpha_n after ``n`` earlier updates: ``(1 + n/scale)**-power``, or ``constant`` (mode 1)."""
    return constant if mode == 1 else (1.0 + n / scale) ** -power


@numba.njit(cache=True, nogil=True)
def _learning_rates(size: int, mode: int, power: float, scale: float, constant: float) -> np.ndarray:
    out = np.empty(size)
    for n in range(size):
        out[n] = learning_rate(n, mode, power, scale, constant)
    return out


#: For each 7-bit action mask: how many actions it allows, and the k-th allowed action.
_MASK_COUNT = np.array([bin(m).count("1") for m in range(128)], dtype=np.int64)
_MASK_NTH = np.array(
    [
        [[a for a in range(7) if m >> a & 1][k] if k < bin(m).count("1") else -1 for k in range(7)]
        for m in range(128)
    ],
    dtype=np.int64,
)
#: Added to a row of Q before a max over the allowed actions: 0 where mask ``m`` allows the
#: action, -inf where not. A sum and a max instead of a test per action, which the processor
#: would mispredict (the masks change from step to step).
_MASK_FLOOR = np.array([[0.0 if m >> a & 1 else -np.inf for a in range(7)] for m in range(128)])


@numba.njit(cache=True, nogil=True, inline="always")
def _pick(mask: int, q: np.ndarray, row: int, epsilon: float, rng: np.uint64) -> tuple[int, np.uint64]:
    """``(action, next generator state)``: an allowed action, forced, random (chance ``epsilon``)
    or greedy on ``q[row]`` (lowest index on ties)."""
    if mask == FORWARD_ONLY:
        return 0, rng
    explore = epsilon >= 1.0
    if not explore:
        rng, u = rand_unit(rng)
        explore = u < epsilon
    if explore:
        rng, k = rand_below(rng, _MASK_COUNT[mask])
        return _MASK_NTH[mask, k], rng
    # A tournament, lower indices on the left so that ties go to them: three rounds of
    # comparisons instead of a chain of seven, which sits on the step's critical path.
    v0, a0 = _better(q[row, 0] + _MASK_FLOOR[mask, 0], 0, q[row, 1] + _MASK_FLOOR[mask, 1], 1)
    v2, a2 = _better(q[row, 2] + _MASK_FLOOR[mask, 2], 2, q[row, 3] + _MASK_FLOOR[mask, 3], 3)
    v4, a4 = _better(q[row, 4] + _MASK_FLOOR[mask, 4], 4, q[row, 5] + _MASK_FLOOR[mask, 5], 5)
    v6, a6 = q[row, 6] + _MASK_FLOOR[mask, 6], 6
    v0, a0 = _better(v0, a0, v2, a2)
    v4, a4 = _better(v4, a4, v6, a6)
    v0, a0 = _better(v0, a0, v4, a4)
    return (a0 if v0 > -np.inf else -1), rng


@numba.njit(cache=True, nogil=True, inline="always")
def _better(v: float, a: int, w: float, b: int) -> tuple[float, int]:
    """``(w, b)`` if ``w > v``, else ``(v, a)``: ties keep the left (lower) action."""
    right = w > v
    return (w if right else v), (b if right else a)


@numba.njit(cache=True, nogil=True, inline="always")
def _best_allowed(mask: int, q: np.ndarray, row: int) -> float:
    """max of ``q[row, a]`` over the actions ``a`` that ``mask`` allows."""
    best = -np.inf
    for a in range(N_ACTIONS):
        best = max(best, q[row, a] + _MASK_FLOOR[mask, a])
    return best


@numba.njit(cache=True, nogil=True, inline="always")
def _untried(mask: int, visits: np.ndarray, row: int) -> bool:
    """True if none of the allowed actions was ever updated in state ``row``."""
    for a in range(N_ACTIONS):
        if (mask >> a) & 1 and visits[row, a] > 0:
            return False
    return True


# Without numba's reference counting (``_nrt=False``, numba's own switch): the counts it puts
# around arrays handed to helpers inside the loop are atomic instructions it cannot prune in
# branching code (numba issue #2350), and they took a third of the time of a step. The loop
# allocates nothing, so it needs none: the network's scores go into buffers the caller gives.
# The switch is not public; should a numba release drop it, the loop runs (slower) with counts.
_NO_REFCOUNTS = {"_nrt": False} if hasattr(numba.core.cpu.CPUTargetOptions, "_nrt") else {}


@numba.njit(cache=True, nogil=True, **_NO_REFCOUNTS)
def run_episodes(
    moves,
    windows,
    map_offset,
    map_width,
    map_height,
    free,
    free_offset,
    region_start,
    region_end,
    fixed_start,
    fixed_goal,  # int64 [n_maps, 3] (x, y, heading or -1) and [n_maps, 2]; x < 0: random
    max_steps,  # int64 [n_maps]
    kind,
    distance_edges,
    angle_edges,
    keys,
    q,
    visits,
    size,
    reward_params,
    gamma,
    alpha_table,  # float64: alpha_n for the first counts n
    alpha_mode,
    alpha_power,
    alpha_scale,
    alpha_constant,
    epsilon,
    use_scp,
    tolerance,
    patience,
    calm,  # calm[0]: consecutive unchanged episodes so far
    rng,
    n_episodes,
    ep_stats,  # float64 [n_episodes, 9], columns as STAT_FIELDS
    ep_start,  # int64 [n_episodes, 5]: x, y, heading, goal x, goal y
    trace,  # float64 [cap, 6]: key, action, reward, next key, terminated, episode (cap 0: off)
    trace_len,  # int64 [1]
    use_net,  # bool: let the network choose in states the table has not tried (the hybrid cycle)
    net_w1,
    net_b1,
    net_w2,
    net_b2,
    net_paper,  # bool: the network's scores are the paper rule's prototype distances
    net_buffers,  # float64 [3, max(28, hidden, 7)]: the network's input, hidden layer, scores
):
    """Run up to ``n_episodes``; returns ``(episodes run, stop code)``. Stops early when the
    table could fill during the next episode (stop code 2: grow it and call again) or on
    convergence (stop code 1)."""
    n_maps = map_offset.size
    capacity = keys.size
    # Tuples and a plain integer in the loop, not arrays: values the compiler keeps in registers.
    de = (distance_edges[0], distance_edges[1], distance_edges[2], distance_edges[3], distance_edges[4])
    ae = (angle_edges[0], angle_edges[1], angle_edges[2], angle_edges[3], angle_edges[4])
    rp = (
        reward_params[0],
        reward_params[1],
        reward_params[2],
        reward_params[3],
        reward_params[4],
        reward_params[5],
        reward_params[6],
        reward_params[7],
        reward_params[8],
    )
    state = rng[0]
    for ep in range(n_episodes):
        m = 0
        if n_maps > 1:
            state, m = rand_below(state, n_maps)
        budget = max_steps[m]
        if 2 * (size[0] + budget + 1) > capacity:
            rng[0] = state
            return ep, 2
        w = map_width[m]
        base = map_offset[m]
        # Start and goal: fixed, or random within one connected region.
        if fixed_start[m, 0] >= 0:
            x, y = fixed_start[m, 0], fixed_start[m, 1]
            gx, gy = fixed_goal[m, 0], fixed_goal[m, 1]
            h = fixed_start[m, 2]
            if h < 0:
                state, h = rand_below(state, 8)
        else:
            lo, hi = free_offset[m], free_offset[m + 1]
            state, i = rand_below(state, hi - lo)
            i += lo
            j = i
            while j == i:
                state, j = rand_below(state, region_end[i] - region_start[i])
                j += region_start[i]
            x, y = free[i] % w, free[i] // w
            gx, gy = free[j] % w, free[j] // w
            state, h = rand_below(state, 8)
        ep_start[ep, 0], ep_start[ep, 1], ep_start[ep, 2] = x, y, h
        ep_start[ep, 3], ep_start[ep, 4] = gx, gy

        states_before = size[0]
        height = map_height[m]
        direction, distance = goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
        key, rel, phi = sense_toward(
            windows, base, w, height, x, y, h, gx, gy, direction, distance, kind, de, ae, rp
        )
        row = find_or_insert(keys, size, key)
        steps, ret, max_dq, length, turns = 0, 0.0, 0.0, 0.0, 0
        success, collision = False, False
        mask = allowed(moves, base, w, x, y, h, rel, use_scp)
        while steps < budget:
            if use_net and _untried(mask, visits, row):
                # The hybrid cycle: where the table knows nothing, the network chooses.
                paper_key = key
                if kind != 0:
                    paper_key = encode_sensed(
                        0,
                        windows[base + y * w + x],
                        x,
                        y,
                        h,
                        gx,
                        gy,
                        w,
                        height,
                        rel,
                        distance,
                        de,
                        ae,
                    )
                scores_into(paper_key, net_w1, net_b1, net_w2, net_b2, net_paper, net_buffers)
                a, state = _pick(mask, net_buffers, 2, epsilon, state)
            else:
                a, state = _pick(mask, q, row, epsilon, state)
            x2, y2, h2, moved, hit, reached, key2, rel2, phi2, r, direction2, distance2 = transition_toward(
                moves,
                windows,
                base,
                w,
                height,
                x,
                y,
                h,
                a,
                gx,
                gy,
                phi,
                direction,
                distance,
                kind,
                de,
                ae,
                rp,
                gamma,
            )
            terminal = reached or hit
            row2 = row if hit else find_or_insert(keys, size, key2)
            mask2 = mask
            if terminal:
                target = r
            else:
                mask2 = allowed(moves, base, w, x2, y2, h2, rel2, use_scp)
                target = r + gamma * _best_allowed(mask2, q, row2)
            n = visits[row, a]
            if n < alpha_table.size:  # pow() is slow; the common counts are looked up
                alpha = alpha_table[n]
            else:
                alpha = learning_rate(n, alpha_mode, alpha_power, alpha_scale, alpha_constant)
            old = q[row, a]
            new = old + alpha * (target - old)
            q[row, a] = new
            visits[row, a] = n + 1
            dq = abs(new - old)
            if dq > max_dq:
                max_dq = dq
            t = trace_len[0]
            if t < trace.shape[0]:
                trace[t, 0], trace[t, 1], trace[t, 2] = key, a, r
                trace[t, 3], trace[t, 4], trace[t, 5] = key2, terminal, ep
                trace_len[0] = t + 1
            ret += r
            steps += 1
            length += moved
            turns += a != 0
            if terminal:
                success, collision = reached, hit
                break
            x, y, h, rel, phi, key, row, mask = x2, y2, h2, rel2, phi2, key2, row2, mask2
            direction, distance = direction2, distance2
        ep_stats[ep, 0], ep_stats[ep, 1], ep_stats[ep, 2] = steps, ret, success
        ep_stats[ep, 3], ep_stats[ep, 4], ep_stats[ep, 5] = collision, max_dq, size[0] - states_before
        ep_stats[ep, 6], ep_stats[ep, 7], ep_stats[ep, 8] = length, turns, m
        calm[0] = calm[0] + 1 if max_dq <= tolerance else 0
        if calm[0] >= patience:
            rng[0] = state
            return ep + 1, 1
    rng[0] = state
    return n_episodes, 0


# -- the Python driver -------------------------------------------------------------------------

STAT_FIELDS = ("steps", "return", "success", "collision", "max_dq", "new_states", "length", "turns", "map")


@dataclass
class TrainResult:
    """What a training run produced and measured.

    ``stats`` maps each of :data:`STAT_FIELDS` to a per-episode array (learning curves);
    ``starts`` is ``(episodes, 5)``: start x, y, heading, goal x, goal y of each episode.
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
    def steps_per_second(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else float("nan")

    def summary(self) -> dict[str, object]:
        """The figures ``qnav train`` prints."""
        return {
            "converged": self.converged,
            "episodes": self.episodes,
            "states": self.states,
            "training_collisions": self.training_collisions,
            "successes": int(self.stats["success"].sum()),
            "steps": self.steps,
            "seconds": self.seconds,
            "steps_per_second": self.steps_per_second,
        }


def _endpoints(
    grids: Sequence[Grid], cfg: QLearningConfig, start: Cell | None, goal: Cell | None, heading: int | None
) -> tuple[np.ndarray, np.ndarray]:
    fs = np.full((len(grids), 3), -1, dtype=np.int64)
    fg = np.full((len(grids), 2), -1, dtype=np.int64)
    mode = cfg.start_goal
    if mode == "auto":
        given = start is not None or goal is not None
        mode = (
            "fixed" if given or all(g.start is not None and g.goal is not None for g in grids) else "random"
        )
    if mode == "random":
        if start is not None or goal is not None:
            raise ArgumentError("a start or goal was given, but start_goal is 'random'; set it to 'fixed'")
        return fs, fg
    for m, g in enumerate(grids):
        s = start if start is not None else g.start
        t = goal if goal is not None else g.goal
        if s is None or t is None:
            raise ArgumentError(
                f"map {g.name}: fixed start_goal needs a start and goal (give them, or S/G in the map)"
            )
        s, t = g.require_free(s, "start"), g.require_free(t, "goal")
        if s == t:
            raise ArgumentError(f"map {g.name}: start and goal are the same cell {s}")
        fs[m] = (s[0], s[1], -1 if heading is None else int(heading) % 8)
        fg[m] = t
    return fs, fg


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
            (the hybrid cycle of SPEC section 7); exploration and updates are otherwise the same.
        progress: called after each chunk of episodes with the episodes done so far and the
            last chunk's success rate and mean steps.
    """
    grids = [grids] if isinstance(grids, Grid) else list(grids)
    config = config or TrainConfig()
    cfg = config.learning
    maps = MapSet.build(grids, cfg.corner_cutting)
    fixed_start, fixed_goal = _endpoints(grids, cfg, start, goal, heading)
    budgets = np.array([cfg.step_budget(g) for g in grids], dtype=np.int64)
    kind, dist_edges, angle_edges = config.state.arrays()
    table = table or QTable(4096, cfg.q_init)
    reward_params = config.reward.array()
    rng = make_state(seed)
    calm = np.zeros(1, dtype=np.int64)
    stats = np.zeros((cfg.episodes, len(STAT_FIELDS)), dtype=np.float64)
    starts = np.zeros((cfg.episodes, 5), dtype=np.int64)
    trace = np.zeros((trace_capacity, 6), dtype=np.float64)
    trace_len = np.zeros(1, dtype=np.int64)
    done, converged = 0, False
    table.reserve(int(budgets.max()) + 1)
    if network is not None:
        net_arrays = (network.w1, network.b1, network.w2, network.b2)
    else:
        net_arrays = (np.zeros((1, 28)), np.zeros(1), np.zeros((7, 1)), np.zeros(7))
    net_buffers = np.zeros((3, max(28, net_arrays[0].shape[0], N_ACTIONS)))
    alpha_table = cfg.alpha_table()

    def run(want: int) -> tuple[int, int]:
        return run_episodes(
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
            kind,
            dist_edges,
            angle_edges,
            table.keys,
            table.q,
            table.visits,
            table.size,
            reward_params,
            cfg.gamma,
            alpha_table,
            1 if cfg.alpha == "constant" else 0,
            cfg.alpha_power,
            cfg.alpha_scale,
            cfg.alpha_constant,
            cfg.epsilon,
            cfg.scp,
            cfg.tolerance,
            cfg.patience,
            calm,
            rng,
            want,
            stats[done : done + want],
            starts[done : done + want],
            trace,
            trace_len,
            network is not None,
            *net_arrays,
            network is not None and network.rule == "paper",
            net_buffers,
        )

    run(0)  # compile, or load the cached machine code, outside the timed part
    t0 = time.perf_counter()
    while done < cfg.episodes and not converged:
        want = min(chunk, cfg.episodes - done)
        table.reserve(int(budgets.max()) + 1)
        t_chunk = time.perf_counter()
        traced = int(trace_len[0])
        ran, code = run(want)
        trace[traced : trace_len[0], 5] += done  # the compiled loop numbers this call's episodes from 0
        # Grow the chunks while they are short, so call overhead stays negligible.
        if time.perf_counter() - t_chunk < 0.05:
            chunk = min(chunk * 2, 1 << 16)
        done += ran
        converged = code == STOP_CONVERGED
        if progress is not None and ran:
            recent = stats[done - ran : done]
            progress(
                done,
                {
                    "success": float(recent[:, 2].mean()),
                    "steps": float(recent[:, 0].mean()),
                    "states": float(len(table)),
                },
            )
    seconds = time.perf_counter() - t0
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
    )

"""The compiled training loop: episodes of tabular Q-learning under the SCP (the update rule and
the stopping rule are :mod:`qnav.learn.qlearning`'s docstring).

Everything per step runs in one compiled function with the state as an integer, the Q-table as
numpy arrays (:mod:`qnav.learn.table`) and the maps precomputed (:mod:`qnav.robot.map_arrays`): no
Python work per step. Its inputs come in five bundles (namedtuples of arrays and scalars):
:class:`EpisodeMaps`, :class:`TableArrays`, :class:`Learning`, :class:`NetArrays` and
:class:`EpisodeBuffers`; the loop unpacks them once, before its first step.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numba
import numba.core.cpu
import numpy as np

from qnav.learn.encoders import network_key
from qnav.learn.geodesic import Field, SeenWalls, believed_distance, path_shaping, sense_walls, settle
from qnav.learn.network import scores_into
from qnav.learn.rng import rand_below, rand_unit
from qnav.learn.scp import FORWARD_ONLY
from qnav.learn.stop_rules import StopRule
from qnav.learn.table import find_or_insert
from qnav.learn.transition import Rules, allowed, sense_toward, transition_toward
from qnav.robot.actions import N_ACTIONS, Action
from qnav.robot.headings import N_HEADINGS
from qnav.robot.map_arrays import MapView
from qnav.robot.sensing import goal_direction, goal_distance


class Stat(IntEnum):
    """The columns of ``EpisodeBuffers.ep_stats``: per-episode statistics."""

    STEPS = 0
    RETURN = 1
    SUCCESS = 2
    COLLISION = 3
    MAX_DQ = 4
    NEW_STATES = 5
    LENGTH = 6
    TURNS = 7
    MAP = 8
    POLICY_CHANGES = 9  #: updates that changed their state's greedy action (rule POLICY only, else 0)


class Trace(IntEnum):
    """The columns of ``EpisodeBuffers.trace``: one recorded transition."""

    KEY = 0
    ACTION = 1
    REWARD = 2
    NEXT_KEY = 3
    TERMINATED = 4
    EPISODE = 5


class Start(IntEnum):
    """The columns of ``EpisodeBuffers.ep_start``: where an episode began and its goal."""

    X = 0
    Y = 1
    HEADING = 2
    GOAL_X = 3
    GOAL_Y = 4


STAT_FIELDS = tuple(s.name.lower() for s in Stat)

_FORWARD = int(Action.FORWARD)

#: ``Learning.alpha_mode`` of a constant learning rate (else the falling one).
ALPHA_CONSTANT = 1


class Stop(IntEnum):
    """Why :func:`run_episodes` returned."""

    EPISODES = 0  #: it ran the episodes asked for
    CONVERGED = 1  #: ``patience`` unchanged episodes in a row, by the :class:`StopRule`
    TABLE_FULL = 2  #: the table could fill during the next episode: grow it and call again


class EpisodeMaps(NamedTuple):
    """The training maps (:class:`~qnav.robot.map_arrays.MapSet`'s arrays) and each map's episode set-up.

    ``fixed_start`` int64 ``(n_maps, 3)`` (x, y, heading or -1 for random) and ``fixed_goal``
    ``(n_maps, 2)``; x < 0 draws a random joined start and goal every episode. ``max_steps``
    int64 ``(n_maps,)``: the step budget of an episode.
    """

    moves: np.ndarray
    windows: np.ndarray
    offset: np.ndarray
    width: np.ndarray
    height: np.ndarray
    free: np.ndarray
    free_offset: np.ndarray
    region_start: np.ndarray
    region_end: np.ndarray
    fixed_start: np.ndarray
    fixed_goal: np.ndarray
    max_steps: np.ndarray


class TableArrays(NamedTuple):
    """A :class:`~qnav.learn.table.QTable`'s arrays: ``keys``, ``q``, ``visits`` and ``size`` (``[1]``)."""

    keys: np.ndarray
    q: np.ndarray
    visits: np.ndarray
    size: np.ndarray


class Learning(NamedTuple):
    """The learning settings as the loop reads them.

    ``rules``: the :class:`~qnav.learn.transition.Rules`; ``alpha_table`` float64: alpha_n for the
    first counts n; ``alpha_mode`` :data:`ALPHA_CONSTANT` for a constant rate, else 0, with ``alpha_power``,
    ``alpha_scale``, ``alpha_constant`` (see :func:`learning_rate`); then ``epsilon``,
    ``use_scp``, ``tolerance`` and ``patience`` as in the config, and ``stop_rule`` a
    :class:`StopRule`. ``goal_radius`` (> 0: random episodes draw the goal first, then a start at
    most that path distance from it) and ``w_geodesic`` (> 0: the path distance to the goal, times
    this, joins the potential) read the goal's path distances, which :func:`~qnav.learn.geodesic.settle`
    computes into ``field`` once an episode. With ``sensed`` the potential's distances are those of
    the map the robot believes (``walls``, the walls its window has shown it, under the move rule
    ``corner_cutting``), settled again when a wall it sees could change the distance of its cell.
    """

    rules: Rules
    alpha_table: np.ndarray
    alpha_mode: int
    alpha_power: float
    alpha_scale: float
    alpha_constant: float
    epsilon: float
    use_scp: bool
    tolerance: float
    patience: int
    stop_rule: int
    goal_radius: float
    w_geodesic: float
    field: Field
    sensed: bool
    corner_cutting: bool
    walls: SeenWalls


class NetArrays(NamedTuple):
    """The network that guides episodes in untried states (the hybrid cycle), if ``use_net``.

    ``w1``, ``b1``, ``w2``, ``b2`` its weights; ``paper`` True when its scores are the paper
    rule's prototype distances; ``buffers`` float64 ``(3, max(28, hidden, 7))``: the network's
    input, hidden layer and scores.
    """

    use_net: bool
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    paper: bool
    buffers: np.ndarray


class EpisodeBuffers(NamedTuple):
    """What the loop writes: ``calm`` (``[1]``, consecutive unchanged episodes so far), ``rng``
    (``uint64 [1]``, the generator state), ``ep_stats`` float64 ``(n_episodes, 10)`` (columns
    :data:`STAT_FIELDS`), ``ep_start`` int64 ``(n_episodes, 5)`` (x, y, heading, goal x, goal y),
    ``trace`` float64 ``(cap, 6)`` (key, action, reward, next key, terminated, episode; cap 0:
    off) and ``trace_len`` (``[1]``)."""

    calm: np.ndarray
    rng: np.ndarray
    ep_stats: np.ndarray
    ep_start: np.ndarray
    trace: np.ndarray
    trace_len: np.ndarray


@numba.njit(cache=True, nogil=True, inline="always")
def learning_rate(n: int, mode: int, power: float, scale: float, constant: float) -> float:
    """alpha_n after ``n`` earlier updates: ``(1 + n/scale)**-power``, or ``constant`` (mode
    :data:`ALPHA_CONSTANT`)."""
    return constant if mode == ALPHA_CONSTANT else (1.0 + n / scale) ** -power


@numba.njit(cache=True, nogil=True)
def learning_rates(size: int, mode: int, power: float, scale: float, constant: float) -> np.ndarray:
    """:func:`learning_rate` of the counts 0 .. size-1, float64 ``(size,)``."""
    out = np.empty(size)
    for n in range(size):
        out[n] = learning_rate(n, mode, power, scale, constant)
    return out


#: For each 7-bit action mask: how many actions it allows, and the k-th allowed action.
_MASKS = 1 << N_ACTIONS
_MASK_COUNT = np.array([bin(m).count("1") for m in range(_MASKS)], dtype=np.int64)
_MASK_NTH = np.array(
    [
        [
            [a for a in range(N_ACTIONS) if m >> a & 1][k] if k < bin(m).count("1") else -1
            for k in range(N_ACTIONS)
        ]
        for m in range(_MASKS)
    ],
    dtype=np.int64,
)
#: Added to a row of Q before a max over the allowed actions: 0 where mask ``m`` allows the
#: action, -inf where not. A sum and a max instead of a test per action, which the processor
#: would mispredict (the masks change from step to step).
_MASK_FLOOR = np.array([[0.0 if m >> a & 1 else -np.inf for a in range(N_ACTIONS)] for m in range(_MASKS)])


@numba.njit(cache=True, nogil=True, inline="always")
def _pick(mask: int, q: np.ndarray, row: int, epsilon: float, rng: np.uint64) -> tuple[int, np.uint64]:
    """``(action, next generator state)``: an allowed action, forced, random (chance ``epsilon``)
    or greedy on ``q[row]`` (lowest index on ties)."""
    if mask == FORWARD_ONLY:
        return _FORWARD, rng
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


#: The greedy action a*(s) ranges over the moving actions: ``stop`` is never learned.
_LEARNED = N_ACTIONS - 1


@numba.njit(cache=True, nogil=True, inline="always")
def _greedy(q: np.ndarray, visits: np.ndarray, row: int) -> int:
    """a*(s) of ``row``: the tried moving action of highest Q (lowest index on ties), -1 if none;
    the same as :meth:`~qnav.learn.table.QTable.greedy`."""
    best, best_a = -np.inf, -1
    for a in range(_LEARNED):
        if visits[row, a] > 0 and q[row, a] > best:
            best, best_a = q[row, a], a
    return best_a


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
def run_episodes(maps, table, learning, net, out, n_episodes):  # type: ignore[no-untyped-def]
    """Run up to ``n_episodes`` (see the bundles: :class:`EpisodeMaps`, :class:`TableArrays`,
    :class:`Learning`, :class:`NetArrays`, :class:`EpisodeBuffers`); returns ``(episodes run,
    stop code)``, a :class:`Stop`. Stops early when the table could fill during the next episode
    (:attr:`Stop.TABLE_FULL`: grow it and call again) or on convergence (:attr:`Stop.CONVERGED`)."""
    # The bundles unpacked once: the loop below reads plain locals.
    moves, windows, map_offset = maps.moves, maps.windows, maps.offset
    map_width, map_height = maps.width, maps.height
    free, free_offset, region_start, region_end = (
        maps.free,
        maps.free_offset,
        maps.region_start,
        maps.region_end,
    )
    fixed_start, fixed_goal, max_steps = maps.fixed_start, maps.fixed_goal, maps.max_steps
    keys, q, visits, size = table.keys, table.q, table.visits, table.size
    rules = learning.rules
    kind, distance_edges, angle_edges = rules.kind, rules.distance_edges, rules.angle_edges
    reward_params, gamma = rules.reward_params, rules.gamma
    alpha_table, alpha_mode = learning.alpha_table, learning.alpha_mode
    alpha_power, alpha_scale, alpha_constant = (
        learning.alpha_power,
        learning.alpha_scale,
        learning.alpha_constant,
    )
    epsilon, use_scp, tolerance, patience = (
        learning.epsilon,
        learning.use_scp,
        learning.tolerance,
        learning.patience,
    )
    stop_rule = learning.stop_rule
    by_policy = stop_rule == StopRule.POLICY
    goal_radius, w_geodesic, field = learning.goal_radius, learning.w_geodesic, learning.field
    field_dist, field_order = field.dist, field.order
    geodesic = w_geodesic > 0.0
    sensed, corner_cutting, walls = learning.sensed and geodesic, learning.corner_cutting, learning.walls
    # The search's bound: twice the radius (room for a detour), else the whole region.
    bound = 2.0 * goal_radius if goal_radius > 0.0 else np.inf
    shaping = int(reward_params[0])
    use_net, net_w1, net_b1, net_w2, net_b2 = net.use_net, net.w1, net.b1, net.w2, net.b2
    net_paper, net_buffers = net.paper, net.buffers
    calm, rng, ep_stats, ep_start, trace, trace_len = (
        out.calm,
        out.rng,
        out.ep_stats,
        out.ep_start,
        out.trace,
        out.trace_len,
    )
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
    fast = Rules(kind, de, ae, rp, gamma)
    state = rng[0]
    for ep in range(n_episodes):
        m = 0
        if n_maps > 1:
            state, m = rand_below(state, n_maps)
        budget = max_steps[m]
        if 2 * (size[0] + budget + 1) > capacity:
            rng[0] = state
            return ep, Stop.TABLE_FULL
        w = map_width[m]
        base = map_offset[m]
        height = map_height[m]
        view = MapView(moves, windows, base, w, height)
        # Start and goal: fixed, or random within one connected region.
        if fixed_start[m, 0] >= 0:
            x, y = fixed_start[m, 0], fixed_start[m, 1]
            gx, gy = fixed_goal[m, 0], fixed_goal[m, 1]
            h = fixed_start[m, 2]
            if h < 0:
                state, h = rand_below(state, N_HEADINGS)
        elif goal_radius > 0.0:
            # The goal first, then a start among the cells at most goal_radius from it along
            # the free cells (its region's cells, nearest first, in the field's order).
            lo, hi = free_offset[m], free_offset[m + 1]
            near = 0
            while near < 2:  # a goal with no other cell that near: draw again
                state, j = rand_below(state, hi - lo)
                gx, gy = free[j + lo] % w, free[j + lo] // w
                settled = settle(view, field, gx, gy, bound)
                near = 0
                while near < settled and field_dist[field_order[near]] <= goal_radius:
                    near += 1
            state, i = rand_below(state, near - 1)
            x, y = field_order[1 + i] % w, field_order[1 + i] // w
            state, h = rand_below(state, N_HEADINGS)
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
            state, h = rand_below(state, N_HEADINGS)
        stale = np.inf  # with sensed: the path distance from which the field may be out of date
        if sensed:  # the start and goal were drawn on the map; the potential reads the belief
            walls.epoch[0] += 1
            sense_walls(view, walls, field_dist, bound, x, y)
            settle(view, field, gx, gy, bound, walls, corner_cutting)
        elif geodesic and not goal_radius > 0.0:
            settle(view, field, gx, gy, bound)
        g = min(field_dist[y * w + x], bound) if geodesic else 0.0
        ep_start[ep, Start.X], ep_start[ep, Start.Y], ep_start[ep, Start.HEADING] = x, y, h
        ep_start[ep, Start.GOAL_X], ep_start[ep, Start.GOAL_Y] = gx, gy

        states_before = size[0]
        direction, distance = goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
        key, rel, phi = sense_toward(view, fast, x, y, h, gx, gy, direction, distance)
        row = find_or_insert(keys, size, key)
        steps, ret, max_dq, length, turns, changes = 0, 0.0, 0.0, 0.0, 0, 0
        success, collision = False, False
        mask = allowed(view, x, y, h, rel, use_scp)
        while steps < budget:
            if use_net and _untried(mask, visits, row):
                # The hybrid cycle: where the table knows nothing, the network chooses.
                paper_key = network_key(fast, view, key, x, y, h, gx, gy, rel, distance)
                scores_into(paper_key, net_w1, net_b1, net_w2, net_b2, net_paper, net_buffers)
                a, state = _pick(mask, net_buffers, 2, epsilon, state)
            else:
                a, state = _pick(mask, q, row, epsilon, state)
            x2, y2, h2, moved, hit, reached, key2, rel2, phi2, r, direction2, distance2 = transition_toward(
                view, fast, x, y, h, a, gx, gy, phi, direction, distance
            )
            terminal = reached or hit
            if geodesic:
                if sensed and not terminal:
                    g2, stale = believed_distance(
                        view, field, walls, gx, gy, bound, corner_cutting, x2, y2, stale
                    )
                else:
                    g2 = min(field_dist[y2 * w + x2], bound)
                r += path_shaping(shaping, gamma, w_geodesic, g, g2, terminal)
                g = g2
            row2 = row if hit else find_or_insert(keys, size, key2)
            mask2 = mask
            if terminal:
                target = r
            else:
                mask2 = allowed(view, x2, y2, h2, rel2, use_scp)
                target = r + gamma * _best_allowed(mask2, q, row2)
            n = visits[row, a]
            if n < alpha_table.size:  # pow() is slow; the common counts are looked up
                alpha = alpha_table[n]
            else:
                alpha = learning_rate(n, alpha_mode, alpha_power, alpha_scale, alpha_constant)
            old = q[row, a]
            new = old + alpha * (target - old)
            before = _greedy(q, visits, row) if by_policy else -1
            q[row, a] = new
            visits[row, a] = n + 1
            if by_policy:
                changes += _greedy(q, visits, row) != before
            dq = abs(new - old)
            if dq > max_dq:
                max_dq = dq
            t = trace_len[0]
            if t < trace.shape[0]:
                trace[t, Trace.KEY], trace[t, Trace.ACTION], trace[t, Trace.REWARD] = key, a, r
                trace[t, Trace.NEXT_KEY], trace[t, Trace.TERMINATED], trace[t, Trace.EPISODE] = (
                    key2,
                    terminal,
                    ep,
                )
                trace_len[0] = t + 1
            ret += r
            steps += 1
            length += moved
            turns += a != _FORWARD
            if terminal:
                success, collision = reached, hit
                break
            x, y, h, rel, phi, key, row, mask = x2, y2, h2, rel2, phi2, key2, row2, mask2
            direction, distance = direction2, distance2
        ep_stats[ep, Stat.STEPS], ep_stats[ep, Stat.RETURN], ep_stats[ep, Stat.SUCCESS] = steps, ret, success
        ep_stats[ep, Stat.COLLISION], ep_stats[ep, Stat.MAX_DQ] = collision, max_dq
        ep_stats[ep, Stat.NEW_STATES] = size[0] - states_before
        ep_stats[ep, Stat.LENGTH], ep_stats[ep, Stat.TURNS], ep_stats[ep, Stat.MAP] = length, turns, m
        ep_stats[ep, Stat.POLICY_CHANGES] = changes
        if stop_rule == StopRule.DQ:
            unchanged = max_dq <= tolerance
        else:
            unchanged = size[0] == states_before and changes == 0
        calm[0] = calm[0] + 1 if unchanged else 0
        if calm[0] >= patience:
            rng[0] = state
            return ep + 1, Stop.CONVERGED
    rng[0] = state
    return n_episodes, Stop.EPISODES

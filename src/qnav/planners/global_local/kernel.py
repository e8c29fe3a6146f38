"""``global-local``'s waypoint loop, compiled (:mod:`qnav.planners.global_local` states the rules).

A plan of ``global-local`` is some hundred short legs and tens of replans, and Python around
each compiled drive cost more than the drive and A* together. So one call of
:func:`drive_legs` does a whole plan: the next waypoint on the route
(:func:`~.waypoints.next_waypoint`), the turns toward it first
(:func:`~.recovery.align_turns`), the policy's drive to it
(:func:`~qnav.planners.drive.drive_steps` on one reused :class:`~qnav.planners.drive.Memory`)
with its stall test, the progress rules, the failed drives remembered, and the replans with
their local A* repair (:func:`_repair`, :func:`~qnav.planners.astar.find_path` on the map's
:class:`~qnav.planners.astar.SearchSpace`). It hands back to Python (:class:`LegStatus`) only
at the end of the run or where the route follower (:func:`~.recovery.follow_route`) must take a
leg, a repeated stall. Its state is a plan's slots of :mod:`qnav.planners.slots`. The Python
loop it replaced (tests/planners/gl_reference.py, the tests' reference) gives the same result on
every query.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numba
import numpy as np

from qnav.planners.astar import find_path
from qnav.planners.drive import Limits, Status, drive_steps, start_entered
from qnav.planners.entered import forget
from qnav.planners.global_local.recovery import align_turns
from qnav.planners.global_local.sensing import learn_at, route_cut
from qnav.planners.global_local.waypoints import next_waypoint
from qnav.planners.slots import (
    ALIGNED,
    AT,
    BEST,
    COUNTS,
    ENTERED,
    EXPANSIONS,
    LEG_BUDGET,
    LEG_CELLS,
    LEG_EH,
    LEG_ENTERED,
    LEG_EX,
    LEG_EY,
    LEG_H,
    LEG_I,
    LEG_MAX,
    LEG_STALL,
    LEG_STATUS,
    LEG_X,
    LEG_Y,
    LENGTH,
    N_FAILED,
    N_WAYPOINTS,
    REPLANS,
    SINCE,
    SPACING,
    STALLED_AT,
    STEPS,
    TURNS,
    H,
    X,
    Y,
)
from qnav.robot.headings import DIAGONAL_COST


class LegStatus(IntEnum):
    """Why :func:`drive_legs` handed back to Python."""

    GOAL = 0  # the robot stands on the goal
    OUT_OF_STEPS = 1  # a drive used up the plan's step budget
    REPLANS = 2  # a drive stopped short with no replan left (its reason: the LEG_ slots)
    REPEAT = 3  # the next drive would repeat one that failed: the route follower (or ``stuck``)
    COLLISION = 4  # the shield's promise broken: a bug in qnav
    NOT_CONNECTED = 5  # A* found no way back to the route: a bug in qnav (the robot drove there)
    CUT = 6  # sensing a map: a newly seen wall cuts the route (D* Lite gives the next one)


# Settings ``cfg``: the waypoint rule (a WaypointCode), k, the stall budget (-1: per leg),
# align, max_revisits, the step budget, max_replans, the goal, shortest (forward only on an
# octile-shortest step toward the waypoint), the most steps of one leg (:func:`leg_cap`).
RULE, K, STALL, ALIGN, MAX_REVISITS, BUDGET, MAX_REPLANS, GX, GY, SHORTEST, LEG_CAP = range(11)
N_CFG = 11

#: The per-leg stall budget (``stall_budget=None``) is min(spacing, route cells to the
#: waypoint) plus this: room for a half turn and a detour as long as the leg.
LEG_STALL_SLACK = 4


def leg_cap(spacing: int) -> int:
    """The most steps one policy leg may take: 128 per cell of spacing, at least 1,024. A leg to
    a waypoint at most ``spacing`` cells away ends long before (on arrival, or stalled after a
    few steps that bring it no nearer), so the cap only bounds the drive arrays a plan needs:
    sized for the run's whole step budget they were tens of megabytes on a large sensed map,
    every page touched by the first plan. A leg that reaches it has failed, as a loop has."""
    return max(1024, 128 * int(spacing))

_GOAL, _OUT_OF_STEPS, _REPLANS = int(LegStatus.GOAL), int(LegStatus.OUT_OF_STEPS), int(LegStatus.REPLANS)
_REPEAT, _LEG_COLLISION = int(LegStatus.REPEAT), int(LegStatus.COLLISION)
_NOT_CONNECTED, _CUT = int(LegStatus.NOT_CONNECTED), int(LegStatus.CUT)
_ARRIVED, _COLLISION, _STALL = int(Status.ARRIVED), int(Status.COLLISION), int(Status.STALL)
_STEP_BUDGET, _RUNNING = int(Status.STEP_BUDGET), int(Status.RUNNING)


@numba.njit(cache=True, nogil=True)
def lengths_left(route: np.ndarray, tail: float) -> np.ndarray:
    """The length of ``route`` (int64 ``(n, 2)``, adjacent cells) left from each of its cells
    to its end, plus ``tail`` (exact A* distances to the goal when ``route`` is the start of an
    A* route whose rest is ``tail`` long)."""
    n = route.shape[0]
    out = np.empty(n)
    left = 0.0
    out[n - 1] = left + tail
    for j in range(n - 2, -1, -1):
        diagonal = route[j, 0] != route[j + 1, 0] and route[j, 1] != route[j + 1, 1]
        left = left + (DIAGONAL_COST if diagonal else 1.0)
        out[j] = left + tail
    return out


@numba.njit(cache=True, nogil=True)
def failure_row(failed, n_failed, x, y, h, tx, ty):  # type: ignore[no-untyped-def]
    """The row of ``failed`` (int64 ``(m, N_FAILED_COLS)``: start pose, waypoint, how it
    ended) of a drive from ``(x, y, h)`` toward ``(tx, ty)`` that failed, else -1."""
    for f in range(n_failed):
        if (
            failed[f, 0] == x
            and failed[f, 1] == y
            and failed[f, 2] == h
            and failed[f, 3] == tx
            and failed[f, 4] == ty
        ):
            return f
    return -1


@numba.njit(cache=True, nogil=True)
def _grown(a: np.ndarray, n: int) -> np.ndarray:
    """``a`` (2-d) with room for at least ``n`` rows (the same array if it has it)."""
    if a.shape[0] >= n:
        return a
    b = np.empty((max(n, 2 * a.shape[0]), a.shape[1]), dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@numba.njit(cache=True, nogil=True)
def _repair(space, st, route, to_go, i, here_x, here_y, k):  # type: ignore[no-untyped-def]
    """A local repair: A* from the robot's cell back to the route ``k`` cells past the stalled
    waypoint ``i``, then the rest of the route (its tail is still A*-shortest to the goal);
    the new route and distances to go, or empty arrays if A* finds no way (a bug)."""
    n = route.shape[0]
    join = min(i + k, n - 1)
    f, expansions, _length = find_path(space, here_x, here_y, route[join, 0], route[join, 1])
    st[EXPANSIONS] += expansions
    if f == 0:
        return np.empty((0, 2), dtype=np.int64), np.empty(0)
    tail = n - join - 1
    new_route = np.empty((f + tail, 2), dtype=np.int64)
    new_to_go = np.empty(f + tail)
    for j in range(f):
        new_route[j, 0], new_route[j, 1] = space.path[2 * j], space.path[2 * j + 1]
    new_route[f:] = route[join + 1 :]
    new_to_go[:f] = lengths_left(new_route[:f], to_go[join])
    new_to_go[f:] = to_go[join + 1 :]
    return new_route, new_to_go


@numba.njit(cache=True, nogil=True)
def drive_legs(drive, world, route, to_go, state, failed, mem, out):  # type: ignore[no-untyped-def]
    """Drive leg after leg along ``route`` (int64 ``(n, 2)``, ``to_go`` its distances left) from
    the ``state`` (``cfg``, ``st``, ``fl``: the settings and a plan's slots), replanning where a
    drive stops short, until the goal or a leg for Python (a :class:`LegStatus`). ``drive`` is
    the policy, the rules and the map view the compiled drive reads; ``world`` the free cells
    ``[y, x]``, the clearance (or a dummy), the map's A* :class:`SearchSpace` and what the
    robot knows (a :class:`~.sensing.KnownMap`; with a radius of 0 the map is known, and the
    rest of ``world`` is the true map's; else the known map's, and after every step that moves
    the robot its window is sensed, ending the run at a step after which the route is cut:
    ``CUT``). The steps go
    into ``out`` (poses ``(budget + 1, 3)``, actions, waypoints and replan cells, rows of 2) at
    ``st[STEPS]``, ``st[N_WAYPOINTS]`` and ``st[REPLANS]``; ``failed`` holds the failure records
    (``st[N_FAILED]`` of them). ``mem``'s entered-pose table must be empty; it is left empty.
    Returns the status, the route and its distances to go, the waypoints and the records (new
    arrays where they grew)."""
    policy, rules, view = drive
    free, room, space, km = world
    sensing = km.count[1] > 0
    cfg, st, fl = state
    poses, actions, waypoints, replan_cells = out
    k, gx, gy = cfg[K], cfg[GX], cfg[GY]
    while not (st[X] == gx and st[Y] == gy):
        at, spacing = st[AT], st[SPACING]
        i = next_waypoint(cfg[RULE], route, at, spacing, free, room)
        tx, ty = route[i, 0], route[i, 1]
        budget = cfg[STALL] if cfg[STALL] >= 0 else min(spacing, i - at) + LEG_STALL_SLACK
        st[LEG_I], st[LEG_BUDGET] = i, budget
        st[LEG_X], st[LEG_Y], st[LEG_H] = st[X], st[Y], st[H]
        row = failure_row(failed, st[N_FAILED], st[X], st[Y], st[H], tx, ty)
        # A loop ends the drive whatever its stall budget, so any budget would repeat it.
        if row >= 0 and (failed[row, 5] != _STALL or budget <= failed[row, 6]):
            return _REPEAT, route, to_go, waypoints, failed
        waypoints = _grown(waypoints, st[N_WAYPOINTS] + 1)
        waypoints[st[N_WAYPOINTS], 0], waypoints[st[N_WAYPOINTS], 1] = tx, ty
        st[N_WAYPOINTS] += 1
        left = cfg[BUDGET] - st[STEPS]
        x, y, h = st[X], st[Y], st[H]
        if cfg[ALIGN]:
            h, n = align_turns(view, x, y, h, tx, ty, left, poses, actions, st[STEPS])
            st[STEPS] += n
            st[ALIGNED] += n
            st[TURNS] += n
            left -= n
        start_entered(mem, view, x, y, h, tx, ty)
        # No cell memory: the route leads.
        most = min(left, cfg[LEG_CAP])
        limits = Limits(tx, ty, most, budget, cfg[MAX_REVISITS], -1, 0, cfg[SHORTEST])
        if sensing:
            status, cut = _drive_sensing(policy, rules, view, limits, mem, most, space, km, route, at)
        else:
            status, cut = drive_steps(policy, rules, view, limits, mem, most + 1), False
        ints = mem.ints
        steps = ints[STEPS]
        u = st[STEPS]
        for s in range(steps):
            actions[u + s] = mem.actions[s]
            poses[u + s + 1, 0] = mem.poses[s + 1, 0]
            poses[u + s + 1, 1] = mem.poses[s + 1, 1]
            poses[u + s + 1, 2] = mem.poses[s + 1, 2]
        st[STEPS] = u + steps
        for c in COUNTS:  # the drive's counts, summed over the legs
            st[c] += ints[c]
        fl[LENGTH] += mem.floats[LENGTH]
        x, y, h = ints[X], ints[Y], ints[H]
        st[LEG_STATUS], st[LEG_STALL], st[LEG_MAX] = status, budget, most
        st[LEG_CELLS], st[LEG_ENTERED] = i - at, ints[ENTERED]
        st[LEG_EX], st[LEG_EY], st[LEG_EH] = x, y, h
        forget(mem, view, steps + 1)
        if status == _COLLISION:
            return _LEG_COLLISION, route, to_go, waypoints, failed
        st[X], st[Y], st[H] = x, y, h
        if x == gx and y == gy:  # there, even if it stalled there on its way on
            return _GOAL, route, to_go, waypoints, failed
        if cut:
            return _CUT, route, to_go, waypoints, failed
        if status == _ARRIVED:
            arrive(st, fl, to_go, i, k)
            continue
        if status == _STEP_BUDGET and most == left:
            return _OUT_OF_STEPS, route, to_go, waypoints, failed
        # Stalled, looped or at the leg cap: remember the failure (by where the leg began).
        if row < 0:
            failed = _grown(failed, st[N_FAILED] + 1)
            row = st[N_FAILED]
            st[N_FAILED] += 1
        failed[row, 0], failed[row, 1], failed[row, 2] = st[LEG_X], st[LEG_Y], st[LEG_H]
        failed[row, 3], failed[row, 4] = tx, ty
        failed[row, 5:] = st[LEG_STATUS:]
        if st[SINCE] >= cfg[MAX_REPLANS]:  # no replans left
            return _REPLANS, route, to_go, waypoints, failed
        replan_cells[st[REPLANS], 0], replan_cells[st[REPLANS], 1] = x, y
        st[REPLANS] += 1
        st[SINCE] += 1
        fl[STALLED_AT] = min(fl[STALLED_AT], to_go[i])
        # Drive on with waypoints at most half as far apart as the leg it stalled on.
        st[SPACING] = max(1, min(spacing, i - at) // 2)
        on = -1
        for j in range(i, at - 1, -1):
            if route[j, 0] == x and route[j, 1] == y:
                on = j
                break
        if on >= 0:  # still on the route (it turned, or went back): no search needed
            st[AT] = on
        else:
            route, to_go = _repair(space, st, route, to_go, i, x, y, k)
            if route.shape[0] == 0:
                return _NOT_CONNECTED, route, to_go, waypoints, failed
            st[AT] = 0
        if to_go[0] < fl[BEST] - 1e-6:  # the stalled drive still brought it nearer
            fl[BEST], st[SINCE] = to_go[0], 0
    return _GOAL, route, to_go, waypoints, failed


@numba.njit(cache=True, nogil=True)
def _drive_sensing(policy, rules, view, limits, mem, left, space, km, route, at):  # type: ignore[no-untyped-def]
    """The drive of a leg one step at a time, sensing the window after each move; stops
    after a step whose newly seen walls cut ``route`` (from ``at`` on). Returns the drive's
    status and whether the route is cut (the same steps as one call while it is not)."""
    ints = mem.ints
    cut = False
    status = _RUNNING
    for _ in range(left + 1):
        x0, y0 = ints[X], ints[Y]
        status = drive_steps(policy, rules, view, limits, mem, 1)
        moved = ints[X] != x0 or ints[Y] != y0
        if moved and learn_at(km, space, ints[X], ints[Y]) > 0:
            cut = route_cut(route, at, km.passable, km.count[2] != 0)
        if cut or status != _RUNNING:
            break
    return status, cut


@numba.njit(cache=True, nogil=True)
def arrive(st, fl, to_go, i, k):  # type: ignore[no-untyped-def]
    """The progress rules on reaching waypoint ``i``: nearer the goal than ever resets the
    replans in a row; past every waypoint it stalled on, the spacing is ``k`` again."""
    st[AT] = i
    if to_go[i] < fl[BEST] - 1e-6:
        fl[BEST], st[SINCE] = to_go[i], 0
    if fl[STALLED_AT] < math.inf and to_go[i] < fl[STALLED_AT] - 1e-6:  # past the hard stretch
        fl[STALLED_AT], st[SPACING] = math.inf, k

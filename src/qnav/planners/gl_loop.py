"""``global-local``'s waypoint loop, compiled (:mod:`qnav.planners.global_local` states the rules).

A plan of ``global-local`` is some hundred short legs and tens of replans, and Python around
each compiled drive cost more than the drive and A* together. So one call of
:func:`drive_legs` does a whole plan: the next waypoint on the route (:func:`next_waypoint`,
the ``sight`` rule's line of sight by :func:`~qnav.planners.waypoints.visible_xy`), the turns
toward it first (:func:`align_turns`), the policy's drive to it
(:func:`~qnav.planners.drive.drive_steps` on one reused :class:`~qnav.planners.drive.Memory`)
with its stall test, the progress rules, the failed drives remembered, and the replans with
their local A* repair (:func:`_repair`, on the map's :class:`~qnav.planners.astar.AStar`
arrays). It hands back to Python (:class:`LegStatus`) only at the end of the run or where the
route follower (Python, :mod:`qnav.planners.route_follow`) must take a leg, a repeated stall.
The Python loop it replaced (tests/planners/gl_reference.py, the tests' reference) gives the
same result on every query.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numba
import numpy as np

from qnav.learn.scp import scp_mask
from qnav.planners import drive as dr
from qnav.planners.astar import _search
from qnav.planners.drive import Limits, Status, drive_steps, start_entered
from qnav.planners.entered import forget
from qnav.planners.result import Decisions
from qnav.planners.waypoints import visible_xy
from qnav.robot.actions import ACTION_ROTATION, Action
from qnav.robot.headings import Heading
from qnav.robot.kinematics import ahead_free
from qnav.robot.motion import DIAGONAL_COST
from qnav.robot.sensing import bearing


class WaypointCode(IntEnum):
    """The waypoint rules as compiled code reads them (:class:`~qnav.planners.waypoints.WaypointRule`)."""

    SIGHT = 0
    FIXED = 1
    CLEARANCE = 2


class LegStatus(IntEnum):
    """Why :func:`drive_legs` handed back to Python."""

    GOAL = 0  # the robot stands on the goal
    OUT_OF_STEPS = 1  # a drive used up the plan's step budget
    REPLANS = 2  # a drive stopped short with no replan left (its reason: the LEG_ slots)
    REPEAT = 3  # the next drive would repeat one that failed: the route follower (or ``stuck``)
    FOLLOW = 4  # ``recover_after`` stalls in a row: the route follower takes the leg
    COLLISION = 5  # the shield's promise broken: a bug in qnav
    NOT_CONNECTED = 6  # A* found no way back to the route: a bug in qnav (the robot drove there)


# Slots of the loop's integer state ``st`` (the caller reads and writes them between calls):
# the robot, its place on the route and progress, the counts of the run so far.
AT, SPACING, SINCE, USED, X, Y, H, N_WAYPOINTS, REPLANS, EXPANSIONS, GEN, N_FAILED = range(12)
ALIGNED, RUN_TURNS, RUN_FALLBACKS, RUN_LOOPS, RUN_TABLE, RUN_NETWORK, RUN_RULE, RUN_VETOES = range(12, 20)
# The last leg: its waypoint's route index and stall budget, where it began; then how it ended
# (LEG_STATUS .. LEG_EH, the columns of a failure record after the pose and waypoint).
LEG_I, LEG_BUDGET, LEG_X, LEG_Y, LEG_H = range(20, 25)
LEG_STATUS, LEG_STALL, LEG_MAX, LEG_CAPPED, LEG_CELLS, LEG_ENTERED, LEG_EX, LEG_EY, LEG_EH = range(25, 34)
N_STATE = 34
#: A failure record: the leg's start pose and waypoint (5), then LEG_STATUS .. LEG_EH.
N_FAILED_COLS = 5 + N_STATE - LEG_STATUS
# Slots of its float state ``fl``.
STALLED_AT, BEST, LENGTH = range(3)
# Settings ``cfg``: the rule, k, stall budget (-1: per leg), detour, recover, recover_after,
# align, max_revisits, the step budget, max_replans, the goal.
RULE, K, STALL, DETOUR, RECOVER, RECOVER_AFTER, ALIGN, MAX_REVISITS, BUDGET, MAX_REPLANS, GX, GY = range(12)

#: Actions a leg may take on top of ``detour`` per route cell: a half turn and a few turns more.
LEG_SLACK = 8

# Rotation to the heading nearest a bearing (45-degree steps, index + 4) -> the turn first.
ALIGN_TURN = np.array(
    [
        Action.REVERSE,
        Action.RIGHT90,
        Action.RIGHT90,
        Action.RIGHT45,
        -1,
        Action.LEFT45,
        Action.LEFT90,
        Action.LEFT90,
        Action.REVERSE,
    ],
    dtype=np.int64,
)

_SIGHT, _FIXED, _CLEARANCE = int(WaypointCode.SIGHT), int(WaypointCode.FIXED), int(WaypointCode.CLEARANCE)
_GOAL, _OUT_OF_STEPS, _REPLANS = int(LegStatus.GOAL), int(LegStatus.OUT_OF_STEPS), int(LegStatus.REPLANS)
_REPEAT, _FOLLOW, _LEG_COLLISION = int(LegStatus.REPEAT), int(LegStatus.FOLLOW), int(LegStatus.COLLISION)
_NOT_CONNECTED = int(LegStatus.NOT_CONNECTED)
_ARRIVED, _COLLISION, _STALL = int(Status.ARRIVED), int(Status.COLLISION), int(Status.STALL)
_STEP_BUDGET = int(Status.STEP_BUDGET)
# The drive's slots this loop reads, and its counts in the order of RUN_TURNS .. RUN_VETOES.
_STEPS, _ENTERED, _DRIVE_LENGTH, _DX, _DY, _DH = dr.STEPS, dr.ENTERED, dr.LENGTH, dr.X, dr.Y, dr.H
_COUNTED = np.array(
    [dr.TURNS, dr.FALLBACKS, dr.LOOPS, dr.BY_TABLE, dr.BY_NETWORK, dr.BY_RULE, dr.VETOES], dtype=np.int64
)
_N_COUNTS = len(_COUNTED)


@numba.njit(cache=True, nogil=True)
def next_waypoint(rule, route, at, spacing, free, room):  # type: ignore[no-untyped-def]
    """The route index (``route`` int64 ``(n, 2)``) of the next waypoint for a robot on
    ``route[at]`` (``at`` < last); ``room`` is the clearance (the ``clearance`` rule only)."""
    last = route.shape[0] - 1
    far = min(at + spacing, last)
    if rule == _FIXED or far == at + 1:
        return far
    x, y = route[at, 0], route[at, 1]
    if rule == _CLEARANCE:
        return min(at + max(1, min(spacing, np.int64(room[y, x]))), last)
    for j in range(far, at + 1, -1):
        if visible_xy(free, x, y, route[j, 0], route[j, 1]):
            return j
    return at + 1


@numba.njit(cache=True, nogil=True, inline="always")
def _round_half_even(v: float) -> np.int64:
    """Python's ``round`` of a float (ties to even)."""
    r = math.floor(v)
    d = v - r
    if d > 0.5 or (d == 0.5 and r % 2 != 0):
        r += 1
    return np.int64(r)


@numba.njit(cache=True, nogil=True)
def align_turns(view, x, y, h, tx, ty, most, poses, actions, used):  # type: ignore[no-untyped-def]
    """Turn in place toward ``(tx, ty)`` (at most ``min(2, most)`` turns the shield allows, none
    where it forces ``forward``), writing each turn at ``actions[used]`` and its pose at
    ``poses[used + 1]``; returns the new heading and the turns."""
    n = 0
    while n < min(2, most):
        rel = bearing(x, y, h, tx, ty)
        need = _round_half_even(rel / 45.0)
        if need == 0:
            break
        mask = np.int64(scp_mask(ahead_free(view, x, y, h), rel))
        action = ALIGN_TURN[need + 4]
        if (mask >> action) & 1 == 0:
            break
        h = (h + ACTION_ROTATION[action]) % 8
        actions[used + n] = action
        poses[used + n + 1, 0] = x
        poses[used + n + 1, 1] = y
        poses[used + n + 1, 2] = h
        n += 1
    return h, n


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
def _repair(search, st, route, to_go, i, here_x, here_y, k):  # type: ignore[no-untyped-def]
    """A local repair: A* from the robot's cell back to the route ``k`` cells past the stalled
    waypoint ``i``, then the rest of the route (its tail is still A*-shortest to the goal);
    the new route and distances to go, or empty arrays if A* finds no way (a bug)."""
    cellb, pw, eight, cell, heap_f, heap_node, stack, path = search
    n = route.shape[0]
    join = min(i + k, n - 1)
    gen = st[GEN] + 1
    if gen >= 1 << 29:  # as AStar.plan: the mark would overflow, forget every query so far
        cell[:] = 0
        gen = 1
    st[GEN] = gen
    s = (here_y + 1) * pw + here_x + 1
    g = (route[join, 1] + 1) * pw + route[join, 0] + 1
    f, expansions, _length = _search(cellb, pw, s, g, eight, cell, heap_f, heap_node, stack, gen, path)
    st[EXPANSIONS] += expansions
    if f == 0:
        return np.empty((0, 2), dtype=np.int64), np.empty(0)
    tail = n - join - 1
    new_route = np.empty((f + tail, 2), dtype=np.int64)
    new_to_go = np.empty(f + tail)
    for j in range(f):
        new_route[j, 0], new_route[j, 1] = path[2 * j], path[2 * j + 1]
    new_route[f:] = route[join + 1 :]
    new_to_go[f:] = to_go[join + 1 :]
    left = 0.0  # the length of the fresh path left from each cell, as global_local's _to_go
    new_to_go[f - 1] = left + to_go[join]
    for j in range(f - 2, -1, -1):
        diagonal = new_route[j, 0] != new_route[j + 1, 0] and new_route[j, 1] != new_route[j + 1, 1]
        left = left + (DIAGONAL_COST if diagonal else 1.0)
        new_to_go[j] = left + to_go[join]
    return new_route, new_to_go


@numba.njit(cache=True, nogil=True)
def drive_legs(drive, world, route, to_go, state, failed, mem, out):  # type: ignore[no-untyped-def]
    """Drive leg after leg along ``route`` (int64 ``(n, 2)``, ``to_go`` its distances left) from
    the ``state`` (``cfg``, ``st``, ``fl``), replanning where a drive stops short, until the goal
    or a leg for Python (a :class:`LegStatus`). ``drive`` is the policy, the rules and the map
    view the compiled drive reads; ``world`` the free cells ``[y, x]``, the clearance (or a
    dummy) and the map's A* arrays. The steps go into
    ``out`` (poses ``(budget + 1, 3)``, actions, waypoints and replan cells, rows of 2) at
    ``st[USED]``, ``st[N_WAYPOINTS]`` and ``st[REPLANS]``; ``failed`` holds the failure records
    (``st[N_FAILED]`` of them). ``mem``'s entered-pose table must be empty; it is left empty.
    Returns the status, the route and its distances to go, the waypoints and the records (new
    arrays where they grew)."""
    policy, rules, view = drive
    free, room, search = world
    cfg, st, fl = state
    poses, actions, waypoints, replan_cells = out
    k, gx, gy = cfg[K], cfg[GX], cfg[GY]
    while not (st[X] == gx and st[Y] == gy):
        at, spacing = st[AT], st[SPACING]
        i = next_waypoint(cfg[RULE], route, at, spacing, free, room)
        tx, ty = route[i, 0], route[i, 1]
        budget = cfg[STALL] if cfg[STALL] >= 0 else min(spacing, i - at) + 4
        st[LEG_I], st[LEG_BUDGET] = i, budget
        st[LEG_X], st[LEG_Y], st[LEG_H] = st[X], st[Y], st[H]
        row = failure_row(failed, st[N_FAILED], st[X], st[Y], st[H], tx, ty)
        # A loop ends the drive whatever its stall budget, so any budget would repeat it.
        if row >= 0 and (failed[row, 5] != _STALL or budget <= failed[row, 6]):
            return _REPEAT, route, to_go, waypoints, failed
        if cfg[RECOVER] and cfg[RECOVER_AFTER] and st[SINCE] >= cfg[RECOVER_AFTER]:
            return _FOLLOW, route, to_go, waypoints, failed
        waypoints = _grown(waypoints, st[N_WAYPOINTS] + 1)
        waypoints[st[N_WAYPOINTS], 0], waypoints[st[N_WAYPOINTS], 1] = tx, ty
        st[N_WAYPOINTS] += 1
        left = cfg[BUDGET] - st[USED]
        x, y, h = st[X], st[Y], st[H]
        if cfg[ALIGN]:
            h, n = align_turns(view, x, y, h, tx, ty, left, poses, actions, st[USED])
            st[USED] += n
            st[ALIGNED] += n
            st[RUN_TURNS] += n
            left -= n
        cap = cfg[DETOUR] * (i - at) + LEG_SLACK if cfg[DETOUR] else left
        most = min(left, cap)
        start_entered(mem, view, x, y, h, tx, ty)
        limits = Limits(tx, ty, most, budget, cfg[MAX_REVISITS])
        status = drive_steps(policy, rules, view, limits, mem, most + 1)
        ints = mem.ints
        steps = ints[_STEPS]
        u = st[USED]
        for s in range(steps):
            actions[u + s] = mem.actions[s]
            poses[u + s + 1, 0] = mem.poses[s + 1, 0]
            poses[u + s + 1, 1] = mem.poses[s + 1, 1]
            poses[u + s + 1, 2] = mem.poses[s + 1, 2]
        st[USED] = u + steps
        for slot in range(_N_COUNTS):  # the drive's counts, summed over the legs
            st[RUN_TURNS + slot] += ints[_COUNTED[slot]]
        fl[LENGTH] += mem.floats[_DRIVE_LENGTH]
        x, y, h = ints[_DX], ints[_DY], ints[_DH]
        st[LEG_STATUS], st[LEG_STALL], st[LEG_MAX], st[LEG_CAPPED] = status, budget, most, cap < left
        st[LEG_CELLS], st[LEG_ENTERED] = i - at, ints[_ENTERED]
        st[LEG_EX], st[LEG_EY], st[LEG_EH] = x, y, h
        forget(mem, view, steps + 1)
        if status == _COLLISION:
            return _LEG_COLLISION, route, to_go, waypoints, failed
        st[X], st[Y], st[H] = x, y, h
        if x == gx and y == gy:  # there, even if it stalled there on its way on
            return _GOAL, route, to_go, waypoints, failed
        if status == _ARRIVED:
            arrive(st, fl, to_go, i, k)
            continue
        if status == _STEP_BUDGET and cap >= left:
            return _OUT_OF_STEPS, route, to_go, waypoints, failed
        # Stalled, looped or past its detour cap: remember the failure (by where the leg began).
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
            route, to_go = _repair(search, st, route, to_go, i, x, y, k)
            if route.shape[0] == 0:
                return _NOT_CONNECTED, route, to_go, waypoints, failed
            st[AT] = 0
        if to_go[0] < fl[BEST] - 1e-6:  # the stalled drive still brought it nearer
            fl[BEST], st[SINCE] = to_go[0], 0
    return _GOAL, route, to_go, waypoints, failed


@numba.njit(cache=True, nogil=True)
def arrive(st, fl, to_go, i, k):  # type: ignore[no-untyped-def]
    """The progress rules on reaching waypoint ``i``: nearer the goal than ever resets the
    replans in a row; past every waypoint it stalled on, the spacing is ``k`` again."""
    st[AT] = i
    if to_go[i] < fl[BEST] - 1e-6:
        fl[BEST], st[SINCE] = to_go[i], 0
    if fl[STALLED_AT] < math.inf and to_go[i] < fl[STALLED_AT] - 1e-6:  # past the hard stretch
        fl[STALLED_AT], st[SPACING] = math.inf, k


class LegLoop:
    """One ``global-local`` plan's compiled state and output buffers (the Python side of
    :func:`drive_legs`): the settings, the route, the robot's pose and progress (``st``,
    ``fl``), every step's pose and action, and the run's counts, written into ``out`` by
    :meth:`finish`.

    Args:
        planner: the :class:`~qnav.planners.global_local.GlobalLocalPlanner` (its settings,
            its hybrid drive ``local`` and its route follower).
        grid, astar, room: the map, its :class:`~qnav.planners.astar.AStar` and, for the
            clearance rule, its clearance.
        pose, goal: the start ``(x, y, heading)`` and the goal; budget: the plan's step budget.
        route, to_go: the first A* route (cells) and its length left from each cell.
        out: the result whose ``waypoints``, ``recoveries`` and ``recovery_cells`` it fills as
            it goes (the rest at :meth:`finish`).
    """

    def __init__(self, planner, grid, astar, room, pose, goal, budget, route, to_go, out) -> None:  # type: ignore[no-untyped-def]
        local = planner.local
        self.planner, self.grid, self.astar, self.out = planner, grid, astar, out
        self.policy, self.rules, self.view = local.policy(), local.rules(), local.map_view(grid)
        self.free = np.ascontiguousarray(grid.free, dtype=np.bool_)
        self.room = np.zeros((1, 1)) if room is None else np.ascontiguousarray(room, dtype=np.float64)
        # AStar's work arrays, for the local repairs inside the compiled loop.
        a = astar
        self.search = (a._cellb, a._pw, a._eight, a._cell, a._heap_f, a._heap_node, a._stack, a._path)
        self.budget = int(budget)
        self.mem = local.leg_memory(self.budget)
        self.mem.seen[:] = -1  # drive_legs keeps it empty from leg to leg
        self.mem.counts[:] = 0
        self.cfg = np.array(
            [
                int(WaypointCode[planner.waypoints.name]),
                planner.spacing,
                -1 if planner.stall_budget is None else planner.stall_budget,
                planner.detour,
                int(planner.recover),
                planner.recover_after,
                int(planner.align),
                local.max_revisits,
                self.budget,
                planner.max_replans,
                goal[0],
                goal[1],
            ],
            dtype=np.int64,
        )
        self.route = np.array(route, dtype=np.int64).reshape(-1, 2)
        self.to_go = np.asarray(to_go, dtype=np.float64)
        self.st = np.zeros(N_STATE, dtype=np.int64)
        self.st[X], self.st[Y], self.st[H] = pose
        self.st[SPACING] = planner.spacing
        self.fl = np.array([math.inf, self.to_go[0], 0.0])
        self.poses = np.empty((self.budget + 1, 3), dtype=np.int64)
        self.poses[0] = pose
        self.actions = np.empty(max(self.budget, 1), dtype=np.int64)
        self.waypoints = np.empty((64, 2), dtype=np.int64)
        self.replan_cells = np.empty((self.budget + 1, 2), dtype=np.int64)
        self.failed = np.empty((16, N_FAILED_COLS), dtype=np.int64)
        self.recovery_steps = 0
        self._wrote = 0  # waypoints already in out.waypoints

    def pose(self) -> tuple[int, int, int]:
        x, y, h = self.st[X : H + 1].tolist()
        return (x, y, h)

    def drive(self) -> LegStatus:
        """:func:`drive_legs` from the current state (see :class:`LegStatus` for what it
        hands back)."""
        self.st[GEN] = self.astar._gen
        status, self.route, self.to_go, self.waypoints, self.failed = drive_legs(
            (self.policy, self.rules, self.view),
            (self.free, self.room, self.search),
            self.route,
            self.to_go,
            (self.cfg, self.st, self.fl),
            self.failed,
            self.mem,
            (self.poses, self.actions, self.waypoints, self.replan_cells),
        )
        self.astar._gen = int(self.st[GEN])
        n = int(self.st[N_WAYPOINTS])
        self.out.waypoints.extend(map(tuple, self.waypoints[self._wrote : n].tolist()))
        self._wrote = n
        return LegStatus(status)

    def leg_reason(self, record: np.ndarray | None = None) -> str:
        """Why a policy drive stopped short (as :meth:`LearnedPlanner.drive` says it, or
        ``detour`` where the leg's cap ended it): the last leg, or a failure ``record``."""
        status, stall, most, capped, cells, entered, x, y, h = (
            self.st[LEG_STATUS:] if record is None else record[5:]
        ).tolist()
        if status == Status.STALL:
            return f"stall: {stall} steps without getting nearer the goal"
        if status == Status.LOOP:
            return f"loop: pose {(x, y, Heading(h).name.lower())} entered {entered} times"
        if capped:
            return f"detour: {most} steps toward a waypoint {cells} route cells on"
        return f"step budget: {most} steps without reaching the goal"

    def failure(self) -> str:
        """The reason the drive the last leg would repeat failed with."""
        st = self.st
        i = int(st[LEG_I])
        row = failure_row(self.failed, st[N_FAILED], st[X], st[Y], st[H], self.route[i, 0], self.route[i, 1])
        return self.leg_reason(self.failed[row])

    def follow(self) -> str:
        """The route follower from ``route[AT]`` to the last leg's waypoint (a recovery);
        returns its reason (``""``: it got there, and the progress rules are applied)."""
        x, y, h = self.pose()
        at, i = int(self.st[AT]), int(self.st[LEG_I])
        self.out.waypoints.append((int(self.route[i, 0]), int(self.route[i, 1])))
        self.out.recoveries += 1
        self.out.recovery_cells.append((x, y))
        used = int(self.st[USED])
        cells = list(map(tuple, self.route[at : i + 1].tolist()))
        leg = self.planner._follow(self.grid, (x, y, h), cells, self.budget - used)
        n = len(leg.actions)
        if n:
            self.actions[used : used + n] = leg.actions
            self.poses[used + 1 : used + n + 1] = leg.poses[1:]
        self.st[USED] = used + n
        self.recovery_steps += n
        self.st[RUN_TURNS] += leg.turns
        self.fl[LENGTH] += leg.length
        self.st[X], self.st[Y], self.st[H] = leg.poses[-1]
        if not leg.reason:
            arrive(self.st, self.fl, self.to_go, i, self.planner.spacing)
        return leg.reason

    def finish(self, out) -> None:  # type: ignore[no-untyped-def]
        """The run's poses, cells, actions and counts into ``out``."""
        st, n = self.st, int(self.st[USED])
        poses = self.poses[: n + 1]
        out.poses = list(map(tuple, poses.tolist()))
        moved = np.ones(n + 1, dtype=bool)
        moved[1:] = (poses[1:, :2] != poses[:-1, :2]).any(axis=1)
        out.cells = list(map(tuple, poses[moved, :2].tolist()))
        out.actions = self.actions[:n].tolist()
        out.turns = int(st[RUN_TURNS])
        out.fallbacks = int(st[RUN_FALLBACKS])
        out.loops = int(st[RUN_LOOPS])
        out.replans = int(st[REPLANS])
        out.replan_cells = list(map(tuple, self.replan_cells[: out.replans].tolist()))
        out.expansions += int(st[EXPANSIONS])
        out.recovery_steps = self.recovery_steps
        out.aligned_steps = int(st[ALIGNED])
        out.decisions = Decisions(
            table=int(st[RUN_TABLE]),
            network=int(st[RUN_NETWORK]),
            rule=int(st[RUN_RULE]),
            escape=int(st[RUN_LOOPS]),
            route=self.recovery_steps + int(st[ALIGNED]),
            vetoes=int(st[RUN_VETOES]),
        )

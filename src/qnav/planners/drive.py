"""The one closed-loop drive of the learned planners (``qlearning``, ``ann``, ``hybrid``) and
of their floor, the ``rule`` planner, compiled, over a world that is static or live (moving obstacles).

Every step the robot senses its state (:func:`~qnav.learn.transition.sense`), the SCP shield
masks the actions (:func:`~qnav.learn.transition.allowed`), and the planner's source ranks the
allowed ones, best first (:func:`~qnav.planners.ranking.rank`: the Q-table, the network or the
SCP's goal-seeking rule, by planner).

The robot takes its best-ranked action that leads to a pose (cell, heading, and the 5x5 window
there) it has not entered yet; if every allowed action leads back, the one leading to the least
entered pose (a ``loop`` step). A static world has one window per cell, so there the memory is
per pose. The run ends on the
goal, on the step budget, on a pose entered more than ``max_revisits`` times, or, with a stall
budget, after that many steps in a row that brought it no nearer the goal (Euclidean).

Two rules of the reactive planners on top (:class:`Limits`; off in ``global-local``'s legs, which
have their route and stall budget instead):

- **A memory of where it has been** (``cell_memory`` 1): the drive counts how often the robot came
  onto each cell. Where the ranking's first action leads back to an entered pose (an escape), it
  takes, of the actions leading to a new pose, the one that leaves it on the cell it came onto
  least often (a turn leaves it where it is), ties to the better ranked, rather than simply the
  best-ranked new pose. So a robot going round a pocket is sent to the ground it has worn least,
  and leaves the pocket instead of re-entering it with another heading. A step whose first
  choice leads to a new pose is the policy's, memory or not.
- **Failing fast** (``stale_steps`` W >= 1): a run that came onto no cell it had never been on
  for W steps in a row ends as hopeless (:attr:`Status.HOPELESS`): it is going round ground it
  has covered, and on a static map the same rules will keep it there.

Who decided each step is counted as it is taken (:class:`~qnav.planners.ranking.Decider`): the
step's ranking came from the table, the network or the goal-seeking rule, and its first action
was taken; or the loop breaker took another action than the ranking's first (an escape, whoever
ranked). Each step is
counted once, so the four counts sum to the steps. A shield veto is a step whose first choice
before the mask (the same ranking with every moving action allowed) the SCP mask refused.

A live world is the same two arrays patched in place as obstacles move
(:class:`~qnav.robot.moving_map_arrays.LiveMaps`): the caller runs the drive one step at a time
(:meth:`DriveRun.step` with ``n = 1``) and advances the obstacles between calls; the window of
an entered pose is the one of the world the robot acted in. Every call to the shared rules goes
through the small wrappers below (``_sense`` ... ``_paper_key``; the network's in
:mod:`qnav.planners.ranking`).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np

from qnav.learn.encoders import N_FEATURES, network_key
from qnav.learn.transition import Rules, allowed, sense
from qnav.planners.entered import EMPTY as _EMPTY
from qnav.planners.entered import cell_key as _cell_key
from qnav.planners.entered import enter as _enter
from qnav.planners.entered import entered as _entered
from qnav.planners.entered import pose_key as _pose_key
from qnav.planners.ranking import Decider, Policy, Source, rank
from qnav.planners.slots import (
    BEST,
    BY_TABLE,
    ENTERED,
    FALLBACKS,
    LENGTH,
    LOOPS,
    N_CELLS,
    N_DRIVE,
    N_DRIVE_FLOATS,
    SINCE_BEST,
    SINCE_NEW,
    STARTED,
    STEPS,
    TURNS,
    VETOES,
    H,
    X,
    Y,
)
from qnav.robot.actions import ACTION_ROTATION, N_ACTIONS, Action
from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS, STEP_LENGTH
from qnav.robot.kinematics import HEADING_MASK, ahead_free, step_geometry
from qnav.robot.map_arrays import MapView
from qnav.robot.sensing import goal_direction, goal_distance


class Status(IntEnum):
    """Where a drive stands after a call."""

    RUNNING = 0  # the steps asked for were taken; the drive goes on
    ARRIVED = 1
    STEP_BUDGET = 2
    LOOP = 3
    STALL = 4
    COLLISION = 5  # a move into an obstacle: the shield's promise broken
    HOPELESS = 6  # no new cell for ``stale_steps`` steps in a row


class Limits(NamedTuple):
    """A drive's goal and endings: ``max_steps`` actions, ``stall_budget`` (-1: none),
    ``max_revisits`` entries of one pose, ``stale_steps`` steps without a new cell (-1: none);
    ``cell_memory``, 1 for escapes to the least-worn cell, 0 for none (the module docstring);
    and ``shortest``, 1 to allow forward only along an octile-shortest path to the goal."""

    gx: int
    gy: int
    max_steps: int
    stall_budget: int
    max_revisits: int
    stale_steps: int = -1
    cell_memory: int = 0
    #: 1: a forward step only where it brings the robot one octile-shortest step nearer the
    #: goal (global-local's legs: the policy chooses the staircase and the turns, never a
    #: detour; where the SCP forces a forward that is not, the turn onto a shortest heading).
    shortest: int = 0


class Memory(NamedTuple):
    """A run's arrays: ``ints`` and ``floats`` (a drive's slots, :mod:`qnav.planners.slots`),
    ``poses`` int64 ``(max_steps + 1, 3)``, ``actions`` int64 ``(max_steps,)``, the
    entered-pose table (``seen`` keys, ``-1`` empty, and ``counts``, a power-of-two capacity at
    least twice the poses a run can enter), the ranking's ``order`` int64 ``(7,)`` and
    ``scores`` float64 ``(7,)``, and ``buffers`` float64 ``(3, n)`` (the network's scratch)."""

    ints: np.ndarray
    floats: np.ndarray
    poses: np.ndarray
    actions: np.ndarray
    seen: np.ndarray
    counts: np.ndarray
    order: np.ndarray
    scores: np.ndarray
    buffers: np.ndarray


# -- the shared rules, each behind one wrapper ------------------------------------------------


@numba.njit(cache=True, nogil=True, inline="always")
def _sense(view, rules, x, y, h, gx, gy):  # type: ignore[no-untyped-def]
    key, rel, _phi = sense(view, rules, x, y, h, gx, gy)
    return key, rel


@numba.njit(cache=True, nogil=True, inline="always")
def _mask(view, x, y, h, rel):  # type: ignore[no-untyped-def]
    return np.int64(allowed(view, x, y, h, rel, True))


@numba.njit(cache=True, nogil=True, inline="always")
def _move(view, x, y, h, action, gx, gy):  # type: ignore[no-untyped-def]
    x2, y2, h2, moved, hit, _d, _r = step_geometry(
        view, x, y, h, action, gx, gy, goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
    )
    return np.int64(x2), np.int64(y2), np.int64(h2), moved, hit


@numba.njit(cache=True, nogil=True, inline="always")
def _paper_key(view, rules, key, x, y, h, gx, gy, rel):  # type: ignore[no-untyped-def]
    return network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))


# -- the drive ------------------------------------------------------------------------------

_TABLE_THEN_RULE, _TABLE_THEN_NETWORK = int(Source.TABLE_THEN_RULE), int(Source.TABLE_THEN_NETWORK)
_TABLE = int(Decider.TABLE)
_RUNNING, _ARRIVED, _STEP_BUDGET = int(Status.RUNNING), int(Status.ARRIVED), int(Status.STEP_BUDGET)
_LOOP, _STALL, _COLLISION = int(Status.LOOP), int(Status.STALL), int(Status.COLLISION)
_HOPELESS = int(Status.HOPELESS)
_FORWARD_BIT = np.int64(1) << int(Action.FORWARD)
_LEFT45, _RIGHT45 = int(Action.LEFT45), int(Action.RIGHT45)
_DIAGONAL_EXTRA = math.sqrt(2.0) - 1.0


@numba.njit(cache=True, nogil=True, inline="always")
def _octile(x, y, gx, gy):  # type: ignore[no-untyped-def]
    dx, dy = abs(gx - x), abs(gy - y)
    return max(dx, dy) + _DIAGONAL_EXTRA * min(dx, dy)


@numba.njit(cache=True, nogil=True, inline="always")
def _is_shortest(x, y, h, gx, gy):  # type: ignore[no-untyped-def]
    """Whether a step ahead with heading ``h`` is an octile-shortest step toward ``(gx, gy)``."""
    ahead = _octile(x + HEADING_DX[h], y + HEADING_DY[h], gx, gy)
    return ahead <= _octile(x, y, gx, gy) - STEP_LENGTH[h] + 1e-9


@numba.njit(cache=True, nogil=True, inline="always")
def _open_shortest(view, x, y, h, gx, gy):  # type: ignore[no-untyped-def]
    """Whether heading ``h`` gives an octile-shortest step toward ``(gx, gy)`` that is legal."""
    return _is_shortest(x, y, h, gx, gy) and ahead_free(view, x, y, h)


@numba.njit(cache=True, nogil=True, inline="always")
def _shortest_only(view, x, y, h, gx, gy, mask):  # type: ignore[no-untyped-def]
    """``mask`` without forward where the step ahead is no octile-shortest step toward
    ``(gx, gy)``, as long as some heading has a legal shortest step (else the shortest
    staircase is blocked here and the drive may detour: ``mask`` as it is). Where that leaves
    nothing (the SCP forces forward with the goal exactly 45 degrees off the heading: its
    goal-seeking rule, not a guard against walls), the 45-degree turns onto a heading with a
    legal shortest step instead: a turn in place hits nothing."""
    if mask & _FORWARD_BIT == 0 or _is_shortest(x, y, h, gx, gy):
        return mask
    blocked = True
    for other in range(N_HEADINGS):
        if _open_shortest(view, x, y, other, gx, gy):
            blocked = False
            break
    if blocked:
        return mask
    rest = mask & ~_FORWARD_BIT
    if rest != 0:
        return rest
    for turn in (_LEFT45, _RIGHT45):
        if _open_shortest(view, x, y, (h + ACTION_ROTATION[turn]) & HEADING_MASK, gx, gy):
            rest |= np.int64(1) << turn
    return rest if rest != 0 else mask


@numba.njit(cache=True, nogil=True, inline="always")
def _put(poses: np.ndarray, i: int, x: int, y: int, h: int) -> None:
    poses[i, 0] = x
    poses[i, 1] = y
    poses[i, 2] = h


@numba.njit(cache=True, nogil=True)
def _start(mem, view, x: int, y: int, h: int, gx: int, gy: int) -> None:
    mem.ints[:] = 0
    mem.ints[X], mem.ints[Y], mem.ints[H] = x, y, h
    mem.floats[LENGTH] = 0.0
    mem.floats[BEST] = goal_distance(x, y, gx, gy)
    _put(mem.poses, 0, x, y, h)
    mem.seen[:] = _EMPTY
    mem.counts[:] = 0
    _enter(mem, _pose_key(view, x, y, h))
    mem.ints[STARTED] = 1


@numba.njit(cache=True, nogil=True)
def start_entered(mem, view, x: int, y: int, h: int, gx: int, gy: int) -> None:
    """Start a drive from ``(x, y, h)`` toward ``(gx, gy)`` on ``mem`` whose entered-pose table
    is already empty (:func:`~qnav.planners.entered.forget`): what the first call of :func:`drive_steps` does,
    without clearing the whole table, for a caller that drives many short legs."""
    ints = mem.ints
    ints[:] = 0
    ints[X], ints[Y], ints[H] = x, y, h
    mem.floats[LENGTH] = 0.0
    mem.floats[BEST] = goal_distance(x, y, gx, gy)
    _put(mem.poses, 0, x, y, h)
    _enter(mem, _pose_key(view, x, y, h))
    ints[STARTED] = 1


@numba.njit(cache=True, nogil=True)
def drive_steps(policy, rules, view, limits, mem, n_steps):  # type: ignore[no-untyped-def]
    """Up to ``n_steps`` steps of the drive whose state is ``mem`` (on the first call, from the
    pose in its ``X``, ``Y``, ``H`` slots); returns a :class:`Status`."""
    ints, floats = mem.ints, mem.floats
    gx, gy = limits.gx, limits.gy
    cells = limits.cell_memory != 0 or limits.stale_steps > 0  # the cell counts kept
    if ints[STARTED] == 0:
        _start(mem, view, ints[X], ints[Y], ints[H], gx, gy)
        if cells:
            _enter(mem, _cell_key(view, ints[X], ints[Y]))
            ints[N_CELLS] = 1
    x, y, h = ints[X], ints[Y], ints[H]
    status = _RUNNING
    for _ in range(n_steps):
        if x == gx and y == gy:
            status = _ARRIVED
            break
        if ints[STEPS] >= limits.max_steps:
            status = _STEP_BUDGET
            break
        key, rel = _sense(view, rules, x, y, h, gx, gy)
        shield = _mask(view, x, y, h, rel)
        mask = _shortest_only(view, x, y, h, gx, gy, shield) if limits.shortest else shield
        paper = _paper_key(view, rules, key, x, y, h, gx, gy, rel)
        n, decider, first = rank(policy, key, paper, rel, mask, mem)
        # A fallback: the table knew nothing (the ann's network and the rule are their own source).
        reads_table = policy.source == _TABLE_THEN_RULE or policy.source == _TABLE_THEN_NETWORK
        ints[FALLBACKS] += decider != _TABLE and reads_table
        if first >= 0 and (shield >> first) & 1 == 0:  # the shield refused the first choice
            ints[VETOES] += 1
        pick, fewest = 0, np.int64(1) << 62
        for i in range(n):  # the best action that leads somewhere new, else the least entered
            x2, y2, h2, _moved, _hit = _move(view, x, y, h, mem.order[i], gx, gy)
            c = _entered(mem, _pose_key(view, x2, y2, h2))
            if c < fewest:
                pick, fewest = i, c
            if c == 0:
                break
        if limits.cell_memory and pick != 0 and fewest == 0:
            # An escape with a memory: of the new poses (none ranked before ``pick``), the one on
            # the cell come onto least often, ties to the better ranked.
            least = np.int64(1) << 62
            for i in range(pick, n):
                x2, y2, h2, _moved, _hit = _move(view, x, y, h, mem.order[i], gx, gy)
                if _entered(mem, _pose_key(view, x2, y2, h2)) == 0:
                    w = _entered(mem, _cell_key(view, x2, y2))
                    if w < least:
                        pick, least = i, w
        action = mem.order[pick]
        if pick != 0:  # an escape, whoever ranked
            ints[LOOPS] += 1
        else:
            ints[BY_TABLE + decider] += 1
        x2, y2, h2, moved, hit = _move(view, x, y, h, action, gx, gy)
        mem.actions[ints[STEPS]] = action
        ints[STEPS] += 1
        s = ints[STEPS]
        if hit:  # the pose stays; the crash took its step
            _put(mem.poses, s, x, y, h)
            status = _COLLISION
            break
        x, y, h = x2, y2, h2
        _put(mem.poses, s, x, y, h)
        floats[LENGTH] += moved
        ints[TURNS] += action != Action.FORWARD
        entered = _enter(mem, _pose_key(view, x, y, h))  # the window of the world acted in
        if cells:
            ints[SINCE_NEW] += 1
            if moved > 0 and _enter(mem, _cell_key(view, x, y)) == 1:
                ints[SINCE_NEW] = 0
                ints[N_CELLS] += 1
        if entered > limits.max_revisits:
            ints[ENTERED] = entered
            status = _LOOP
            break
        if limits.stale_steps > 0 and ints[SINCE_NEW] >= limits.stale_steps and not (x == gx and y == gy):
            status = _HOPELESS
            break
        if limits.stall_budget >= 0:
            d = goal_distance(x, y, gx, gy)
            if d < floats[BEST] - 1e-9:
                floats[BEST], ints[SINCE_BEST] = d, 0
            else:
                ints[SINCE_BEST] += 1
            if ints[SINCE_BEST] >= limits.stall_budget and not (x == gx and y == gy):
                status = _STALL
                break
    ints[X], ints[Y], ints[H] = x, y, h
    return status


def new_memory(max_steps: int, hidden: int) -> Memory:
    """A run's arrays for up to ``max_steps`` steps and a network of ``hidden`` units (contents
    unset: a drive's first call sets what it reads)."""
    steps = max(int(max_steps), 0)
    return Memory(
        np.zeros(N_DRIVE, dtype=np.int64),
        np.zeros(N_DRIVE_FLOATS, dtype=np.float64),
        np.empty((steps + 1, 3), dtype=np.int64),
        np.empty(max(steps, 1), dtype=np.int64),
        np.empty(_capacity(steps), dtype=np.int64),
        np.empty(_capacity(steps), dtype=np.int64),
        np.zeros(N_ACTIONS, dtype=np.int64),
        np.zeros(N_ACTIONS, dtype=np.float64),
        np.zeros((3, max(N_FEATURES, hidden, N_ACTIONS)), dtype=np.float64),
    )


def _capacity(steps: int) -> int:
    """The entered-pose table's size: a power of two, at least twice the keys of a run (its
    poses and, with a cell memory, as many cells at most)."""
    return 1 << max(4, (4 * steps + 8).bit_length())


def fits(memory: Memory, max_steps: int, hidden: int) -> bool:
    """Whether ``memory`` holds a run of ``max_steps`` steps with a network of ``hidden`` units
    (a larger entered-pose table only changes where the poses are kept, never their counts)."""
    steps = max(int(max_steps), 0)
    return (
        memory.poses.shape[0] >= steps + 1
        and memory.seen.size >= _capacity(steps)
        and memory.buffers.shape[1] >= max(N_FEATURES, hidden, N_ACTIONS)
    )


class DriveRun:
    """One drive: its :class:`Limits`, its :class:`Memory`, and the :class:`Status` it ended on.

    Args:
        policy, rules, view: the planner, the learning rules and the world (a
            :class:`~qnav.robot.map_arrays.MapView`; a live world's arrays change in place).
        pose: the start ``(x, y, heading)``; goal: ``(x, y)``; both on free cells.
        max_steps, stall_budget (``None``: none), max_revisits, stale_steps (``None``: none):
            the endings; cell_memory: escapes to the least-worn cell (the module docstring);
            shortest: forward only on an octile-shortest step toward the goal (:class:`Limits`).
        memory: arrays to reuse (:func:`new_memory`, big enough: :func:`fits`), else new ones;
            a run owns them until the next run given them starts.
    """

    def __init__(
        self,
        policy: Policy,
        rules: Rules,
        view: MapView,
        pose: tuple[int, int, int],
        goal: tuple[int, int],
        max_steps: int,
        stall_budget: int | None,
        max_revisits: int,
        memory: Memory | None = None,
        *,
        stale_steps: int | None = None,
        cell_memory: bool = False,
        shortest: bool = False,
    ) -> None:
        self.policy, self.rules, self.view = policy, rules, view
        steps = max(int(max_steps), 0)
        stall = -1 if stall_budget is None else int(stall_budget)
        stale = -1 if stale_steps is None else int(stale_steps)
        gx, gy = int(goal[0]), int(goal[1])
        memory_flag, shortest_flag = int(bool(cell_memory)), int(bool(shortest))
        self.limits = Limits(gx, gy, steps, stall, int(max_revisits), stale, memory_flag, shortest_flag)
        hidden = policy.w1.shape[0]
        if memory is None or not fits(memory, steps, hidden):
            memory = new_memory(steps, hidden)
        self.memory = memory
        # The start pose; the drive's first call enters it (one compiled call for a whole drive).
        x, y, h = (int(v) for v in pose)
        ints = memory.ints
        ints[:] = 0
        ints[X], ints[Y], ints[H] = x, y, h % 8
        memory.floats[LENGTH] = 0.0
        memory.poses[0] = ints[X : H + 1]
        self.status = Status.RUNNING

    def step(self, n: int | None = None) -> Status:
        """Drive on for ``n`` steps (``None``: to the end); returns the status."""
        if self.status == Status.RUNNING:
            n = self.limits.max_steps + 1 if n is None else n
            self.status = Status(drive_steps(self.policy, self.rules, self.view, self.limits, self.memory, n))
        return self.status

    @property
    def steps(self) -> int:
        return int(self.memory.ints[STEPS])

    @property
    def pose(self) -> tuple[int, int, int]:
        x, y, h = self.memory.ints[X : H + 1].tolist()
        return (x, y, h)

    def poses(self) -> list[tuple[int, int, int]]:
        """``(x, y, heading)`` after every step, the start first."""
        return list(zip(*self.memory.poses[: self.steps + 1].T.tolist(), strict=True))

    def cells(self) -> list[tuple[int, int]]:
        """The cells driven through, start first, each once per visit (turns add none)."""
        xy = self.memory.poses[: self.steps + 1, :2]
        moved = np.ones(len(xy), dtype=bool)
        moved[1:] = (xy[1:] != xy[:-1]).any(axis=1)
        return list(zip(*xy[moved].T.tolist(), strict=True))

    def actions(self) -> list[int]:
        """The actions executed (no final ``stop``)."""
        return self.memory.actions[: self.steps].tolist()

    def count(self, slot: int) -> int:
        """An integer of the run's state (``TURNS``, ``FALLBACKS``, ``LOOPS``, ``ENTERED``,
        ``BY_TABLE``, ``BY_NETWORK``, ``BY_RULE``, ``VETOES``; with a cell memory or a
        hopeless-run window ``SINCE_NEW`` and ``N_CELLS``)."""
        return int(self.memory.ints[slot])

    @property
    def length(self) -> float:
        return float(self.memory.floats[LENGTH])

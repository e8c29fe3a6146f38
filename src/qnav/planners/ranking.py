"""How a learned planner ranks the allowed actions of one step, best first (:func:`rank`),
for the closed-loop drive (:mod:`qnav.planners.drive`) and the agents judged through it
(:mod:`qnav.bench.agent_drive`):

- the Q-table row of the state, over the actions tried there (``qlearning``, ``hybrid``);
- where the table has tried no allowed action: the network's scores of the state's paper key
  (``hybrid``, a fallback) or the SCP's goal-seeking rule first, then the other allowed
  actions in action order (``qlearning``, a fallback);
- the ANN-only network's scores, always (``ann``);
- the SCP's goal-seeking rule first, then the other allowed actions in action order, always
  (``rule``: no learning at all, the floor a learned planner must clear).

Scores rank high first, ties to the lower action. :func:`rank` also says who ranked
(:class:`Decider`) and the policy's first choice before the SCP mask (a shield veto where the
mask refused it).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np

from qnav.learn.network import scores_into
from qnav.learn.scp import seek_goal
from qnav.learn.table import find
from qnav.robot.actions import N_ACTIONS

#: The moving actions (``stop`` is the rule "stop at the goal", never ranked).
MOVING_ACTIONS = N_ACTIONS - 1


class Source(IntEnum):
    """What ranks a learned planner's actions."""

    TABLE_THEN_RULE = 0  # qlearning
    TABLE_THEN_NETWORK = 1  # hybrid
    NETWORK = 2  # ann
    RULE = 3  # rule: the goal-seeking rule alone


class Decider(IntEnum):
    """Who ranked the actions of a step (:func:`rank`); the loop breaker's own choice is counted
    apart, as ``ESCAPES``."""

    TABLE = 0  # the Q-table row, over the allowed actions tried in the state
    NETWORK = 1  # the network's scores (the hybrid's fallback; the ann planner always)
    RULE = 2  # the SCP's goal-seeking rule (qlearning's fallback; the rule planner always)


class Policy(NamedTuple):
    """A learned planner as the compiled drive reads it: its :class:`Source`, the Q-table's
    arrays (``keys`` int64 ``(cap,)``, ``q`` float64 and ``visits`` int64 ``(cap, 7)``) and the
    network's weights (``w1`` ``(hidden, 28)``, ``b1``, ``w2`` ``(7, hidden)``, ``b2``; zeros
    when the source reads none) with its read-out rule."""

    source: int
    keys: np.ndarray
    q: np.ndarray
    visits: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    paper_rule: bool


# -- the network, behind one wrapper --------------------------------------------------------


@numba.njit(cache=True, nogil=True, inline="always")
def _scores(policy, paper, buffers):  # type: ignore[no-untyped-def]
    """The network's 7 scores of the paper key ``paper`` into ``buffers[2, :7]``."""
    scores_into(paper, policy.w1, policy.b1, policy.w2, policy.b2, policy.paper_rule, buffers)


# -- one decision ---------------------------------------------------------------------------

_TABLE_THEN_RULE, _NETWORK = int(Source.TABLE_THEN_RULE), int(Source.NETWORK)
_TABLE_THEN_NETWORK, _RULE_ONLY = int(Source.TABLE_THEN_NETWORK), int(Source.RULE)
_TABLE, _BY_NET, _RULE = int(Decider.TABLE), int(Decider.NETWORK), int(Decider.RULE)
_ALL_MOVING = np.int64((1 << MOVING_ACTIONS) - 1)


@numba.njit(cache=True, nogil=True)
def _sort_allowed(mask: np.int64, scores: np.ndarray, order: np.ndarray) -> np.int64:
    """The allowed actions of ``mask`` into ``order``, highest score first, ties to the lower
    action (an insertion sort of at most 6, fed in action order, so it is stable)."""
    n = 0
    for a in range(MOVING_ACTIONS):
        if (mask >> a) & 1:
            i = n
            while i > 0 and scores[a] > scores[order[i - 1]]:
                order[i] = order[i - 1]
                i -= 1
            order[i] = a
            n += 1
    return n


@numba.njit(cache=True, nogil=True, inline="always")
def _best_moving(scores: np.ndarray) -> np.int64:
    """The moving action of highest score (ties to the lower action); -1 if all are -inf."""
    best, first = -np.inf, np.int64(-1)
    for a in range(MOVING_ACTIONS):
        if scores[a] > best:
            best, first = scores[a], np.int64(a)
    return first


@numba.njit(cache=True, nogil=True)
def rank(policy, key, paper, rel, mask, mem):  # type: ignore[no-untyped-def]
    """The actions allowed by ``mask`` in the state of table key ``key`` and paper key ``paper``
    (bearing ``rel`` to the goal), best first, into ``mem.order``; returns how many, the
    :class:`Decider` that ranked them, and the policy's first choice before the mask: the same
    ranking with every moving action allowed (the table's best tried moving action where it has
    tried one, else the network's best, else the goal-seeking rule's choice with nothing masked;
    see the module docstring). No scores are computed twice: the network runs once a step."""
    scores, order = mem.scores, mem.order
    first = np.int64(-1)
    if policy.source != _NETWORK and policy.source != _RULE_ONLY:
        row = find(policy.keys, key)
        if row >= 0:
            known = False
            best = -np.inf
            for a in range(N_ACTIONS):
                ever = policy.visits[row, a] > 0
                if ever and a < MOVING_ACTIONS and policy.q[row, a] > best:
                    best, first = policy.q[row, a], np.int64(a)
                tried = ever and (mask >> a) & 1 == 1
                scores[a] = policy.q[row, a] if tried else -np.inf
                known |= tried
            if known:
                return _sort_allowed(mask, scores, order), _TABLE, first
    if policy.source == _TABLE_THEN_RULE or policy.source == _RULE_ONLY:
        chosen = seek_goal(mask, rel)
        order[0] = chosen
        n = 1
        for a in range(MOVING_ACTIONS):
            if (mask >> a) & 1 and a != chosen:
                order[n] = a
                n += 1
        if first < 0:
            first = np.int64(seek_goal(_ALL_MOVING, rel))
        return n, _RULE, first
    _scores(policy, paper, mem.buffers)
    for a in range(N_ACTIONS):
        scores[a] = mem.buffers[2, a]
    if first < 0:
        first = _best_moving(scores)
    return _sort_allowed(mask, scores, order), _BY_NET, first

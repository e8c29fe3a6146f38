"""One drive for every agent of ``qnav bench rl``: the SCP shield, the agent's ranking, and the
hybrid planner's loop breaker (on or off), so agents differ only in how they rank actions.

Every step the shield masks the moving actions (:func:`~qnav.learn.transition.allowed`, the
SCP), the agent ranks the allowed ones best first (a :data:`Ranker`), and:

- ``escape=True``: the robot takes its best-ranked action that leads to a pose (cell, heading)
  it has not entered yet; if every allowed action leads back, the one leading to the least
  entered pose: the loop breaker of :mod:`qnav.planners.drive`, step for step (a test drives
  the hybrid planner's ranking through both and requires the same runs);
- ``escape=False``: the robot takes the best-ranked action, always.

A run ends on the goal, on the step budget, or on a pose entered more than ``max_revisits``
times (a loop). The map is static, so a pose's 5x5 window is fixed and the pose alone keys
the memory.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from qnav.learn.encoders import N_FEATURES, network_key
from qnav.learn.transition import Rules, allowed, sense
from qnav.planners.drive import new_memory
from qnav.planners.learned import LearnedPlanner
from qnav.planners.ranking import MOVING_ACTIONS, rank
from qnav.robot.kinematics import step_geometry
from qnav.robot.map_arrays import MapView
from qnav.robot.sensing import bearing, goal_direction, goal_distance
from qnav.world.grid import Cell

#: ``ranker(view, x, y, heading, gx, gy, mask)``: the moving actions allowed by ``mask`` (bit
#: ``a`` set: action ``a`` allowed), best first.
Ranker = Callable[[MapView, int, int, int, int, int, int], Sequence[int]]


@dataclass(frozen=True)
class Outcome:
    """One drive: arrived or not, its length (cells), steps, loop-breaker escapes, seconds."""

    success: bool
    length: float
    steps: int
    escapes: int
    seconds: float
    reason: str  # "" on arrival, else "step budget", "loop" or "no action"


def drive(
    view: MapView,
    ranker: Ranker,
    start: Cell,
    heading: int,
    goal: Cell,
    max_steps: int,
    *,
    escape: bool,
    max_revisits: int = 3,
) -> Outcome:
    """Drive ``ranker`` from ``start`` (facing ``heading``) toward ``goal`` under the shield, with
    or without the loop breaker (module docstring), for at most ``max_steps`` actions."""
    t0 = time.perf_counter()
    (x, y), h, (gx, gy) = start, int(heading) % 8, goal
    entered = {(x, y, h): 1}
    length, steps, escapes, reason = 0.0, 0, 0, "step budget"
    while steps < max_steps:
        if (x, y) == (gx, gy):
            reason = ""
            break
        mask = int(allowed(view, x, y, h, bearing(x, y, h, gx, gy), True))
        order = list(ranker(view, x, y, h, gx, gy, mask))
        if not order:
            reason = "no action"
            break
        pick = order[0]
        direction, distance = goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
        if escape:
            fewest = None
            for a in order:
                x2, y2, h2, *_ = step_geometry(view, x, y, h, a, gx, gy, direction, distance)
                c = entered.get((int(x2), int(y2), int(h2)), 0)
                if fewest is None or c < fewest:
                    pick, fewest = a, c
                if c == 0:
                    break
            escapes += pick != order[0]
        x2, y2, h2, moved, hit, _, _ = step_geometry(view, x, y, h, pick, gx, gy, direction, distance)
        steps += 1
        if hit:  # the shield forbids it; an agent's ranking never reaches here
            raise AssertionError(f"the shield let a collision through at {(x, y, h)}, action {pick}")
        x, y, h = int(x2), int(y2), int(h2)
        length += float(moved)
        entered[(x, y, h)] = entered.get((x, y, h), 0) + 1
        if entered[(x, y, h)] > max_revisits:
            reason = "loop"
            break
    else:
        if (x, y) == (gx, gy):
            reason = ""
    return Outcome(not reason, length, steps, escapes, time.perf_counter() - t0, reason)


def planner_ranker(planner: LearnedPlanner) -> Ranker:
    """The ranking of a learned planner (``hybrid``: the Q-table where it has tried an allowed
    action, else the network), as its compiled drive ranks (:func:`qnav.planners.ranking.rank`)."""
    policy, rules = planner.policy(), planner.rules()
    memory = new_memory(1, policy.w1.shape[0])

    def ranked(view: MapView, x: int, y: int, h: int, gx: int, gy: int, mask: int) -> list[int]:
        key, rel, _ = sense(view, rules, x, y, h, gx, gy)
        paper = network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))
        n, _, _ = rank(policy, key, paper, rel, np.int64(mask), memory)
        return memory.order[:n].tolist()

    return ranked


def score_ranker(rules: Rules, scores: Callable[[np.ndarray], np.ndarray]) -> Ranker:
    """A ranking by ``scores(observation)``: the 7 scores of the environment's 28-value
    observation (``qnav/GridNav-v0``'s, under ``rules``), the allowed actions highest first,
    ties to the lower action."""
    from qnav.env.kernels import sense_pose

    obs = np.zeros((1, N_FEATURES), dtype=np.int64)

    def ranked(view: MapView, x: int, y: int, h: int, gx: int, gy: int, mask: int) -> list[int]:
        sense_pose(view, rules, x, y, h, gx, gy, obs)
        s = scores(obs[0])
        ok = [a for a in range(MOVING_ACTIONS) if (mask >> a) & 1]
        return sorted(ok, key=lambda a: (-float(s[a]), a))

    return ranked

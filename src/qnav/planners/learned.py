"""The learned planners (SPEC section 8): ``qlearning``, ``ann`` and ``hybrid``, each driving
the robot closed-loop from start to goal behind the SCP shield.

Every step the robot senses its state, the planner ranks the actions the SCP allows (so no
planner ever moves into an obstacle), and the best-ranked one is executed:

- ``qlearning``: the Q-table's values over the actions tried in that state;
- ``ann``: the network trained without Q-learning on the SCP's goal-seeking rule (paper Fig. 2);
- ``hybrid``: the Q-table where the state is known, the table-trained network elsewhere
  (paper Fig. 3).

Where the Q-table knows nothing (it has tried no allowed action in that state) the hybrid asks
its network and ``qlearning`` falls back to the SCP's goal-seeking rule; ``fallbacks`` counts
those steps. A failed run keeps the cells it drove in ``cells`` (to draw), with an infinite
``length``.

Loops: a pose (cell and heading) visited before means the robot is going round. The planner
then takes its best-ranked action that leads to a pose not yet visited; if every allowed action
leads back, the one leading to the least visited pose. A pose entered more than
``max_revisits`` times ends the run as a failure (reason ``loop``). A run that has not arrived
within its step budget fails with reason ``step budget``. Neither is ever reported as success.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.dynamics import allowed, make_rules, sense, transition
from qnav.learn.encoders import features, network_key
from qnav.learn.model import Model
from qnav.learn.network import Network
from qnav.learn.scp import seek_goal
from qnav.planners.result import PlanResult
from qnav.robot.actions import N_ACTIONS, Action
from qnav.robot.headings import Heading
from qnav.robot.maps import MapSet
from qnav.robot.sensing import bearing, goal_distance
from qnav.world.grid import Cell, Grid

PLANNER_NAMES = ("hybrid", "qlearning", "ann")
MOVING_ACTIONS = N_ACTIONS - 1


@dataclass
class Sensed:
    """What a planner is given at each step: the learner's key, the paper's 28 values, the mask."""

    key: int
    features: np.ndarray
    mask: int
    rel: float


@dataclass
class Drive:
    """One closed-loop drive toward a goal (:meth:`LearnedPlanner.drive`)."""

    poses: list[tuple[int, int, int]]  # (x, y, heading) after every step, the start pose first
    actions: list[int]  # the actions executed (moves and turns; no final ``stop``)
    length: float = 0.0
    turns: int = 0
    fallbacks: int = 0
    loops: int = 0
    reason: str = ""  # why it stopped short of the goal; "" when it arrived

    @property
    def arrived(self) -> bool:
        return not self.reason

    def cells(self) -> list[Cell]:
        """The cells it drove through, start first, each once per visit (turns add none)."""
        cells = [self.poses[0][:2]]
        for x, y, _ in self.poses[1:]:
            if (x, y) != cells[-1]:
                cells.append((x, y))
        return cells


class LearnedPlanner:
    """A closed-loop planner driven by a trained :class:`~qnav.learn.model.Model`.

    Args:
        model: the trained model.
        kind: ``"hybrid"``, ``"qlearning"`` or ``"ann"``.
        max_revisits: how often a pose may be entered before the run counts as a loop.
        steps_per_side: the step budget is this times (width + height) unless ``plan`` is given one.
    """

    def __init__(
        self, model: Model, kind: str = "hybrid", max_revisits: int = 3, steps_per_side: int = 4
    ) -> None:
        if kind not in PLANNER_NAMES:
            raise ArgumentError(f"planner {kind!r} is not one of {', '.join(PLANNER_NAMES)}")
        if kind == "ann" and model.ann is None:
            raise ArgumentError(
                "this model has no ANN-only network; train it with the full pipeline (qnav demo)"
            )
        if kind == "hybrid" and model.network is None:
            raise ArgumentError(
                "this model has no network trained on its Q-table; run the hybrid pipeline first"
            )
        self.model = model
        self.name = kind
        self.max_revisits = max_revisits
        self.steps_per_side = steps_per_side
        self._maps: dict[str, MapSet] = {}

    # -- one decision ----------------------------------------------------------------------------
    def scores(self, sensed: Sensed) -> tuple[np.ndarray | None, bool]:
        """Scores of the 7 actions (higher is better) and whether a fallback was needed.

        ``None`` scores mean "use the goal-seeking rule".
        """
        table = self.model.table
        if self.name in ("qlearning", "hybrid"):
            row = table.row(sensed.key)
            if row >= 0:
                tried = table.visits[row] > 0
                allowed_tried = tried & _bits(sensed.mask)
                if allowed_tried.any():
                    return np.where(allowed_tried, table.q[row], -np.inf), False
            if self.name == "qlearning":
                return None, True
            return self._net_scores(self.model.network, sensed), True
        return self._net_scores(self.model.ann, sensed), False

    @staticmethod
    def _net_scores(net: Network | None, sensed: Sensed) -> np.ndarray | None:
        if net is None:
            return None
        return net.scores(sensed.features[None, :].astype(np.float64))[0]

    def ranking(self, sensed: Sensed) -> tuple[list[int], bool]:
        """The allowed actions, best first, and whether a fallback chose."""
        scores, fallback = self.scores(sensed)
        allowed_actions = [a for a in range(MOVING_ACTIONS) if (sensed.mask >> a) & 1]
        if scores is None:
            first = int(seek_goal(sensed.mask, sensed.rel))
            rest = [a for a in allowed_actions if a != first]
            return [first, *rest], True
        ranked = sorted(allowed_actions, key=lambda a: (-scores[a], a))
        return ranked, fallback

    def act(self, observation: np.ndarray, info: dict[str, object]) -> Action:
        """The action for one step of closed-loop control in ``qnav/GridNav-v0``: ``observation``
        is its 28 values, ``info`` its step info (``state_key`` and ``action_mask``)."""
        mask_arr = np.asarray(info["action_mask"], dtype=np.int64)
        mask = int(sum(int(m) << a for a, m in enumerate(mask_arr)))
        if mask == 0:
            return Action.STOP
        sensed = Sensed(int(info["state_key"]), np.asarray(observation), mask, _bearing_from(info))
        ranked, _ = self.ranking(sensed)
        return Action(ranked[0])

    # -- a whole run -----------------------------------------------------------------------------
    def _mapset(self, grid: Grid) -> MapSet:
        key = grid.digest()
        if key not in self._maps:
            self._maps[key] = MapSet.build([grid], self.model.config.learning.corner_cutting)
        return self._maps[key]

    def plan(
        self,
        grid: Grid,
        start: Cell,
        goal: Cell,
        heading: int | Heading = Heading.EAST,
        max_steps: int | None = None,
    ) -> PlanResult:
        """Drive from ``start`` (facing ``heading``) toward ``goal`` and report what happened."""
        t0 = time.perf_counter()
        start, goal, budget = check_query(grid, start, goal, self.steps_per_side, max_steps)
        run = self.drive(grid, (start[0], start[1], int(heading) % 8), goal, budget)
        success = run.arrived
        actions = [*run.actions, int(Action.STOP)] if success else run.actions
        return PlanResult(
            planner=self.name,
            success=success,
            cells=run.cells(),
            length=run.length if success else float("inf"),
            seconds=time.perf_counter() - t0,
            reason=run.reason,
            poses=run.poses,
            actions=actions,
            turns=run.turns,
            steps=len(run.actions),
            collisions=0,
            fallbacks=run.fallbacks,
            loops=run.loops,
        )

    def drive(
        self,
        grid: Grid,
        pose: tuple[int, int, int],
        goal: Cell,
        max_steps: int,
        stall_budget: int | None = None,
    ) -> Drive:
        """Drive closed-loop from ``pose`` (x, y, heading) toward ``goal`` (both on free cells)
        for at most ``max_steps`` actions: the stepping primitive of :meth:`plan` and of the
        global-local planner, which drives to one waypoint after another.

        The run ends on arrival, on a loop (see the module docstring), on the step budget, or,
        with ``stall_budget``, when ``stall_budget`` steps in a row brought the robot no nearer
        (Euclidean) to ``goal`` than it had been (reason ``stall``).
        """
        cfg = self.model.config
        maps = self._mapset(grid)
        rules = make_rules(cfg.state, cfg.reward, 1.0)  # a drive scores with gamma 1
        view = maps.view()
        x, y, h = int(pose[0]), int(pose[1]), int(pose[2]) % 8
        gx, gy = int(goal[0]), int(goal[1])
        key, rel, phi = sense(view, rules, x, y, h, gx, gy)
        run = Drive(poses=[(x, y, h)], actions=[])
        visits = Counter({(x, y, h): 1})
        best, since_best = goal_distance(x, y, gx, gy), 0
        while True:
            if (x, y) == (gx, gy):
                break
            if len(run.actions) >= max_steps:
                run.reason = f"step budget: {max_steps} steps without reaching the goal"
                break
            mask = int(allowed(view, x, y, h, rel, True))
            paper_key = network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))
            sensed = Sensed(int(key), features(int(paper_key)), mask, float(rel))
            ranked, fell_back = self.ranking(sensed)
            run.fallbacks += fell_back
            choice, nxt = None, None
            for a in ranked:  # the best action that leads somewhere new
                out = transition(view, rules, x, y, h, a, gx, gy, phi)
                if visits[(int(out[0]), int(out[1]), int(out[2]))] == 0:
                    choice, nxt = a, out
                    break
            if choice is None:  # every allowed action leads back: the least visited pose
                outs = [
                    (
                        a,
                        transition(view, rules, x, y, h, a, gx, gy, phi),
                    )
                    for a in ranked
                ]
                choice, nxt = min(outs, key=lambda ao: visits[(int(ao[1][0]), int(ao[1][1]), int(ao[1][2]))])
            if choice != ranked[0]:
                run.loops += 1
            x2, y2, h2, moved, hit, _reached, key, rel, phi, _r = nxt
            if hit:  # the shield's promise; a failure here is a bug in qnav, not bad input
                raise RuntimeError(f"the SCP shield let a collision through at {(x, y, h)}")
            x, y, h = int(x2), int(y2), int(h2)
            run.actions.append(int(choice))
            run.length += moved
            run.turns += choice != 0
            run.poses.append((x, y, h))
            visits[(x, y, h)] += 1
            if visits[(x, y, h)] > self.max_revisits:
                run.reason = f"loop: pose {(x, y, Heading(h).name.lower())} entered {visits[(x, y, h)]} times"
                break
            if stall_budget is not None:
                d = goal_distance(x, y, gx, gy)
                best, since_best = (d, 0) if d < best - 1e-9 else (best, since_best + 1)
                if since_best >= stall_budget and (x, y) != (gx, gy):
                    run.reason = f"stall: {stall_budget} steps without getting nearer the goal"
                    break
        return run


def check_query(
    grid: Grid, start: Cell, goal: Cell, steps_per_side: int, max_steps: int | None = None
) -> tuple[Cell, Cell, int]:
    """What every closed-loop run starts with (:meth:`LearnedPlanner.plan`, the global-local
    planner): ``start`` and ``goal`` checked to be free cells of ``grid`` (an error names which
    is not), and the step budget, ``max_steps`` if given, else ``steps_per_side`` times
    (width + height)."""
    start = grid.require_free(start, "start")
    goal = grid.require_free(goal, "goal")
    budget = max_steps if max_steps is not None else steps_per_side * (grid.width + grid.height)
    return start, goal, budget


def _bits(mask: int) -> np.ndarray:
    return np.array([(mask >> a) & 1 for a in range(N_ACTIONS)], dtype=bool)


def _bearing_from(info: dict[str, object]) -> float:
    """The bearing to the goal from an environment info dict (pose and goal)."""
    x, y, h = info["pose"]  # type: ignore[misc]
    gx, gy = info["goal"]  # type: ignore[misc]
    return float(bearing(int(x), int(y), int(h), int(gx), int(gy)))

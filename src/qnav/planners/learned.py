"""The learned planners: ``qlearning``, ``ann`` and ``hybrid``, each driving the robot
closed-loop from start to goal behind the SCP shield (the method: docs/method.md), and the
``rule`` planner, the floor they must clear.

Every step the robot senses its state, the planner ranks the actions the SCP allows (so no
planner ever moves into an obstacle), and the best-ranked one is executed:

- ``qlearning``: the Q-table's values over the actions tried in that state;
- ``ann``: the network trained without Q-learning on the SCP's goal-seeking rule (paper Fig. 2);
- ``hybrid``: the Q-table where the state is known, the table-trained network elsewhere
  (paper Fig. 3);
- ``rule``: no learning, the SCP's goal-seeking rule every step (the same drive, shield and
  loop breaker), so exactly ``qlearning`` with an empty Q-table. It reads only a model's
  settings (state encoding, corner rule), the defaults without one.

Where the Q-table knows nothing (it has tried no allowed action in that state) the hybrid asks
its network and ``qlearning`` falls back to the SCP's goal-seeking rule; ``fallbacks`` counts
those steps. ``decisions`` says who decided each step (table, network, rule, or the loop
breaker's escape) and how often the shield refused the policy's first choice
(:class:`~qnav.planners.result.Decisions`). A failed run keeps the cells it drove in ``cells``
(to draw), with an infinite ``length``.

Loops: a pose (cell and heading) visited before means the robot is going round. The planner
then takes its best-ranked action that leads to a pose not yet visited; if every allowed action
leads back, the one leading to the least visited pose. A pose entered more than
``max_revisits`` times ends the run as a failure (reason ``loop``). A run that has not arrived
within its step budget fails with reason ``step budget``. Neither is ever reported as success.
Among moving obstacles (:meth:`LearnedPlanner.run`) a pose counts with the window seen there.

Memory and failing fast (:mod:`qnav.planners.drive`): every planner here, ``rule`` included,
can count how often it came onto each cell (``cell_memory``, off by default: measured in
docs/results.md, it raises success on some maps, lowers it on others and lengthens paths) and,
where it must escape (its first choice leads back to an entered pose), take of the actions
leading to a new pose the one onto the cell it came onto least often.
A run that comes onto no new cell for ``stale_sides`` times (width + height) steps in a row
(default :data:`STALE_SIDES`, at least :data:`MIN_STALE` steps) ends as a failure with reason
``hopeless``: it is going round ground it has covered. Both on a static map only: among moving
obstacles a blocked way may open, and the runs there are the loop breaker's alone, as before.

All of it is one compiled drive (:mod:`qnav.planners.drive`); this module builds its inputs
and turns what it did into results.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.encoders import paper_key
from qnav.learn.model import Model
from qnav.learn.network import Network
from qnav.learn.qlearning import TrainConfig
from qnav.learn.table import QTable
from qnav.learn.transition import Rules, make_rules
from qnav.planners.drive import DriveRun, Memory, Status, fits, new_memory
from qnav.planners.entered import EMPTY
from qnav.planners.ranking import Policy, Source, rank
from qnav.planners.replanning import finish_run, static_optimum
from qnav.planners.result import Decisions, PlanResult
from qnav.planners.slots import (
    BY_NETWORK,
    BY_RULE,
    BY_TABLE,
    ENTERED,
    FALLBACKS,
    LOOPS,
    N_CELLS,
    TURNS,
    VETOES,
)
from qnav.robot.actions import N_ACTIONS, Action
from qnav.robot.headings import N_HEADINGS, Heading
from qnav.robot.map_arrays import MapSet, MapView
from qnav.robot.motion import move_masks
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import bearing, goal_distance, window_masks
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule

#: The planners that read what was learned.
PLANNER_NAMES = ("hybrid", "qlearning", "ann")
#: The planner of no learning, the floor of the others.
RULE = "rule"
#: Every kind a :class:`LearnedPlanner` drives.
KINDS = (*PLANNER_NAMES, RULE)
#: A run with no new cell for this many times (width + height) steps in a row is hopeless ...
STALE_SIDES = 2.0
#: ... and never for fewer steps than this.
MIN_STALE = 32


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
    decisions: Decisions = field(default_factory=Decisions)  # who decided each step
    path: list[Cell] | None = None  # :meth:`cells`, when the drive worked them out already

    @property
    def arrived(self) -> bool:
        return not self.reason

    def cells(self) -> list[Cell]:
        """The cells it drove through, start first, each once per visit (turns add none)."""
        if self.path is not None:
            return list(self.path)
        cells = [self.poses[0][:2]]
        for x, y, _ in self.poses[1:]:
            if (x, y) != cells[-1]:
                cells.append((x, y))
        return cells


class LearnedPlanner:
    """A closed-loop planner driven by a trained :class:`~qnav.learn.model.Model`.

    Args:
        model: the trained model (``rule`` only: ``None`` for the default settings).
        kind: ``"hybrid"``, ``"qlearning"``, ``"ann"`` or ``"rule"``.
        max_revisits: how often a pose may be entered before the run counts as a loop.
        steps_per_side: the step budget is this times (width + height) unless ``plan`` is given one.
        cell_memory: escapes to the least-worn cell (the module docstring; off by default).
        stale_sides: steps without a new cell before a run is hopeless, in (width + height)
            (``None``: never).
    """

    def __init__(
        self,
        model: Model | None,
        kind: str = "hybrid",
        max_revisits: int = 3,
        steps_per_side: int = 4,
        *,
        cell_memory: bool = False,
        stale_sides: float | None = STALE_SIDES,
    ) -> None:
        if kind not in KINDS:
            raise ArgumentError(f"planner {kind!r} is not one of {', '.join(KINDS)}")
        if model is None:
            if kind != RULE:
                raise ArgumentError(f"planner {kind} needs a trained model")
            model = untrained_model()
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
        if stale_sides is not None and not stale_sides > 0:
            raise ArgumentError(f"stale_sides {stale_sides} must be positive (or None: never)")
        self.cell_memory = bool(cell_memory)
        self.stale_sides = stale_sides
        self._views: dict[str, MapView] = {}
        # Reused from plan to plan (the Python around a compiled drive is most of a short plan's
        # time): the rules of the model's config (frozen, so one per config object) and the
        # drive's arrays (a drive's results are copied out before the next one starts).
        self._rules: tuple[object, Rules] | None = None
        self._memory: Memory | None = None
        # Whether the drive arrays' entered-pose table is known to be empty: a caller that
        # leaves it so (global-local's legs forget each leg's poses) spares the next one the
        # fill of the whole table, tens of megabytes on a map of a few hundred cells a side.
        self._table_empty = False
        self._policy: tuple[tuple[object, ...], Policy] | None = None

    # -- what the compiled drive reads -----------------------------------------------------------
    def policy(self) -> Policy:
        """The planner as the compiled drive reads it (the table's arrays as they are now).

        Kept while the arrays it reads are the same objects (a table that grows, or a hybrid
        cycle that refits the network, makes new ones; the table's values change in place,
        which the kept arrays see)."""
        table = self.model.table
        source, net = {
            "qlearning": (Source.TABLE_THEN_RULE, None),
            "hybrid": (Source.TABLE_THEN_NETWORK, self.model.network),
            "ann": (Source.NETWORK, self.model.ann),
            RULE: (Source.RULE, None),
        }[self.name]
        arrays = (table.keys, table.q, table.visits)
        # The objects themselves (held, so no id is reused), compared by identity.
        read = (*arrays, net) + (() if net is None else (net.w1, net.b1, net.w2, net.b2, net.rule))
        kept = self._policy
        same = kept is not None and len(kept[0]) == len(read)
        if kept is not None and same and all(a is b for a, b in zip(kept[0], read, strict=True)):
            return kept[1]
        w1, b1, w2, b2, paper_rule = _weights(net)
        policy = Policy(int(source), *arrays, w1, b1, w2, b2, paper_rule)
        self._policy = (read, policy)
        return policy

    def rules(self) -> Rules:
        """The model's rules; a drive scores nothing, so with gamma 1."""
        cfg = self.model.config
        if self._rules is None or self._rules[0] is not cfg:
            self._rules = (cfg, make_rules(cfg.state, cfg.reward, 1.0))
        return self._rules[1]

    def map_view(self, grid: Grid) -> MapView:
        """``grid`` as the compiled drive reads it, built once per map: its legal moves and
        windows only (a drive needs no regions: those are training's, to draw its starts)."""
        key = grid.digest()
        if key not in self._views:
            corner_cutting = self.model.config.learning.corner_cutting
            moves = move_masks(grid.free, corner_cutting).ravel()
            self._views[key] = MapView(moves, window_masks(grid.free).ravel(), 0, grid.width, grid.height)
        return self._views[key]

    def leg_memory(self, max_steps: int, *, empty: bool = False) -> Memory:
        """The planner's drive arrays, big enough for drives of up to ``max_steps`` steps (for a
        caller that runs its own compiled loop of drives; the next drive reuses them). With
        ``empty`` their entered-pose table is empty (filled only if it may not be); the caller
        says with :meth:`table_left_empty` when it has left it so again."""
        hidden = self.policy().w1.shape[0]
        if self._memory is None or not fits(self._memory, max_steps, hidden):
            self._memory, self._table_empty = new_memory(max_steps, hidden), False  # contents unset
        if empty and not self._table_empty:
            self._memory.seen[:] = EMPTY
            self._memory.counts[:] = 0
        self._table_empty = False  # until its caller says otherwise
        return self._memory

    def table_left_empty(self) -> None:
        """The caller of :meth:`leg_memory` has left the entered-pose table empty."""
        self._table_empty = True

    def _run(
        self,
        view: MapView,
        pose: tuple[int, int, int],
        goal: Cell,
        max_steps: int,
        stall_budget: int | None = None,
        *,
        still: bool = True,
        shortest: bool = False,
    ) -> DriveRun:
        """A drive on ``view``; ``still``: a static world, where the cell memory and the hopeless
        window apply (among moving obstacles ground is worn or left unvisited as much because of
        where the obstacles were, and a blocked way may open: neither applies); ``shortest``:
        forward only on octile-shortest steps (:class:`~qnav.planners.drive.Limits`)."""
        run = DriveRun(
            self.policy(),
            self.rules(),
            view,
            pose,
            goal,
            max_steps,
            stall_budget,
            self.max_revisits,
            self._memory,
            stale_steps=self.stale_steps(view.width, view.height) if still else None,
            cell_memory=self.cell_memory and still,
            shortest=shortest,
        )
        self._memory, self._table_empty = run.memory, False
        return run

    def stale_steps(self, width: int, height: int) -> int | None:
        """Steps without a new cell before a run on a ``width`` x ``height`` map is hopeless."""
        if self.stale_sides is None:
            return None
        return max(MIN_STALE, math.ceil(self.stale_sides * (width + height)))

    # -- one decision ----------------------------------------------------------------------------
    def act(self, observation: np.ndarray, info: dict[str, object]) -> Action:
        """The action for one step of closed-loop control in ``qnav/GridNav-v0``: ``observation``
        is its 28 values, ``info`` its step info (``state_key``, ``action_mask``, ``pose``,
        ``goal``). The drive's own ranking, without its memory of entered poses."""
        mask_arr = np.asarray(info["action_mask"], dtype=np.int64)
        mask = int(sum(int(m) << a for a, m in enumerate(mask_arr)))
        if mask == 0:
            return Action.STOP
        x, y, h = (int(v) for v in info["pose"])  # type: ignore[attr-defined]
        gx, gy = (int(v) for v in info["goal"])  # type: ignore[attr-defined]
        rel = float(bearing(x, y, h, gx, gy))
        obs = np.asarray(observation, dtype=np.int64)
        window = int(sum(int(b) << i for i, b in enumerate(obs[2:26])))  # the observation's window
        state = self.model.config.state
        paper = paper_key(
            window,
            rel,
            goal_distance(x, y, gx, gy),
            np.asarray(state.distance_edges),
            np.asarray(state.angle_edges),
        )
        run = self._run(MapView(np.zeros(1, np.uint8), np.zeros(1, np.uint32), 0, 1, 1), (0, 0, 0), (0, 0), 1)
        key = np.int64(int(info["state_key"]))  # type: ignore[call-overload]
        n, _, _ = rank(self.policy(), key, paper, rel, np.int64(mask), run.memory)
        return Action(int(run.memory.order[0])) if n else Action.STOP

    # -- a whole run -----------------------------------------------------------------------------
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
            path=run.cells(),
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
            decisions=run.decisions,
        ).on_map(grid)

    def drive(
        self,
        grid: Grid,
        pose: tuple[int, int, int],
        goal: Cell,
        max_steps: int,
        stall_budget: int | None = None,
        *,
        shortest: bool = False,
    ) -> Drive:
        """Drive closed-loop from ``pose`` (x, y, heading) toward ``goal`` (both on free cells)
        for at most ``max_steps`` actions: the stepping primitive of :meth:`plan` and of the
        global-local planner, which drives to one waypoint after another (with ``shortest``:
        forward only on octile-shortest steps toward it, global-local's ``shortest`` setting).

        The run ends on arrival, on a loop (see the module docstring), on the step budget, or,
        with ``stall_budget``, when ``stall_budget`` steps in a row brought the robot no nearer
        (Euclidean) to ``goal`` than it had been (reason ``stall``).
        """
        view = self.map_view(grid)
        run = self._run(view, pose, goal, max_steps, stall_budget, shortest=shortest)
        status = run.step()
        if status == Status.COLLISION:  # the shield's promise; a failure here is a bug in qnav
            x, y, h = run.pose
            raise RuntimeError(f"the SCP shield let a collision through at {(x, y, h)}")
        return _drive_of(run, _reason(run, status, max_steps, stall_budget))

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> PlanResult:
        """Drive on ``schedule`` among its moving obstacles, one action per time step (budget:
        ``max_steps``, else the planner's ``steps_per_side`` budget); the reference
        ``astar_length`` defaults to the static A* under the model's corner rule. The obstacles
        take their step after each of the robot's (:meth:`~qnav.robot.moving_map_arrays.LiveMaps.advance`)."""
        t0 = time.perf_counter()
        grid = schedule.grid
        cc = self.model.config.learning.corner_cutting
        live = LiveMaps(MapSet.build([grid], cc), schedule, cc)
        budget = max_steps if max_steps is not None else self.steps_per_side * (grid.width + grid.height)
        (x, y), goal, h = schedule.start, schedule.goal, int(heading) % N_HEADINGS
        ref = static_optimum(schedule, cc) if astar_length is None else astar_length
        run = self._run(live.view, (x, y, h), goal, budget, still=False)
        while run.step(1) == Status.RUNNING:
            x, y, _ = run.pose
            live.advance((x, y))
        drive = _drive_of(run, _reason(run, run.status, budget, None))
        res = PlanResult(
            self.name,
            False,
            drive.cells(),
            drive.length,
            poses=drive.poses,
            steps=len(drive.actions),
            turns=drive.turns,
            collisions=int(run.status == Status.COLLISION),
            fallbacks=drive.fallbacks,
            loops=drive.loops,
            moving=True,
            decisions=drive.decisions,
        )
        return finish_run(res, ref, drive.reason, t0).on_map(grid)


def untrained_model(corner_cutting: bool = False) -> Model:
    """A model of the default settings (but the corner rule) and an empty Q-table: what ``rule``
    reads without a trained one."""
    config = TrainConfig()
    learning = dataclasses.replace(config.learning, corner_cutting=corner_cutting)
    return Model(QTable(), dataclasses.replace(config, learning=learning))


#: A one-cell world, for the memory of a single decision (:meth:`LearnedPlanner.act`).
_NOWHERE = MapView(np.zeros(1, np.uint8), np.zeros(1, np.uint32), 0, 1, 1)


def _weights(net: Network | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """A network's weights as the compiled drive reads them (zeros, never read, for none)."""
    if net is None:
        return np.zeros((1, 28)), np.zeros(1), np.zeros((N_ACTIONS, 1)), np.zeros(N_ACTIONS), True
    as_f8 = np.ascontiguousarray
    return (
        as_f8(net.w1, dtype=np.float64),
        as_f8(net.b1, dtype=np.float64),
        as_f8(net.w2, dtype=np.float64),
        as_f8(net.b2, dtype=np.float64),
        net.rule == "paper",
    )


def _reason(run: DriveRun, status: Status, max_steps: int, stall_budget: int | None) -> str:
    """Why a drive stopped short of its goal (``""``: it arrived)."""
    x, y, h = run.pose
    where = (x, y, Heading(h).name.lower())
    return {
        Status.ARRIVED: "",
        Status.STEP_BUDGET: f"step budget: {max_steps} steps without reaching the goal",
        Status.LOOP: f"loop: pose {where} entered {run.count(ENTERED)} times",
        Status.STALL: f"stall: {stall_budget} steps without getting nearer the goal",
        Status.COLLISION: f"collision: forward from {where}",
        Status.HOPELESS: (
            f"hopeless: {run.limits.stale_steps} steps without a new cell "
            f"({run.count(N_CELLS)} cells covered)"
        ),
    }[status]


def _drive_of(run: DriveRun, reason: str) -> Drive:
    return Drive(
        poses=run.poses(),
        actions=run.actions(),
        length=run.length,
        turns=run.count(TURNS),
        fallbacks=run.count(FALLBACKS),
        loops=run.count(LOOPS),
        reason=reason,
        path=run.cells(),
        decisions=Decisions(
            table=run.count(BY_TABLE),
            network=run.count(BY_NETWORK),
            rule=run.count(BY_RULE),
            escape=run.count(LOOPS),
            vetoes=run.count(VETOES),
        ),
    )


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

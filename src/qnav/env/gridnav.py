"""``qnav/GridNav-v0``: the paper's navigation task as a Gymnasium environment.

The rules are the compiled ones of :mod:`qnav.learn.transition` (on :mod:`qnav.robot.kinematics`),
the same the training loop runs, so an agent trained here and the built-in learner see one problem.
The class docstring of :class:`GridNavEnv` has the tables (action, observation, reward, starting
state, episode end, information, arguments) in the layout of Gymnasium's toy-text environments.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from qnav.env.kernels import sense_pose, step_pose
from qnav.env.render import MAX_FRAME_PIXELS as MAX_FRAME_PIXELS
from qnav.env.render import MAX_SCALED_PIXELS as MAX_SCALED_PIXELS
from qnav.env.render import HumanView, draw_frame
from qnav.errors import ArgumentError, InvalidPose
from qnav.learn.encoders import N_FEATURES, Encoder
from qnav.learn.qlearning import TrainConfig
from qnav.robot.actions import N_ACTIONS
from qnav.robot.headings import N_HEADINGS
from qnav.robot.knowledge import Knowledge, check_known, check_radius
from qnav.robot.map_arrays import MapSet
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid, as_cell
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSchedule

HEADING_ARROWS = "→↗↑↖←↙↓↘"
#: The keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("map", "start", "goal", "heading", "obstacles")
#: Bounds of the constructor's ``scale`` (pixels per cell) and ``max_episode_steps``.
MAX_SCALE = 64
MAX_EPISODE_STEPS = 1_000_000_000


class GridNavEnv(gym.Env[np.ndarray, np.int64]):
    """Move a robot on a grid map to a goal, sensing only the paper's local state.

    ## Description
    A robot on one cell of a grid map, facing one of 8 headings (0 east, 2 north, counter-clockwise),
    moves to a goal cell. It sees only a 5x5 window around itself and where the goal lies, so one
    policy can serve any map. The paper's SCP ("supplied control policy", a shield) says at every
    step which actions cannot collide: it is the action mask.

    ## Action Space
    ``Discrete(7)``, the :class:`qnav.robot.Action` values:

    ===  =========  ====================================================================
    a    name       effect
    ===  =========  ====================================================================
    0    forward    one cell along the heading (a diagonal moves sqrt(2) cells)
    1    left45     turn 45 degrees counter-clockwise in place
    2    right45    turn 45 degrees clockwise in place
    3    left90     turn 90 degrees counter-clockwise in place
    4    right90    turn 90 degrees clockwise in place
    5    reverse    turn 180 degrees in place
    6    stop       stay; off the goal it waits and costs what a turn costs
    ===  =========  ====================================================================

    ## Action Mask
    ``info["action_mask"]`` and ``env.action_masks()`` are the same array, ``bool`` of shape
    ``(7,)``, ``True`` where the SCP allows the action (the dtype sb3-contrib's MaskablePPO turns
    masks into). ``action_masks`` is the name MaskablePPO looks for: it finds it through
    ``gym.make``'s wrappers by ``get_wrapper_attr``, so no wrapper of ours is needed. Gymnasium 1.x
    wrappers forward no other attributes: call ``env.unwrapped.action_masks()`` or
    ``env.get_wrapper_attr("action_masks")()`` on a made environment.

    ## Observation Space
    The paper's 28 values (:mod:`qnav.learn.state`), ``MultiDiscrete([2]*26 + [6, 6])``, ``int64``
    (``[8, 8]`` for the last two under the ``ego`` and ``ego-near`` encoders, whose keys spend
    all 3 bits of each: the general preset's signed bearing has 8 levels):

    =====  ==================================================================  ==============
    index  meaning                                                             values
    =====  ==================================================================  ==============
    0-1    turn needed to face the goal (bearing rounded to 0, +90, -90, 180)  (1,1) none,
                                                                               (0,1) right 90,
                                                                               (1,0) left 90,
                                                                               (0,0) 180
    2-25   the 24 cells of the 5x5 window, row by row from the top, centre     1 free,
           left out, in the map's orientation                                  0 blocked
    26     distance to the goal, quantised (edges 1.5, 3, 6, 12, 24 cells)     0 near .. 5
    27     size of the bearing to the goal relative to the heading             0 ahead .. 5
    =====  ==================================================================  ==============

    ## Rewards
    :mod:`qnav.learn.reward` with the configured weights (``config.reward``); by default per step:

    ==========================================  ===================================
    term                                        default
    ==========================================  ===================================
    shaping ``phi(s') - phi(s)`` (gamma 1)      ``phi = -d - 0.5|bearing|/180
                                                - 0.25 blocked/8``, 0 at the end
    distance moved                              -1 per cell (-sqrt(2) a diagonal)
    a turn (or stop off the goal)               -0.25
    reaching the goal                           +10
    a collision                                 -1000 (the SCP's mask avoids all)
    ==========================================  ===================================

    The shaping is exact for gamma = 1 (the learner's); an agent discounting at 0.99 sees a nearly
    neutral shaping.

    ## Starting State
    ``reset(seed=...)`` draws a start and a goal joined by free cells of the map from the
    environment's seeded generator, and a heading; ``options`` fixes any of them (below).

    ## Episode End
    - Termination: the robot reaches the goal (``info["success"]``) or collides
      (``info["collision"]``; only an action the mask forbids can).
    - Truncation: after ``max_episode_steps`` steps (default the learner's budget for the map,
      ``4 * (width + height)``).

    ## Information
    ``action_mask`` (above), ``state_key`` (the learner's integer key of the state), ``pose``
    ``(x, y, heading)``, ``goal``, ``distance`` (cells), ``success``, ``collision``; with
    ``known="sensed"`` also ``seen``, the share of the map's free cells the robot's window has
    covered since the reset (:meth:`~qnav.robot.knowledge.Knowledge.seen_share`).

    ## Arguments
    ``gym.make("qnav/GridNav-v0", map=..., config=..., max_episode_steps=..., render_mode=...,
    scale=..., obstacles=...)``:

    - ``map``: a :class:`~qnav.world.Grid`, a path or ``builtin:NAME`` (default
      ``builtin:paper-20x20``, or the obstacle schedule's map).
    - ``config``: a :class:`~qnav.learn.qlearning.TrainConfig` (state, reward and learning rules).
    - ``render_mode``: ``rgb_array`` (an RGB frame), ``ansi`` (text) or ``human`` (a matplotlib
      figure updated every step; under a non-interactive backend such as Agg it is drawn silently).
    - ``scale``: pixels per cell of a frame, an integer in ``1..MAX_SCALE``, kept while the long
      side stays within 4096 pixels; by default (``None``) up to 12, lowered so the long side
      stays within 1024 pixels. A map longer than the limit shows every ``k``-th cell.
    - ``obstacles``: an :class:`~qnav.world.obstacle_schedule.ObstacleSchedule` of moving obstacles.
    - ``known``: ``"full"`` (default) or ``"sensed"``: the robot starts knowing nothing of the map
      and learns it through a window of ``sense_radius`` cells (default 2: the paper's 5x5) as it
      drives. The observation is the same either way (the 5x5 window is all the policy ever
      sees); ``sensed`` adds ``info["seen"]`` and :attr:`GridNavEnv.known_map`, what has been
      sensed (``int8``: -1 unseen, 0 blocked, 1 free), for an agent that plans on it.

    ``reset(seed=..., options={"map": MAP, "start": (x, y), "goal": (x, y), "heading": h,
    "obstacles": SCHEDULE})``: a new map; with neither start nor goal given a joined pair is drawn
    (one given alone is kept and the other drawn from the cells joined to it); a cell is two
    integers (numpy ints too; floats, bools and strings are refused), a heading an integer taken
    modulo 8. A refused reset (:class:`~qnav.errors.ArgumentError` or
    :class:`~qnav.errors.InvalidPose`, naming the option) leaves the environment as it was.

    Moving obstacles: given without ``"map"``, the environment moves to the schedule's map; with
    ``"map"`` (or ``map=``) that map must be the schedule's. Every reset restarts the schedule at
    ``t = 0`` from its start and goal (a different start or goal is refused); after every step the
    obstacles move, so the window, the mask and the next collision test see the current ones. A
    ``"map"`` option without ``"obstacles"`` drops the schedule. A step's reward is scored in the
    world the robot acted in.

    Bad arguments (``scale``, ``max_episode_steps`` outside ``1..MAX_EPISODE_STEPS``, unknown
    reset options, an action that is not an integer in ``0..6``: a numpy integer or a one-element
    integer array is fine) raise :class:`~qnav.errors.ArgumentError` naming them.
    """

    metadata = {"render_modes": ["rgb_array", "ansi", "human"], "render_fps": 8}

    def __init__(
        self,
        map: Grid | str | None = None,
        config: TrainConfig | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        scale: int | None = None,
        obstacles: ObstacleSchedule | None = None,
        known: str = "full",
        sense_radius: int = WINDOW_RADIUS,
    ) -> None:
        self.known = check_known(known)
        self.sense_radius = check_radius(sense_radius)
        self._knowledge: Knowledge | None = None
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ArgumentError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.config = config or TrainConfig()
        self.render_mode = render_mode
        self.scale = None if scale is None else _bounded_int(scale, "scale", 1, MAX_SCALE)
        self._human: HumanView | None = None
        if max_episode_steps is not None:
            max_episode_steps = _bounded_int(max_episode_steps, "max_episode_steps", 1, MAX_EPISODE_STEPS)
        self._max_steps_arg = max_episode_steps
        levels = 8 if self.config.state.kind in (Encoder.EGO, Encoder.EGO_NEAR) else 6
        self.observation_space = spaces.MultiDiscrete(np.array([2] * 26 + [levels] * 2, dtype=np.int64))
        self.action_space = spaces.Discrete(N_ACTIONS)
        schedule = _check_schedule(obstacles, "obstacles")
        if map is None:
            map = schedule.grid if schedule is not None else "builtin:paper-20x20"
        self._rules = self.config.rules()
        grid, maps = self._load(map)
        live = LiveMaps(maps, schedule, self.config.learning.corner_cutting)  # refuses a foreign schedule
        self._use_map(grid, maps)
        self._schedule = schedule
        self._live = live
        self._view = live.view  # the live arrays, patched in place as obstacles move
        self._pose = (0, 0, 0)
        self._goal: Cell = (0, 0)
        self._steps = 0
        self._trail: list[Cell] = []
        self._phi = 0.0
        self._rel = 0.0
        self._key = np.int64(0)
        self._mask = 0
        self._obs = np.zeros((1, N_FEATURES), dtype=np.int64)

    # -- set-up ------------------------------------------------------------------------------
    def _load(self, spec: Grid | str) -> tuple[Grid, MapSet]:
        """A map (a Grid, a path or ``builtin:NAME``) and its one-map set, touching nothing."""
        grid = spec if isinstance(spec, Grid) else load_map(spec)
        return grid, MapSet.build([grid], self.config.learning.corner_cutting)

    def _use_map(self, grid: Grid, maps: MapSet) -> None:
        self.grid = grid
        self._maps = maps
        self.max_episode_steps = self._max_steps_arg or self.config.learning.step_budget(grid)

    def _random_pair(self, maps: MapSet, width: int) -> tuple[Cell, Cell]:
        m = maps
        i = int(self.np_random.integers(m.free_offset[0], m.free_offset[1]))
        j = i
        while j == i:
            j = int(self.np_random.integers(m.region_start[i], m.region_end[i]))
        w = width
        return (int(m.free[i] % w), int(m.free[i] // w)), (int(m.free[j] % w), int(m.free[j] // w))

    def _partner(self, maps: MapSet, grid: Grid, cell: Cell, label: str) -> Cell:
        """A random free cell joined to ``cell`` (the given start or goal), never ``cell`` itself."""
        m = maps
        w = grid.width
        found = np.flatnonzero(m.free == cell[1] * w + cell[0])
        if found.size == 0:
            raise InvalidPose(f"{label} {cell} is joined to no other free cell of the map {grid.name}")
        i = j = int(found[0])
        while j == i:
            j = int(self.np_random.integers(m.region_start[i], m.region_end[i]))
        return (int(m.free[j] % w), int(m.free[j] // w))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if options is not None and not isinstance(options, dict):
            raise ArgumentError(f"options must be a dict, got {type(options).__name__}")
        unknown = sorted(str(k) for k in (options or {}) if k not in RESET_OPTIONS)
        if unknown:
            raise ArgumentError(
                f"options: unknown key(s) {', '.join(unknown)}; known: {', '.join(RESET_OPTIONS)}"
            )
        super().reset(seed=seed)
        options = dict(options or {})
        # Everything is checked into locals first; the environment changes only once all passed,
        # so a refused reset leaves it as it was.
        grid, maps, schedule = self.grid, self._maps, self._schedule
        if "map" in options:
            grid, maps = self._load(options["map"])
            schedule = None
        if "obstacles" in options:
            schedule = _check_schedule(options["obstacles"], "options['obstacles']")
            if schedule is not None and "map" not in options and schedule.map_digest != grid.digest():
                grid, maps = self._load(schedule.grid)  # the schedule's own map
        live = LiveMaps(maps, schedule, self.config.learning.corner_cutting)  # refuses a foreign schedule
        start = _option_cell(options, "start")
        goal = _option_cell(options, "goal")
        heading = _option_heading(options)
        if schedule is not None:
            for label, given, own in (("start", start, schedule.start), ("goal", goal, schedule.goal)):
                if given is not None and given != own:
                    raise ArgumentError(
                        f"options[{label!r}] {given} differs from the obstacle schedule's {label} {own}"
                    )
            start, goal = schedule.start, schedule.goal
        if start is None and goal is None:
            start, goal = self._random_pair(maps, grid.width)
        elif goal is None:  # the other end is drawn from the given one's region
            start = grid.require_free(start, "start")
            goal = self._partner(maps, grid, start, "start")
        elif start is None:
            goal = grid.require_free(goal, "goal")
            start = self._partner(maps, grid, goal, "goal")
        start = grid.require_free(start, "start")
        goal = grid.require_free(goal, "goal")
        if heading is None:
            heading = int(self.np_random.integers(N_HEADINGS))
        if grid is not self.grid:
            self._use_map(grid, maps)
        self._schedule = schedule
        self._live = live
        self._view = live.view  # the live arrays, patched in place as obstacles move
        self._pose = (start[0], start[1], heading)
        self._goal = goal
        self._steps = 0
        self._trail = [start]
        self._sense()
        if self.known == "sensed":
            self._knowledge = Knowledge.unseen(grid.shape, self.sense_radius)
            self._knowledge.sense(self.free, start)
        if self.render_mode == "human":  # Gymnasium's rule: human frames are drawn by reset and step
            self.render()
        return self._observation(), self._info(False, False)

    @property
    def obstacles(self) -> ObstacleSchedule | None:
        """The moving-obstacle schedule in force, if any."""
        return self._schedule

    @property
    def known_map(self) -> np.ndarray | None:
        """With ``known="sensed"``, what the robot has sensed since the reset (``int8 (H, W)``: -1
        unseen, 0 blocked, 1 free; a copy), else ``None``."""
        return None if self._knowledge is None else self._knowledge.known.copy()

    @property
    def free(self) -> np.ndarray:
        """The map as the robot meets it now (obstacles included), ``bool (H, W)``, read-only."""
        return self._live.free

    # -- dynamics ----------------------------------------------------------------------------
    def _sense(self) -> None:
        x, y, h = self._pose
        self._key, self._rel, self._phi, mask = sense_pose(
            self._view, self._rules, x, y, h, *self._goal, self._obs
        )
        self._mask = int(mask)

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        action = _action(action)
        x, y, h = self._pose
        gx, gy = self._goal
        x2, y2, h2, hit, reached, key2, rel2, phi2, r, mask = step_pose(
            self._view, self._rules, x, y, h, int(action), gx, gy, self._phi, self._obs
        )
        self._pose = (int(x2), int(y2), int(h2))
        self._key, self._rel, self._phi, self._mask = key2, rel2, phi2, int(mask)
        self._steps += 1
        if self._live.world is not None and self._live.advance(self._pose[:2]).size:
            self._sense()  # the obstacles moved: sense the new world
        if (x2, y2) != self._trail[-1]:
            self._trail.append((int(x2), int(y2)))
        if self._knowledge is not None:  # after the obstacles moved: the world as it is now
            self._knowledge.sense(self.free, self._pose[:2])
        terminated = bool(reached or hit)
        truncated = not terminated and self._steps >= self.max_episode_steps
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(r), terminated, truncated, self._info(bool(reached), bool(hit))

    # -- views -------------------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        """The paper's 28 values of the current state (what :func:`sense_pose` or
        :func:`step_pose` wrote, the paper key of the state under any encoder)."""
        return self._obs[0].copy()

    def action_masks(self) -> np.ndarray:
        """The SCP's allowed actions at the current pose, ``bool`` of shape ``(7,)``: the name
        and dtype sb3-contrib's MaskablePPO uses (it finds the method through ``gym.make``'s
        wrappers itself; by hand use ``env.unwrapped.action_masks()``)."""
        bits = self._mask  # sensed with the state, in the world as it is now
        return np.array([(bits >> a) & 1 for a in range(N_ACTIONS)], dtype=bool)

    def action_mask(self) -> np.ndarray:
        """The same as :meth:`action_masks` (``info["action_mask"]``)."""
        return self.action_masks()

    def _info(self, success: bool, collision: bool) -> dict[str, Any]:
        x, y, h = self._pose
        return {
            "action_mask": self.action_masks(),
            "state_key": int(self._key),
            "pose": (x, y, h),
            "goal": self._goal,
            "distance": math.hypot(self._goal[0] - x, self._goal[1] - y),
            "success": success,
            "collision": collision,
            **({} if self._knowledge is None else {"seen": self._knowledge.seen_share(self.grid.free)}),
        }

    def render(self) -> np.ndarray | str | None:  # type: ignore[override]
        if self.render_mode == "ansi":
            return self._render_text()
        if self.render_mode == "rgb_array":
            return self._render_image()
        if self.render_mode == "human":
            if self._human is None:
                self._human = HumanView(f"qnav/GridNav-v0: {self.grid.name}", self.metadata["render_fps"])
            self._human.show(self._render_image())
        return None

    def close(self) -> None:
        if self._human is not None:
            self._human.close()
            self._human = None
        super().close()

    def _render_text(self) -> str:
        chars = np.where(self.grid.free, ".", "#").astype("<U1")
        chars[self.grid.free & ~self._live.free] = "o"
        for cx, cy in self._trail[:-1]:
            chars[cy, cx] = "+"
        chars[self._goal[1], self._goal[0]] = "G"
        x, y, h = self._pose
        chars[y, x] = HEADING_ARROWS[h]
        return "\n".join("".join(row) for row in chars) + "\n"

    def _render_image(self) -> np.ndarray:
        """The frame (:func:`qnav.env.render.draw_frame`): ``scale`` pixels a cell, or by default
        a scale that keeps the long side within :data:`MAX_FRAME_PIXELS`."""
        x, y, _ = self._pose
        return draw_frame(self.grid.free, self._live.free, self._trail, self._goal, (x, y), self.scale)


def _bounded_int(value: object, name: str, low: int, high: int) -> int:
    """``value`` as an int in ``low..high``; a bool, float, string or other value is refused."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ArgumentError(f"{name} {value!r} must be an integer in {low}..{high}")
    if not low <= int(value) <= high:
        raise ArgumentError(f"{name} {value!r} must be in {low}..{high}")
    return int(value)


def _action(action: object) -> int:
    """A step's action as an int in ``0..N_ACTIONS-1``: an integer, a numpy integer or a
    one-element integer array (as vectorised agents pass); a float such as 1.5 is refused."""
    value = action
    if isinstance(value, np.ndarray) and value.size == 1 and np.issubdtype(value.dtype, np.integer):
        value = value.reshape(()).item()
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ArgumentError(f"action {action!r} must be an integer action in 0..{N_ACTIONS - 1}")
    if not 0 <= int(value) < N_ACTIONS:
        raise ArgumentError(f"action {action!r} is not in Discrete({N_ACTIONS})")
    return int(value)


def _check_schedule(obstacles: object, name: str) -> ObstacleSchedule | None:
    if obstacles is not None and not isinstance(obstacles, ObstacleSchedule):
        raise ArgumentError(f"{name} must be an ObstacleSchedule or None, got {type(obstacles).__name__}")
    return obstacles


def _option_cell(options: dict[str, Any], label: str) -> Cell | None:
    """``options[label]`` as a well-formed cell (:func:`~qnav.world.grid.as_cell`), or ``None``."""
    value = options.get(label)
    return None if value is None else as_cell(value, f"options[{label!r}]")


def _option_heading(options: dict[str, Any]) -> int | None:
    """``options["heading"]``: an integer (a :class:`~qnav.robot.Heading` too), taken modulo 8."""
    value = options.get("heading")
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ArgumentError(
            f"options['heading'] {value!r} must be an integer heading 0..7 (0 east, 2 north; a Heading)"
        )
    return int(value) % N_HEADINGS

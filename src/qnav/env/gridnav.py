"""``qnav/GridNav-v0``: the paper's navigation task as a Gymnasium environment.

The rules are the compiled ones of :mod:`qnav.learn.dynamics` (on
:mod:`qnav.robot.kinematics`), the same the training loop runs,
so an agent trained here and the built-in learner see one problem.

- Observation: the paper's 28 values (:mod:`qnav.learn.state`), ``MultiDiscrete([2]*26 + [6, 6])``
  of dtype ``int64``.
- Actions: ``Discrete(7)``, the :class:`qnav.robot.Action` values. ``stop`` off the goal waits and
  costs what a turn costs. The SCP's mask is ``info["action_mask"]`` and ``env.action_masks()``
  (the name sb3-contrib's MaskablePPO uses). The reward's shaping is exact for gamma = 1 (the
  learner's); an agent discounting at 0.99 sees a nearly neutral shaping.
- Reward: :mod:`qnav.learn.reward` with the configured weights.
- ``terminated`` on reaching the goal or on a collision; ``truncated`` after
  ``max_episode_steps`` (default: the learner's step budget for the map).
- ``info``: ``action_mask`` (the SCP's allowed actions, ``int8`` of shape ``(7,)``), ``state_key``
  (the learner's integer key), ``pose`` ``(x, y, heading)``, ``goal``, ``distance``, ``success``,
  ``collision``.
- ``reset(seed=..., options={"map": MAP, "start": (x, y), "goal": (x, y), "heading": h})``: MAP
  is a :class:`~qnav.world.Grid`, a path or ``builtin:NAME``; with neither start nor goal given, a
  joined pair is drawn from the environment's seeded generator (one given alone is kept and the
  other drawn from the cells joined to it), and a missing heading is drawn too. A cell is two
  integers (numpy ints too; floats, bools and strings are refused), a heading an integer taken
  modulo 8. A refused reset (:class:`~qnav.errors.ArgumentError` or
  :class:`~qnav.errors.InvalidPose`, naming the option) leaves the environment as it was.
- Moving obstacles: ``GridNavEnv(obstacles=SCHEDULE)`` (the map defaults to the schedule's) or
  ``reset(options={"obstacles": SCHEDULE})`` (an :class:`~qnav.world.obstacles.ObstacleSchedule`;
  ``None`` removes it) applies the schedule from then on. Given without ``"map"``, the
  environment moves to the schedule's own map; given with ``"map"`` (or with ``map=`` in the
  constructor) that map must be the schedule's. Every reset restarts the schedule at ``t = 0``
  from its start and goal (a different start or goal option is refused), and after every step
  the obstacles move, so the observation's window, ``action_mask`` and the next step's collision
  test see the current obstacles. A ``"map"`` option without ``"obstacles"`` drops the schedule.
  The reward of a step is scored in the world the robot acted in. Without a schedule nothing of
  the above changes.
- Render modes ``rgb_array`` (an ``(H*scale, W*scale, 3)`` image, its long side capped near
  :data:`MAX_FRAME_PIXELS`: the scale is lowered, and a map longer than that is subsampled) and
  ``ansi`` (text).
- Arguments are checked as files are: ``scale`` an integer in ``1..MAX_SCALE``,
  ``max_episode_steps`` ``None`` or an integer in ``1..MAX_EPISODE_STEPS``, reset options only the
  keys of :data:`RESET_OPTIONS`, and a step's action an integer (a numpy integer, or a one-element
  integer array) in ``0..6``; anything else raises :class:`~qnav.errors.ArgumentError` naming it.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from qnav.env.kernels import sense_pose, step_pose
from qnav.errors import ArgumentError, InvalidPose
from qnav.learn.encoders import N_FEATURES
from qnav.learn.qlearning import TrainConfig
from qnav.robot.actions import N_ACTIONS
from qnav.robot.headings import N_HEADINGS
from qnav.robot.live import LiveMaps
from qnav.robot.maps import MapSet
from qnav.world.grid import Cell, Grid, as_cell
from qnav.world.load import load_map
from qnav.world.obstacles import ObstacleSchedule

HEADING_ARROWS = "→↗↑↖←↙↓↘"
#: The keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("map", "start", "goal", "heading", "obstacles")
#: Bounds of the constructor's ``scale`` (pixels per cell) and ``max_episode_steps``.
MAX_SCALE = 64
MAX_EPISODE_STEPS = 1_000_000_000
#: The long side, in pixels, a rendered frame is kept near (at least one pixel per cell up to it).
MAX_FRAME_PIXELS = 1024


class GridNavEnv(gym.Env[np.ndarray, np.int64]):
    """Drive a robot on a grid map to a goal, sensing only the paper's local state."""

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 8}

    def __init__(
        self,
        map: Grid | str | None = None,
        config: TrainConfig | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        scale: int = 12,
        obstacles: ObstacleSchedule | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ArgumentError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.config = config or TrainConfig()
        self.render_mode = render_mode
        self.scale = _bounded_int(scale, "scale", 1, MAX_SCALE)
        if max_episode_steps is not None:
            max_episode_steps = _bounded_int(max_episode_steps, "max_episode_steps", 1, MAX_EPISODE_STEPS)
        self._max_steps_arg = max_episode_steps
        self.observation_space = spaces.MultiDiscrete(np.array([2] * 26 + [6, 6], dtype=np.int64))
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
        return self._observation(), self._info(False, False)

    @property
    def obstacles(self) -> ObstacleSchedule | None:
        """The moving-obstacle schedule in force, if any."""
        return self._schedule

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
        terminated = bool(reached or hit)
        truncated = not terminated and self._steps >= self.max_episode_steps
        return self._observation(), float(r), terminated, truncated, self._info(bool(reached), bool(hit))

    # -- views -------------------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        """The paper's 28 values of the current state (what :func:`sense_pose` or
        :func:`step_pose` wrote, the paper key of the state under any encoder)."""
        return self._obs[0].copy()

    def action_masks(self) -> np.ndarray:
        """The SCP's mask as booleans, under the name sb3-contrib's MaskablePPO looks for."""
        return self.action_mask().astype(bool)

    def action_mask(self) -> np.ndarray:
        """The SCP's allowed actions at the current pose, ``int8`` of shape ``(7,)``."""
        bits = self._mask  # sensed with the state, in the world as it is now
        return np.array([(bits >> a) & 1 for a in range(N_ACTIONS)], dtype=np.int8)

    def _info(self, success: bool, collision: bool) -> dict[str, Any]:
        x, y, h = self._pose
        return {
            "action_mask": self.action_mask(),
            "state_key": int(self._key),
            "pose": (x, y, h),
            "goal": self._goal,
            "distance": math.hypot(self._goal[0] - x, self._goal[1] - y),
            "success": success,
            "collision": collision,
        }

    def render(self) -> np.ndarray | str | None:  # type: ignore[override]
        if self.render_mode == "ansi":
            return self._render_text()
        if self.render_mode == "rgb_array":
            return self._render_image()
        return None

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
        """The frame: ``scale`` pixels a cell, lowered so the long side stays within
        :data:`MAX_FRAME_PIXELS`; a map longer than that shows every ``k``-th cell (the trail,
        goal and robot drawn on top, at their subsampled places)."""
        side = max(self.grid.shape)
        k = -(-side // MAX_FRAME_PIXELS)  # cells per pixel, 1 unless the map is longer than the cap
        scale = max(1, min(self.scale, MAX_FRAME_PIXELS // side)) if k == 1 else 1
        free = self.grid.free[::k, ::k]
        img = np.where(free[..., None], 255, 30).astype(np.uint8).repeat(3, axis=2)
        img[free & ~self._live.free[::k, ::k]] = (240, 150, 40)
        for cx, cy in self._trail:
            img[cy // k, cx // k] = (150, 190, 255)
        img[self._goal[1] // k, self._goal[0] // k] = (40, 200, 60)
        x, y, _ = self._pose
        img[y // k, x // k] = (230, 40, 40)
        return img.repeat(scale, axis=0).repeat(scale, axis=1)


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

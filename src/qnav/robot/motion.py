"""The move rule, in one place for every planner, learner and environment.

``forward`` moves one cell along the heading; orthogonal steps cost 1 and diagonal steps
sqrt(2). A diagonal step is legal only if both orthogonal cells beside it are free (no corner
cutting, the MovingAI rule) unless corner cutting is switched on. Moving into a blocked or
outside cell is a collision: the robot stays where it was. Turns change only the heading; they
cost time (a step) but no distance, and are counted separately.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from qnav.robot.actions import ACTION_ROTATION, Action
from qnav.robot.headings import DIAGONAL_COST, HEADING_DX, HEADING_DY, N_HEADINGS, STEP_LENGTH, Heading
from qnav.world.grid import Cell, Grid

__all__ = ["DIAGONAL_COST"]


@numba.njit(cache=True, nogil=True)
def cell_free(free: np.ndarray, x: int, y: int) -> bool:
    """True if ``(x, y)`` is inside ``free`` (shape ``(H, W)``) and free."""
    return 0 <= y < free.shape[0] and 0 <= x < free.shape[1] and free[y, x]


@numba.njit(cache=True, nogil=True)
def can_advance(free: np.ndarray, x: int, y: int, heading: int, corner_cutting: bool) -> bool:
    """True if a robot on ``(x, y)`` facing ``heading`` may move forward one cell.

    The cell ahead must be free; for a diagonal heading without corner cutting, both orthogonal
    cells beside the step must be free too.
    """
    dx = HEADING_DX[heading]
    dy = HEADING_DY[heading]
    if not cell_free(free, x + dx, y + dy):
        return False
    if dx != 0 and dy != 0 and not corner_cutting:
        return cell_free(free, x + dx, y) and cell_free(free, x, y + dy)
    return True


@numba.njit(cache=True, nogil=True)
def move_masks(free: np.ndarray, corner_cutting: bool) -> np.ndarray:
    """Per cell, bit ``h`` set when a robot there facing heading ``h`` may move forward.

    Shape ``(H, W)``, ``uint8``; 0 on blocked cells. :func:`can_advance` on every cell, computed
    once per map so the training loop tests one bit.
    """
    height, width = free.shape
    # A blocked border round the map: the neighbours are read without tests for the map's edge
    # (the same rule as can_advance, whose cells outside the map are blocked).
    pad = np.zeros((height + 2, width + 2), dtype=np.bool_)
    pad[1:-1, 1:-1] = free
    out = np.zeros(free.shape, dtype=np.uint8)
    for y in range(height):
        for x in range(width):
            if not free[y, x]:
                continue
            m = 0
            for h in range(N_HEADINGS):
                dx, dy = HEADING_DX[h], HEADING_DY[h]
                if not pad[y + 1 + dy, x + 1 + dx]:
                    continue
                sides_free = pad[y + 1, x + 1 + dx] and pad[y + 1 + dy, x + 1]
                if dx != 0 and dy != 0 and not corner_cutting and not sides_free:
                    continue
                m |= 1 << h
            out[y, x] = m
    return out


@numba.njit(cache=True, nogil=True)
def step_raw(
    free: np.ndarray, x: int, y: int, heading: int, action: int, corner_cutting: bool
) -> tuple[int, int, int, float, bool]:
    """Apply ``action``; returns ``(x, y, heading, distance, collided)``.

    A collision leaves the pose unchanged. ``stop`` changes nothing.
    """
    if action == 0:  # forward
        if not can_advance(free, x, y, heading, corner_cutting):
            return x, y, heading, 0.0, True
        return x + HEADING_DX[heading], y + HEADING_DY[heading], heading, STEP_LENGTH[heading], False
    new_heading = (heading + ACTION_ROTATION[action]) % N_HEADINGS
    return x, y, new_heading, 0.0, False


@dataclass(frozen=True)
class Pose:
    """Where the robot stands and which way it faces."""

    x: int
    y: int
    heading: Heading = Heading.EAST

    @property
    def cell(self) -> Cell:
        """The cell ``(x, y)``."""
        return (self.x, self.y)


@dataclass(frozen=True)
class StepOutcome:
    """The result of one action: the new pose, distance travelled and whether it collided."""

    pose: Pose
    distance: float
    collided: bool


def step(grid: Grid, pose: Pose, action: Action, corner_cutting: bool = False) -> StepOutcome:
    """Apply ``action`` to ``pose`` on ``grid`` under the move rule."""
    x, y, h, dist, hit = step_raw(grid.free, pose.x, pose.y, int(pose.heading), int(action), corner_cutting)
    return StepOutcome(Pose(int(x), int(y), Heading(int(h))), float(dist), bool(hit))


@dataclass
class Motion:
    """Running tally of a run: distance, steps, turns and total rotation."""

    length: float = 0.0
    steps: int = 0
    turns: int = 0
    rotation_degrees: int = 0
    collisions: int = 0

    def record(self, action: Action, outcome: StepOutcome) -> None:
        """Count one executed action and its outcome."""
        self.steps += 1
        self.length += outcome.distance
        if action.is_turn:
            self.turns += 1
            self.rotation_degrees += abs(action.rotation) * 45
        if outcome.collided:
            self.collisions += 1


def turn_actions(from_heading: int, to_heading: int) -> int:
    """Fewest turn actions from one heading to another: 45 or 90 degrees, or reverse, take one
    action each; 135 degrees takes two."""
    d = (int(to_heading) - int(from_heading)) % N_HEADINGS
    return (0, 1, 1, 2, 1, 2, 1, 1)[d]


def path_turns(cells: Sequence[Cell], heading: int) -> int:
    """Turn actions a robot starting with ``heading`` needs to follow the cell path ``cells``."""
    from qnav.robot.headings import heading_towards

    turns, h = 0, int(heading)
    for (x0, y0), (x1, y1) in itertools.pairwise(cells):
        want = int(heading_towards(x1 - x0, y1 - y0))
        turns += turn_actions(h, want)
        h = want
    return turns


def path_length(cells: Sequence[Cell]) -> float:
    """Length of a path of adjacent cells: 1 per orthogonal step, sqrt(2) per diagonal step."""
    if len(cells) < 2:
        return 0.0
    arr = np.asarray(cells, dtype=np.int64)
    d = np.abs(np.diff(arr, axis=0))
    diagonal = int(np.count_nonzero((d[:, 0] == 1) & (d[:, 1] == 1)))
    orthogonal = len(d) - diagonal
    return orthogonal + diagonal * DIAGONAL_COST


def validate_path(
    grid: Grid,
    cells: Sequence[Cell],
    corner_cutting: bool = False,
    four_connected: bool = False,
) -> str | None:
    """Check that ``cells`` is a legal path on ``grid``; ``None`` if so, else why not."""
    if len(cells) == 0:
        return "path is empty"
    for i, cell in enumerate(cells):
        if not grid.is_free(cell):
            return f"cell {i} {tuple(cell)} is blocked or outside the map"
    for i in range(1, len(cells)):
        (x0, y0), (x1, y1) = cells[i - 1], cells[i]
        dx, dy = x1 - x0, y1 - y0
        if max(abs(dx), abs(dy)) != 1:
            return f"step {i} from {(x0, y0)} to {(x1, y1)} is not to a neighbouring cell"
        if dx != 0 and dy != 0:
            if four_connected:
                return f"step {i} from {(x0, y0)} to {(x1, y1)} is diagonal in a 4-connected path"
            if not corner_cutting and not (grid.is_free((x0 + dx, y0)) and grid.is_free((x0, y0 + dy))):
                return f"step {i} from {(x0, y0)} to {(x1, y1)} cuts a corner"
    return None

"""Frames of :class:`~qnav.env.gridnav.GridNavEnv`: an RGB image of the map, the trail, the goal
and the robot, and a matplotlib window that shows them one step after another.

matplotlib is imported only when a ``human`` window is first drawn, and its backend is never
chosen here: under a non-interactive backend (Agg) the window is a figure drawn silently.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from qnav.world.grid import Cell

#: The long side, in pixels, a frame drawn at the default scale stays within.
MAX_FRAME_PIXELS = 1024
#: Pixels per cell at the default scale when the map is small enough to allow them.
DEFAULT_SCALE = 12
#: The long side an asked ``scale`` may reach (a 48 MB frame): beyond it the scale is lowered, so
#: a large scale on a large map cannot ask for gigabytes.
MAX_SCALED_PIXELS = 4096

FREE = (255, 255, 255)
BLOCKED = (30, 30, 30)
OBSTACLE = (240, 150, 40)  # a free cell a moving obstacle holds now
TRAIL = (150, 190, 255)
GOAL = (40, 200, 60)
ROBOT = (230, 40, 40)


def fit_scale(shape: tuple[int, int], scale: int, limit: int) -> tuple[int, int]:
    """``(pixels per cell, cells per pixel)`` for a map of ``shape`` (rows, columns): ``scale``
    pixels a cell, lowered so the long side stays within ``limit`` pixels; a map longer than
    ``limit`` cells shows every ``k``-th cell."""
    side = max(shape)
    if side > limit:
        return 1, -(-side // limit)
    return max(1, min(scale, limit // side)), 1


def default_scale(shape: tuple[int, int]) -> tuple[int, int]:
    """The default: up to :data:`DEFAULT_SCALE` pixels a cell within :data:`MAX_FRAME_PIXELS`."""
    return fit_scale(shape, DEFAULT_SCALE, MAX_FRAME_PIXELS)


def draw_frame(
    free: np.ndarray,
    live: np.ndarray,
    trail: Sequence[Cell],
    goal: Cell,
    robot: Cell,
    scale: int | None,
) -> np.ndarray:
    """The frame, ``uint8 (rows*s, cols*s, 3)``: ``free`` is the map (``bool (H, W)``), ``live``
    the map with the moving obstacles in it now; ``scale`` pixels a cell (within
    :data:`MAX_SCALED_PIXELS`), or ``None`` for :func:`default_scale` (on a subsampled map the
    trail, goal and robot are drawn at their subsampled places)."""
    s, k = default_scale(free.shape) if scale is None else fit_scale(free.shape, scale, MAX_SCALED_PIXELS)
    sub = free[::k, ::k]
    img = np.where(sub[..., None], np.uint8(FREE[0]), np.uint8(BLOCKED[0])).repeat(3, axis=2)
    img[sub & ~live[::k, ::k]] = OBSTACLE
    for cx, cy in trail:
        img[cy // k, cx // k] = TRAIL
    img[goal[1] // k, goal[0] // k] = GOAL
    img[robot[1] // k, robot[0] // k] = ROBOT
    return img.repeat(s, axis=0).repeat(s, axis=1)


class HumanView:
    """One matplotlib figure showing the latest frame, updated in place on every :meth:`show`.

    The figure is made on the user's backend without pyplot (no global figure state): an
    interactive backend gets a window through its own figure manager; Agg and the file backends
    get a canvas that is drawn silently."""

    def __init__(self, title: str, fps: int) -> None:
        self.title = title
        self.fps = fps
        self.figure: Any = None
        self._image: Any = None
        self._manager: Any = None

    def _open(self, frame: np.ndarray) -> None:
        import matplotlib
        from matplotlib.backends import backend_registry
        from matplotlib.figure import Figure

        canvas_class = backend_registry.load_backend_module(matplotlib.get_backend()).FigureCanvas
        self.figure = Figure()
        # An interactive canvas names its GUI framework; Agg and the file backends name none.
        if getattr(canvas_class, "required_interactive_framework", None):
            self._manager = canvas_class.new_manager(self.figure, 0)
            self._manager.set_window_title(self.title)
            self._manager.show()
        else:
            canvas_class(self.figure)
        ax = self.figure.add_subplot()
        ax.set_axis_off()
        self._image = ax.imshow(frame, interpolation="nearest")

    def show(self, frame: np.ndarray) -> None:
        if self.figure is None:
            self._open(frame)
        elif self._image.get_array().shape != frame.shape:  # a new map: new extent
            self._image.remove()
            self._image = self.figure.axes[0].imshow(frame, interpolation="nearest")
        else:
            self._image.set_data(frame)
        canvas = self.figure.canvas
        if self._manager is not None:
            canvas.draw_idle()
            canvas.start_event_loop(1.0 / self.fps)  # lets the window repaint, at the env's fps
        else:
            canvas.draw()

    def close(self) -> None:
        if self._manager is not None:
            self._manager.destroy()
        self.figure = self._image = self._manager = None

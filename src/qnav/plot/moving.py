"""An animated GIF of runs among moving obstacles: one panel per robot, side by side, time running.

Every panel replays the schedule's obstacles along its own robot's trajectory (obstacles wait
for the robot, so two robots can meet slightly different layouts), exactly as the run met them:
:class:`~qnav.world.obstacle_schedule.ObstacleWorld` stepped with the robot's cell after each action.
Frames are drawn as pixels (as :func:`qnav.plot.paths.animate_run` does) and written with
Pillow's GIF writer: a few milliseconds a frame, so a suite can make one on every run.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes, check_writable
from qnav.robot.headings import HEADING_DX, HEADING_DY
from qnav.world.obstacle_schedule import ObstacleSchedule

Pose = tuple[int, int, int]

WALL = (30, 30, 30)
FREE = (255, 255, 255)
OBSTACLE = (240, 150, 40)
TRAIL = (150, 190, 255)
ROBOT = (230, 40, 40)
GOAL = (40, 200, 60)
START = (20, 110, 40)
TITLE_PX = 14
#: A panel's long side is kept near this many pixels, and all frames within this many pixels
#: (three bytes each), so a large map's animation stays within a few hundred megabytes.
MAX_PANEL_PIXELS = 1024
MAX_GIF_PIXELS = 150_000_000
GAP_PX = 8


def replay_layouts(
    schedule: ObstacleSchedule, poses: Sequence[Pose], *, collision: bool = False
) -> list[np.ndarray]:
    """The obstacle cells (``bool (H, W)``) at every pose of a run: the layout the robot met
    at time ``t`` for ``poses[t]``.

    A run that ended in a collision (``collision=True``) did not step the world after the crash:
    its last pose gets the layout the robot acted in when it drove into the obstacle (the one
    before), so the crash frame shows what it hit.
    """
    world = schedule.world()
    layouts = [world.occupied.copy()]
    moves = poses[1:-1] if collision and len(poses) > 1 else poses[1:]
    for x, y, _h in moves:
        world.step((int(x), int(y)))
        layouts.append(world.occupied.copy())
    if collision and len(poses) > 1:
        layouts.append(layouts[-1])
    return layouts


def frame_times(lengths: Sequence[int], max_frames: int, pause: int = 8) -> list[int]:
    """The time step each frame shows for runs of ``lengths`` poses: every step, then ``pause``
    frames on the end; when that exceeds ``max_frames``, steps evenly spaced from 0 to the last
    (always included), so the final frames show every run's end and verdict."""
    last = max(lengths) - 1
    if last + 1 + pause <= max_frames:
        return [*range(last + 1), *[last] * pause]
    shown = max(2, max_frames - pause)
    steps = sorted({round(k * last / (shown - 1)) for k in range(shown)})
    return [*steps, *[last] * (max_frames - len(steps))]


def render_frames(
    schedule: ObstacleSchedule,
    runs: Mapping[str, Sequence[Pose]],
    *,
    outcomes: Mapping[str, str] | None = None,
    scale: int | None = None,
    max_frames: int = 400,
) -> list[Image.Image]:
    """The frames of :func:`animate_dynamic` as images: one per time step (evenly spaced steps
    when a run is longer than ``max_frames`` allows, :func:`frame_times`), then a short pause
    on the end, where every panel shows its run's last pose and verdict."""
    if not runs:
        raise ArgumentError("animate_dynamic needs at least one run")
    grid = schedule.grid
    h, w = grid.shape
    if scale is not None and (isinstance(scale, bool) or not isinstance(scale, int) or scale < 1):
        raise ArgumentError(f"scale {scale!r} must be an integer >= 1")
    # A panel's long side stays near MAX_PANEL_PIXELS whatever the scale asked.
    s = max(1, min(scale or max(2, min(12, 320 // max(h, w))), MAX_PANEL_PIXELS // max(h, w)))
    names = list(runs)
    poses = {n: [tuple(int(v) for v in p) for p in runs[n]] for n in names}
    if any(not p for p in poses.values()):
        raise ArgumentError("animate_dynamic: every run needs at least its start pose")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 10:
        raise ArgumentError(f"max_frames {max_frames!r} must be an integer >= 10")
    verdicts = dict(outcomes or {})
    layouts = {n: replay_layouts(schedule, poses[n], collision=verdicts.get(n) == "collision") for n in names}
    canvas_pixels = (len(names) * (w * s + GAP_PX) + 2) * (h * s + 2 * TITLE_PX + 5)
    max_frames = min(max_frames, max(10, MAX_GIF_PIXELS // canvas_pixels))
    times = frame_times([len(p) for p in poses.values()], max_frames)
    base = np.where(grid.free[..., None], np.uint8(FREE), np.uint8(WALL)).astype(np.uint8)
    font = ImageFont.load_default()
    pw, ph = w * s, h * s
    header = TITLE_PX + 2
    width = len(names) * pw + (len(names) - 1) * GAP_PX + 2  # + a frame round every panel
    trails = {n: np.zeros((h, w), dtype=bool) for n in names}
    drawn = dict.fromkeys(names, 0)  # poses already on each trail
    out = []
    title = (
        f"{grid.name}: {len(schedule.obstacles)} moving obstacles (orange), "
        f"acting every {schedule.period} steps"
    )
    for t in times:
        canvas = Image.new("RGB", (width, ph + 2 * header + 1), (255, 255, 255))
        draw = ImageDraw.Draw(canvas)
        draw.text((2, 1), title, fill=(0, 0, 0), font=font)
        for j, name in enumerate(names):
            run = poses[name]
            k = min(t, len(run) - 1)
            x, y, hd = run[k]
            for px, py, _ in run[drawn[name] : k + 1]:  # every pose passed, also between frames
                trails[name][py, px] = True
            drawn[name] = max(drawn[name], k + 1)
            img = base.copy()
            img[trails[name]] = TRAIL
            img[schedule.start[1], schedule.start[0]] = START
            img[schedule.goal[1], schedule.goal[0]] = GOAL
            img[layouts[name][k]] = OBSTACLE
            img[y, x] = ROBOT
            big = img.repeat(s, axis=0).repeat(s, axis=1)
            cx, cy = x * s + s // 2, y * s + s // 2
            for i in range(max(2, s // 2 + 1)):  # a heading tick toward the cell it faces
                px, py = cx + HEADING_DX[hd] * i, cy + HEADING_DY[hd] * i
                if 0 <= py < ph and 0 <= px < pw:
                    big[py, px] = (0, 0, 0)
            left = 1 + j * (pw + GAP_PX)
            draw.rectangle([left - 1, 2 * header - 1, left + pw, 2 * header + ph], outline=(150, 150, 150))
            canvas.paste(Image.fromarray(big), (left, 2 * header))
            ended = t >= len(run) - 1
            verdict = verdicts.get(name, "ended") if ended else "driving"
            draw.text((left + 2, header + 1), f"{name}  t={k}  {verdict}", fill=(0, 0, 0), font=font)
            if ended and verdict == "collision":  # a cross on the cell it drove into
                bx, by = left + (x + HEADING_DX[hd]) * s, 2 * header + (y + HEADING_DY[hd]) * s
                lw = max(1, s // 4)
                draw.line([(bx, by), (bx + s, by + s)], fill=(200, 0, 0), width=lw)
                draw.line([(bx, by + s), (bx + s, by)], fill=(200, 0, 0), width=lw)
        out.append(canvas)
    return out


def animate_dynamic(
    schedule: ObstacleSchedule,
    runs: Mapping[str, Sequence[Pose]],
    path: str | os.PathLike[str],
    *,
    outcomes: Mapping[str, str] | None = None,
    scale: int | None = None,
    frame_ms: int = 140,
    max_frames: int = 400,
    force: bool = False,
) -> Path:
    """Write a GIF of ``runs`` (planner name -> its poses, one per time step, start first) on
    ``schedule``, one panel per run: walls dark, obstacles orange, the robot red with a tick
    toward its heading, its trail blue, the start dark green and the goal green; ``scale``
    pixels a cell (default: about 320 pixels a panel). ``outcomes`` (name -> text such as
    ``"arrived"`` or ``"collision"``) shows in a panel's title once its run has ended, a
    collision also as a red cross on the cell run into (drawn over the layout the robot ran
    into); a run that ends early stays on its last frame. At most ``max_frames`` frames: a
    longer run is shown at evenly spaced steps, so the last frames always show how every run
    ended. Written atomically; refuses to overwrite unless ``force``."""
    check_writable(path, force)
    frames = render_frames(schedule, runs, outcomes=outcomes, scale=scale, max_frames=max_frames)
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0)
    return atomic_write_bytes(path, buf.getvalue(), force=force)

"""``qnav bench train``: environment-plus-learning steps per second, against MiniGrid.

Measured in one run, on one core:

- qnav's compiled training loop (SCP exploration, state encoding, reward, Q update) on a small
  built-in map and on a 512x512 one, with convergence switched off so every run does the same
  amount of work;
- qnav's own Gymnasium environment ``qnav/GridNav-v0`` stepped from Python with random actions;
- MiniGrid's ``MiniGrid-Empty-16x16-v0`` stepped with random actions (the peer, if installed).

Peak memory is the largest traced numpy/Python allocation during each measurement
(``tracemalloc``) and, for the whole process, the resident-set high-water mark.
"""

from __future__ import annotations

import dataclasses
import resource
import sys
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.world.load import load_map


@dataclass
class StepRate:
    """One measured stepping loop."""

    name: str
    steps: int
    seconds: float
    peak_mb: float
    note: str = ""

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else float("nan")


def timed_then_traced(fn: Callable[[], tuple[int, float]]) -> tuple[int, float, float]:
    """Time ``fn`` untraced (tracing slows Python code severalfold), then run it again under
    ``tracemalloc`` for its peak allocation in MiB."""
    steps, seconds = fn()
    return steps, seconds, traced_peak_mb(fn)


def traced_peak_mb(fn: Callable[[], object]) -> float:
    """The peak traced allocation of one call of ``fn``, MiB."""
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


@dataclass
class Loop:
    """A stepping loop ready to be timed: ``run()`` returns ``(steps, seconds)``."""

    name: str
    note: str
    run: Callable[[], tuple[int, float]]
    close: Callable[[], None] | None = None


def training_loop(map_spec: str, target_steps: int, seed: int = 0) -> Loop:
    """The compiled training loop on ``map_spec`` for about ``target_steps`` steps."""
    grid = load_map(map_spec)
    learning = QLearningConfig(start_goal="random", patience=1 << 30, episodes=1 << 30)
    # Calibrate the episode count on a short run so each map does about target_steps steps;
    # the run also compiles (or loads) everything the timed runs call.
    probe = train(grid, TrainConfig(learning=dataclasses.replace(learning, episodes=2000)), seed=seed)
    # Episodes shorten as the policy improves: calibrate on the probe's later half.
    per_episode = max(1.0, float(probe.stats["steps"][probe.episodes // 2 :].mean()))
    config = TrainConfig(
        learning=dataclasses.replace(learning, episodes=max(4, int(target_steps / per_episode)))
    )

    def run() -> tuple[int, float]:
        result = train(grid, config, seed=seed)
        return result.steps, result.seconds

    return Loop(
        f"qnav train {grid.name} ({grid.width}x{grid.height})",
        "compiled loop, SCP exploration, random start/goal",
        run,
    )


def _random_steps(env, steps: int, seed: int) -> tuple[int, float]:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    actions = rng.integers(env.action_space.n, size=steps)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(int(a))
        if terminated or truncated:
            env.reset()
    return steps, time.perf_counter() - t0


def gridnav_loop(steps: int, seed: int = 0) -> Loop:
    """qnav's Gymnasium environment under random actions."""
    import gymnasium as gym

    import qnav.env  # noqa: F401 (registers the environment)

    env = gym.make("qnav/GridNav-v0", map="builtin:paper-20x20")
    _random_steps(env, 200, seed)  # warm up
    return Loop(
        "qnav/GridNav-v0 (Python env)",
        "random actions, paper-20x20",
        lambda: _random_steps(env, steps, seed),
        env.close,
    )


def minigrid_loop(steps: int, seed: int = 0) -> Loop | None:
    """MiniGrid-Empty-16x16-v0 under random actions, or ``None`` if minigrid is not installed."""
    try:
        import gymnasium as gym
        import minigrid  # noqa: F401 (registers the MiniGrid environments)
    except ImportError:
        return None
    env = gym.make("MiniGrid-Empty-16x16-v0")
    _random_steps(env, 200, seed)
    return Loop(
        "MiniGrid-Empty-16x16-v0",
        "random actions (the peer)",
        lambda: _random_steps(env, steps, seed),
        env.close,
    )


def process_peak_mb() -> float:
    """The process's resident-set high-water mark in MiB."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 2**10


def bench_train(
    small: str = "builtin:paper-20x20",
    large: str = "builtin:maze512-32-9",
    train_steps: int = 5_000_000,
    env_steps: int = 20_000,
    rounds: int = 3,
    progress: Callable[[str], None] | None = None,
) -> list[StepRate | None]:
    """All measurements, in print order; the MiniGrid entry is ``None`` if it is not installed.

    The loops run in ``rounds`` interleaved rounds and each keeps its fastest: on a shared
    machine a slow spell then hits every loop alike instead of one, and the ratios hold.
    """
    if progress:
        progress("setting up")
    loops = [
        minigrid_loop(env_steps),
        gridnav_loop(env_steps),
        training_loop(small, train_steps),
        training_loop(large, train_steps),
    ]
    best: list[tuple[int, float] | None] = [None] * len(loops)
    for r in range(rounds):
        if progress:
            progress(f"round {r + 1} of {rounds}")
        for i, loop in enumerate(loops):
            if loop is None:
                continue
            steps, seconds = loop.run()
            if best[i] is None or steps / seconds > best[i][0] / best[i][1]:
                best[i] = (steps, seconds)
    out: list[StepRate | None] = []
    for loop, measured in zip(loops, best, strict=True):
        if loop is None or measured is None:
            out.append(None)
            continue
        out.append(StepRate(loop.name, measured[0], measured[1], traced_peak_mb(loop.run), loop.note))
        if loop.close is not None:
            loop.close()
    return out

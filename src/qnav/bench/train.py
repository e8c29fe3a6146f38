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
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return steps, seconds, peak / 2**20


def bench_training(map_spec: str, target_steps: int, seed: int = 0) -> StepRate:
    """The compiled training loop on ``map_spec`` for about ``target_steps`` steps."""
    grid = load_map(map_spec)
    learning = QLearningConfig(start_goal="random", patience=1 << 30, episodes=1 << 30)
    # Calibrate the episode count on a short run so each map does about target_steps steps.
    probe = train(grid, TrainConfig(learning=dataclasses.replace(learning, episodes=200)), seed=seed)
    per_episode = max(1.0, probe.steps / probe.episodes)
    config = TrainConfig(
        learning=dataclasses.replace(learning, episodes=max(4, int(target_steps / per_episode)))
    )

    def run() -> tuple[int, float]:
        result = train(grid, config, seed=seed)
        return result.steps, result.seconds

    steps, seconds, peak = timed_then_traced(run)
    return StepRate(
        f"qnav train {grid.name} ({grid.width}x{grid.height})",
        steps,
        seconds,
        peak,
        "compiled loop, SCP exploration, random start/goal",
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


def bench_gridnav_env(steps: int, seed: int = 0) -> StepRate:
    """qnav's Gymnasium environment under random actions."""
    import gymnasium as gym

    import qnav.env  # noqa: F401 (registers the environment)

    env = gym.make("qnav/GridNav-v0", map="builtin:paper-20x20")
    _random_steps(env, 200, seed)  # warm up
    s, t, peak = timed_then_traced(lambda: _random_steps(env, steps, seed))
    env.close()
    return StepRate("qnav/GridNav-v0 (Python env)", s, t, peak, "random actions, paper-20x20")


def bench_minigrid(steps: int, seed: int = 0) -> StepRate | None:
    """MiniGrid-Empty-16x16-v0 under random actions, or ``None`` if minigrid is not installed."""
    try:
        import gymnasium as gym
        import minigrid  # noqa: F401 (registers the MiniGrid environments)
    except ImportError:
        return None
    env = gym.make("MiniGrid-Empty-16x16-v0")
    _random_steps(env, 200, seed)
    s, t, peak = timed_then_traced(lambda: _random_steps(env, steps, seed))
    env.close()
    return StepRate("MiniGrid-Empty-16x16-v0", s, t, peak, "random actions (the peer)")


def process_peak_mb() -> float:
    """The process's resident-set high-water mark in MiB."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 2**10


def bench_train(
    small: str = "builtin:paper-20x20",
    large: str = "builtin:maze512-32-9",
    train_steps: int = 5_000_000,
    env_steps: int = 20_000,
    progress: Callable[[str], None] | None = None,
) -> list[StepRate | None]:
    """All measurements, in print order; the MiniGrid entry is ``None`` if it is not installed."""
    out: list[StepRate | None] = []
    for label, fn in (
        ("MiniGrid", lambda: bench_minigrid(env_steps)),
        ("GridNav env", lambda: bench_gridnav_env(env_steps)),
        (small, lambda: bench_training(small, train_steps)),
        (large, lambda: bench_training(large, train_steps)),
    ):
        if progress:
            progress(label)
        out.append(fn())
    return out

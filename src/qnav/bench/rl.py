"""``qnav bench rl``: qnav's learner against the deep-RL agents a Gymnasium user would pick.

Every agent learns on the same training maps (random fields, seeds from ``seed`` as ``qnav train
--random-maps`` draws them) and is judged on the same unseen maps (fields of other seeds), pair by
pair against A*:

- ``qnav-hybrid``: :func:`qnav.planners.pipeline.run_pipeline` (Q-learning under the SCP, the
  network, the hybrid cycles) as ``qnav train --random-maps N --hybrid`` runs it, planned with the
  ``hybrid`` planner. Its steps are its own training steps (the Q-learning's, counted exactly,
  plus the cycles' episodes at the Q-learning's mean episode length: the cycles do not count
  their steps).
- ``maskable-ppo`` (sb3-contrib), ``ppo`` and ``dqn`` (Stable-Baselines3), with their default
  hyper-parameters and ``MlpPolicy``, on ``qnav/GridNav-v0`` (the same 28-value observations,
  one environment per training map, so every map is seen as often) for ``steps`` environment
  steps. MaskablePPO sees the SCP's mask while it learns; PPO and DQN do not (they are the plain
  agents). On the unseen maps every agent acts deterministically and within the mask (for PPO
  the likeliest allowed action, for DQN the allowed action of highest Q), so no agent collides
  and the comparison is of where they drive.

torch runs one thread (a shared 2-core machine; more threads only contend). Needs the ``rl``
extra (``pip install 'qnav[rl]'``) for the SB3 agents; ``qnav-hybrid`` runs without it.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.bench.stats import Interval, mean_interval
from qnav.errors import ArgumentError
from qnav.evaluate.compare import Pair, random_pairs
from qnav.planners.registry import SearchPlanner
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid

AGENTS = ("qnav-hybrid", "maskable-ppo", "ppo", "dqn")
SB3_AGENTS = AGENTS[1:]
#: Seeds of the unseen maps start here (training maps use ``seed * 100_003 + i``, as ``qnav train``).
UNSEEN_OFFSET = 50_000
MAX_STEPS = 100_000_000


@dataclass(frozen=True)
class RLBenchConfig:
    """What ``qnav bench rl`` runs: maps, budget, agents and seeds."""

    train_maps: int = 4
    eval_maps: int = 4
    pairs: int = 50  # per unseen map
    size: tuple[int, int] = (32, 32)
    density: float = 0.2
    steps: int = 200_000  # environment steps for each SB3 agent
    seeds: tuple[int, ...] = (0,)
    agents: tuple[str, ...] = AGENTS

    def check(self) -> None:
        unknown = [a for a in self.agents if a not in AGENTS]
        if unknown:
            raise ArgumentError(f"--agents: {', '.join(unknown)} not among {', '.join(AGENTS)}")
        if self.train_maps < 1 or self.eval_maps < 1 or self.pairs < 1:
            raise ArgumentError("--train-maps, --eval-maps and --pairs must be at least 1")
        if not 100 <= self.steps <= MAX_STEPS:
            raise ArgumentError(f"--steps: {self.steps} must be in 100..{MAX_STEPS:,}")
        if not 0 <= self.density < 1:
            raise ArgumentError(f"--density: {self.density} must be in [0, 1)")
        if min(self.size) < 4:
            raise ArgumentError(f"--size: {self.size[0]}x{self.size[1]} must be at least 4x4")
        if not self.seeds or min(self.seeds) < 0:
            raise ArgumentError("--seeds: give one or more seeds >= 0")


@dataclass
class Run:
    """One agent trained with one seed and judged on every unseen pair."""

    agent: str
    seed: int
    train_steps: int
    train_seconds: float
    pairs: int
    successes: int
    length_ratio_median: float | None  # over the pairs it solved, to A*'s length
    steps_mean: float | None  # steps of a solved pair
    seconds_per_plan: float
    note: str = ""

    @property
    def success_rate(self) -> float:
        return self.successes / self.pairs


@dataclass
class AgentSummary:
    """One agent over its seeds: means with intervals across seeds (``n=1``: no interval)."""

    agent: str
    runs: list[Run]
    success: Interval
    length_ratio: Interval
    train_steps: float
    train_seconds: float
    steps_mean: float | None
    seconds_per_plan: float


@dataclass
class RLBench:
    config: RLBenchConfig
    summaries: list[AgentSummary]
    machine: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "config": dataclasses.asdict(self.config),
            "machine": self.machine,
            "agents": [
                {
                    "agent": s.agent,
                    "success_rate": dataclasses.asdict(s.success),
                    "length_ratio_median": dataclasses.asdict(s.length_ratio),
                    "train_steps": s.train_steps,
                    "train_seconds": s.train_seconds,
                    "steps_mean": s.steps_mean,
                    "seconds_per_plan": s.seconds_per_plan,
                    "runs": [{**dataclasses.asdict(r), "success_rate": r.success_rate} for r in s.runs],
                }
                for s in self.summaries
            ],
        }


def training_maps(config: RLBenchConfig, seed: int) -> list[Grid]:
    """The training fields of ``seed``, drawn as ``qnav train --random-maps`` draws them."""
    w, h = config.size
    return [
        random_field(w, h, config.density, seed=seed * 100_003 + i, single_component=True)
        for i in range(config.train_maps)
    ]


def unseen_maps(config: RLBenchConfig) -> list[Grid]:
    """The evaluation fields: the same for every seed and agent, none of them a training map."""
    w, h = config.size
    return [
        random_field(w, h, config.density, seed=UNSEEN_OFFSET + i, single_component=True)
        for i in range(config.eval_maps)
    ]


@dataclass
class _Outcome:
    success: bool
    length: float
    steps: int
    seconds: float


def _run_from(
    agent: str, seed: int, steps: int, seconds: float, outcomes: list[_Outcome], astar: list[float], note: str
) -> Run:
    solved = [(o, a) for o, a in zip(outcomes, astar, strict=True) if o.success]
    ratios = [o.length / a for o, a in solved if a > 0]
    return Run(
        agent,
        seed,
        steps,
        seconds,
        len(outcomes),
        len(solved),
        statistics.median(ratios) if ratios else None,
        float(np.mean([o.steps for o, _ in solved])) if solved else None,
        float(np.mean([o.seconds for o in outcomes])),
        note,
    )


def _qnav_hybrid(train: list[Grid], unseen: list[tuple[Grid, list[Pair]]], seed: int) -> tuple:
    from qnav.learn.config import RunConfig
    from qnav.planners.pipeline import run_pipeline
    from qnav.planners.registry import make_planner

    settings = RunConfig()
    config = settings.train  # ``qnav train``'s own stopping rule, "states"
    config = dataclasses.replace(config, learning=dataclasses.replace(config.learning, stop_rule="states"))
    t0 = time.perf_counter()
    result = run_pipeline(train, config, settings.hybrid, seed)
    seconds = time.perf_counter() - t0
    q = result.training
    per_episode = q.steps / max(1, q.episodes)
    cycle_episodes = sum(c.episodes for c in result.cycles)
    steps = q.steps + round(cycle_episodes * per_episode)
    planner = make_planner("hybrid", result.model)
    outcomes = []
    for grid, pairs in unseen:
        for s, g, h in pairs:
            r = planner.plan(grid, s, g, h)
            outcomes.append(_Outcome(r.success, r.length, r.steps, r.seconds))
    note = f"{q.steps:,} Q-learning steps + {cycle_episodes} cycle episodes"
    return steps, seconds, outcomes, note


def _sb3_model(agent: str, train: list[Grid], steps: int, seed: int) -> tuple[Any, float]:
    import gymnasium as gym
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    import qnav.env  # noqa: F401 (registers qnav/GridNav-v0)

    torch.set_num_threads(1)
    vec = DummyVecEnv([(lambda g=g: gym.make("qnav/GridNav-v0", map=g)) for g in train])
    vec.seed(seed)
    if agent == "maskable-ppo":
        from sb3_contrib import MaskablePPO as Algo
    elif agent == "ppo":
        from stable_baselines3 import PPO as Algo
    else:
        from stable_baselines3 import DQN as Algo
    t0 = time.perf_counter()
    model = Algo("MlpPolicy", vec, seed=seed, device="cpu", verbose=0)
    model.learn(total_timesteps=steps)
    return model, time.perf_counter() - t0


def _masked_action(agent: str, model: Any, obs: np.ndarray, mask: np.ndarray) -> int:
    """The deterministic action within ``mask``: MaskablePPO's own, the likeliest allowed action of
    PPO, the allowed action of highest Q for DQN."""
    if agent == "maskable-ppo":
        action, _ = model.predict(obs, action_masks=mask, deterministic=True)
        return int(action)
    import torch

    with torch.no_grad():
        tensor, _ = model.policy.obs_to_tensor(obs)
        if agent == "ppo":
            scores = model.policy.get_distribution(tensor).distribution.logits[0].numpy()
        else:
            scores = model.q_net(tensor)[0].numpy()
    return int(np.flatnonzero(mask)[np.argmax(scores[mask])])


def _sb3_outcomes(agent: str, model: Any, unseen: list[tuple[Grid, list[Pair]]]) -> list[_Outcome]:
    from qnav.env import GridNavEnv

    outcomes = []
    for grid, pairs in unseen:
        env = GridNavEnv(grid)
        for s, g, h in pairs:
            t0 = time.perf_counter()
            obs, info = env.reset(options={"start": s, "goal": g, "heading": h})
            length, steps, done = 0.0, 0, False
            while not done:
                x, y, _ = info["pose"]
                obs, _, terminated, truncated, info = env.step(
                    _masked_action(agent, model, obs, info["action_mask"])
                )
                length += math.hypot(info["pose"][0] - x, info["pose"][1] - y)
                steps += 1
                done = terminated or truncated
            outcomes.append(_Outcome(bool(info["success"]), length, steps, time.perf_counter() - t0))
    return outcomes


def _summary(agent: str, runs: list[Run]) -> AgentSummary:
    return AgentSummary(
        agent,
        runs,
        mean_interval([r.success_rate for r in runs], bounds=(0.0, 1.0)),
        mean_interval([r.length_ratio_median for r in runs]),
        float(np.mean([r.train_steps for r in runs])),
        float(np.mean([r.train_seconds for r in runs])),
        _mean_or_none([r.steps_mean for r in runs]),
        float(np.mean([r.seconds_per_plan for r in runs])),
    )


def _mean_or_none(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def _machine() -> dict[str, Any]:
    import os
    import platform

    return {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def bench_rl(config: RLBenchConfig, progress: Callable[[str], None] | None = None) -> RLBench:
    """Train every agent of ``config`` with every seed and judge it on the unseen maps."""
    config.check()
    if any(a in SB3_AGENTS for a in config.agents):
        try:
            import sb3_contrib  # noqa: F401
            import stable_baselines3  # noqa: F401
        except ImportError:
            raise ArgumentError(
                "--agents: the SB3 agents need the rl extra: pip install 'qnav[rl]' (or --agents qnav-hybrid)"
            ) from None
    unseen = [
        (g, random_pairs(g, config.pairs, seed=UNSEEN_OFFSET + i)) for i, g in enumerate(unseen_maps(config))
    ]
    astar = SearchPlanner("astar")
    reference = [astar.plan(g, s, t, h).length for g, pairs in unseen for s, t, h in pairs]
    runs: dict[str, list[Run]] = {a: [] for a in config.agents}
    for seed in config.seeds:
        train = training_maps(config, seed)
        for agent in config.agents:
            if progress:
                progress(f"{agent}, seed {seed}")
            if agent == "qnav-hybrid":
                steps, seconds, outcomes, note = _qnav_hybrid(train, unseen, seed)
            else:
                model, seconds = _sb3_model(agent, train, config.steps, seed)
                steps, note = int(model.num_timesteps), ""
                outcomes = _sb3_outcomes(agent, model, unseen)
            runs[agent].append(_run_from(agent, seed, steps, seconds, outcomes, reference, note))
    return RLBench(config, [_summary(a, runs[a]) for a in config.agents], _machine())


def format_rl(bench: RLBench) -> str:
    """The text table: one row per agent, and a line saying who leads on the unseen maps."""
    c = bench.config
    lines = [
        f"training: {c.train_maps} random {c.size[0]}x{c.size[1]} fields (density {c.density}); "
        f"unseen: {c.eval_maps} fields x {c.pairs} pairs; SB3 budget {c.steps:,} env steps; "
        f"seeds {', '.join(map(str, c.seeds))}",
        f"{'agent':18} {'success':>22} {'median len/A*':>22} {'train steps':>12} {'train s':>8} "
        f"{'steps':>6} {'ms/plan':>8}",
    ]
    for s in bench.summaries:
        steps = "-" if s.steps_mean is None else f"{s.steps_mean:.1f}"
        lines.append(
            f"{s.agent:18} {_iv(s.success, '.2f'):>22} {_iv(s.length_ratio, '.3f'):>22} "
            f"{s.train_steps:>12,.0f} {s.train_seconds:>8.1f} {steps:>6} {1000 * s.seconds_per_plan:>8.2f}"
        )
    lines.extend(_verdict(bench))
    return "\n".join(lines)


def _iv(iv: Interval, fmt: str) -> str:
    if iv.n == 0 or not math.isfinite(iv.mean):
        return "-"
    if not iv.known:
        return f"{iv.mean:{fmt}}"
    return f"{iv.mean:{fmt}} [{iv.lo:{fmt}}, {iv.hi:{fmt}}]"


def _verdict(bench: RLBench) -> list[str]:
    by = {s.agent: s for s in bench.summaries}
    ours = by.get("qnav-hybrid")
    if ours is None:
        return []
    out = []
    for name, peer in by.items():
        if name == "qnav-hybrid":
            continue
        d_success = ours.success.mean - peer.success.mean
        word = "ahead of" if d_success >= 0 else "BEHIND"
        line = f"qnav-hybrid is {word} {name} on success by {abs(d_success):.2f}"
        if math.isfinite(ours.length_ratio.mean) and math.isfinite(peer.length_ratio.mean):
            d_len = peer.length_ratio.mean - ours.length_ratio.mean
            line += f", {'shorter' if d_len >= 0 else 'LONGER'} by {abs(d_len):.3f} x A*"
        out.append(line + f" (training steps {ours.train_steps:,.0f} vs {peer.train_steps:,.0f})")
    return out

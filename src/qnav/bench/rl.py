"""``qnav bench rl``: qnav's learner against the deep-RL agents a Gymnasium user would pick, on
equal terms.

Every agent learns on the same training maps and is judged on the same unseen maps (fields of
other seeds), pair by pair against A*:

- one environment-step budget (``steps``) for every agent, qnav's learner included: its
  Q-learning and hybrid cycles stop when it is spent (SB3 runs whole rollouts and may overshoot
  by less than one; each run's ``train_steps`` says what it spent). The agents are
  :mod:`qnav.bench.rl_agents`'s;
- one drive for every agent (:mod:`qnav.bench.agent_drive`): the SCP shield, then the agent's
  ranking of the allowed actions, with the hybrid planner's loop breaker on or off
  (``escape``: ``on``, ``off`` or ``both``, each judged from the same trained agents);
- lengths to A*: each agent's median over the pairs it solved (``length_ratio_median``) and over
  the pairs every agent solved under the same seed and escape setting (``length_ratio_common``);
- several seeds: the success rate and both length figures are means over seeds with 95%
  intervals (:func:`qnav.bench.stats.mean_interval`); under 3 seeds no interval is given.

Regimes (``regime``): ``random``, training on ``train_maps`` random fields drawn as ``qnav train
--random-maps`` draws them, with qnav's default settings; ``general``, training on the general
preset's maps, qnav's learner running the preset (the recipe of ``builtin:general``) and every
agent getting the preset's step count (the steps qnav's unbudgeted run spent under that seed),
unless ``steps`` is given.

Needs the ``rl`` extra (``pip install 'qnav[rl]'``) for the SB3 agents; ``qnav-hybrid`` runs
without it.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.bench.stats import INTERVAL_MIN, Interval, compare_intervals, mean_interval
from qnav.errors import ArgumentError
from qnav.evaluate.compare import Pair, random_pairs
from qnav.planners.registry import SearchPlanner
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid

AGENTS = ("qnav-hybrid", "maskable-ppo", "ppo", "dqn")
SB3_AGENTS = AGENTS[1:]
ESCAPES = ("on", "off", "both")
#: Seeds of the unseen maps start here (training maps use ``seed * 100_003 + i``, as ``qnav train``).
UNSEEN_OFFSET = 50_000
MAX_STEPS = 100_000_000
#: Fewer seeds than this give no interval (a t-interval of two samples says little): the
#: suites' rule (:data:`qnav.bench.stats.INTERVAL_MIN`).
MIN_SEEDS = INTERVAL_MIN


@dataclass(frozen=True)
class RLBenchConfig:
    """What ``qnav bench rl`` runs: maps, budget, drive, agents and seeds.

    ``steps``: the environment-step budget of every agent (``None``: 200,000 in the ``random``
    regime, the preset's own step count in ``general``)."""

    train_maps: int = 4
    eval_maps: int = 4
    pairs: int = 50  # per unseen map
    size: tuple[int, int] = (32, 32)
    density: float = 0.2
    steps: int | None = None
    seeds: tuple[int, ...] = (0, 1, 2)
    agents: tuple[str, ...] = AGENTS
    escape: str = "both"
    regime: str = "random"

    def check(self) -> None:
        from qnav.bench.rl_agents import REGIMES

        unknown = [a for a in self.agents if a not in AGENTS]
        if unknown:
            raise ArgumentError(f"--agents: {', '.join(unknown)} not among {', '.join(AGENTS)}")
        if self.train_maps < 1 or self.eval_maps < 1 or self.pairs < 1:
            raise ArgumentError("--train-maps, --eval-maps and --pairs must be at least 1")
        if self.steps is not None and not 100 <= self.steps <= MAX_STEPS:
            raise ArgumentError(f"--steps: {self.steps} must be in 100..{MAX_STEPS:,}")
        if not 0 <= self.density < 1:
            raise ArgumentError(f"--density: {self.density} must be in [0, 1)")
        if min(self.size) < 4:
            raise ArgumentError(f"--size: {self.size[0]}x{self.size[1]} must be at least 4x4")
        if not self.seeds or min(self.seeds) < 0:
            raise ArgumentError("--seeds: give one or more seeds >= 0")
        if self.escape not in ESCAPES:
            raise ArgumentError(f"--escape: {self.escape!r} is not one of {', '.join(ESCAPES)}")
        if self.regime not in REGIMES:
            raise ArgumentError(f"--regime: {self.regime!r} is not one of {', '.join(REGIMES)}")
        if self.budget() is None and "qnav-hybrid" not in self.agents:
            raise ArgumentError(
                "--steps: the general preset's step count comes from qnav-hybrid's run; give --steps"
            )

    def budget(self) -> int | None:
        """The step budget given or implied (``None``: the general preset's own, per seed)."""
        if self.steps is not None:
            return self.steps
        return 200_000 if self.regime == "random" else None

    def drives(self) -> tuple[bool, ...]:
        """The escape settings judged: loop breaker on, off, or both."""
        return {"on": (True,), "off": (False,), "both": (True, False)}[self.escape]


@dataclass
class Run:
    """One agent trained with one seed and judged on every unseen pair under one escape setting."""

    agent: str
    seed: int
    escape: bool
    train_steps: int
    train_seconds: float
    pairs: int
    successes: int
    length_ratio_median: float | None  # over the pairs it solved, to A*'s length
    steps_mean: float | None  # steps of a solved pair
    escape_share: float  # of all its steps, those the loop breaker chose
    seconds_per_plan: float
    note: str = ""
    length_ratio_common: float | None = None  # over the pairs every agent solved (seed, escape)
    ratios: list[float | None] = field(default_factory=list, repr=False)  # per pair; None: failed

    @property
    def success_rate(self) -> float:
        return self.successes / self.pairs

    def to_dict(self) -> dict[str, Any]:
        d = {k: v for k, v in dataclasses.asdict(self).items() if k != "ratios"}
        return {**d, "escape": "on" if self.escape else "off", "success_rate": self.success_rate}


@dataclass
class AgentSummary:
    """One agent under one escape setting over its seeds: means with intervals across seeds."""

    agent: str
    escape: bool
    runs: list[Run]
    success: Interval
    length_ratio: Interval
    length_ratio_common: Interval
    train_steps: float
    train_seconds: float
    steps_mean: float | None
    escape_share: float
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
                    "escape": "on" if s.escape else "off",
                    "success_rate": _iv_dict(s.success),
                    "length_ratio_median": _iv_dict(s.length_ratio),
                    "length_ratio_common": _iv_dict(s.length_ratio_common),
                    "train_steps": s.train_steps,
                    "train_seconds": s.train_seconds,
                    "steps_mean": s.steps_mean,
                    "escape_share": s.escape_share,
                    "seconds_per_plan": s.seconds_per_plan,
                    "runs": [r.to_dict() for r in s.runs],
                }
                for s in self.summaries
            ],
        }


def _iv_dict(iv: Interval) -> dict[str, Any]:
    """An interval as JSON: ends ``null`` where none is given (under :data:`MIN_SEEDS` seeds)."""
    d = dataclasses.asdict(iv)
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


#: A length ratio's range: its interval is clipped to it, as the suites' are.
RATIO_BOUNDS = (0.0, math.inf)


def seed_interval(samples: Sequence[float | None], bounds: tuple[float, float] | None = None) -> Interval:
    """The mean over seeds and its interval (:func:`~qnav.bench.stats.mean_interval`); under
    :data:`MIN_SEEDS` samples the mean alone, method ``"fewer than 3 seeds"``."""
    iv = mean_interval(samples, bounds=bounds)
    if 0 < iv.n < MIN_SEEDS:
        return Interval(iv.mean, math.nan, math.nan, iv.n, f"fewer than {MIN_SEEDS} seeds", iv.level)
    return iv


def training_maps(config: RLBenchConfig, seed: int) -> list[Grid]:
    """The training maps of ``seed``: random fields drawn as ``qnav train --random-maps`` draws
    them, or (regime ``general``) the general preset's maps."""
    if config.regime == "general":
        from qnav.learn.presets import preset_maps

        return preset_maps("general", seed)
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


def _run_from(
    agent: str, seed: int, escape: bool, trained: Any, outcomes: Sequence[Any], astar: Sequence[float]
) -> Run:
    ratios = [o.length / a if o.success and a > 0 else None for o, a in zip(outcomes, astar, strict=True)]
    solved = [o for o in outcomes if o.success]
    known = [r for r in ratios if r is not None]
    total_steps = sum(o.steps for o in outcomes)
    return Run(
        agent,
        seed,
        escape,
        trained.steps,
        trained.seconds,
        len(outcomes),
        len(solved),
        statistics.median(known) if known else None,
        float(np.mean([o.steps for o in solved])) if solved else None,
        sum(o.escapes for o in outcomes) / total_steps if total_steps else 0.0,
        float(np.mean([o.seconds for o in outcomes])),
        trained.note,
        ratios=ratios,
    )


def set_common(runs: Sequence[Run]) -> None:
    """Each run's ``length_ratio_common``: its median over the pairs every run of ``runs`` (the
    agents of one seed and escape setting) solved; ``None`` if there is none."""
    common = [i for i in range(len(runs[0].ratios)) if all(r.ratios[i] is not None for r in runs)]
    for r in runs:
        values = [r.ratios[i] for i in common]
        r.length_ratio_common = statistics.median(values) if values else None  # type: ignore[type-var]


def _summary(runs: list[Run]) -> AgentSummary:
    return AgentSummary(
        runs[0].agent,
        runs[0].escape,
        runs,
        seed_interval([r.success_rate for r in runs], bounds=(0.0, 1.0)),
        seed_interval([r.length_ratio_median for r in runs], bounds=RATIO_BOUNDS),
        seed_interval([r.length_ratio_common for r in runs], bounds=RATIO_BOUNDS),
        float(np.mean([r.train_steps for r in runs])),
        float(np.mean([r.train_seconds for r in runs])),
        _mean_or_none([r.steps_mean for r in runs]),
        float(np.mean([r.escape_share for r in runs])),
        float(np.mean([r.seconds_per_plan for r in runs])),
    )


def _mean_or_none(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def _machine() -> dict[str, Any]:
    import os
    import platform

    return {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def _judge(
    agent: str, trained: Any, regime: str, unseen: list[tuple[Grid, list[Pair]]], escape: bool
) -> list[Any]:
    """Every unseen pair driven by ``agent`` through the shared drive."""
    from qnav.bench import agent_drive
    from qnav.bench.rl_agents import sb3_scores, settings
    from qnav.planners.learned import LearnedPlanner, check_query
    from qnav.robot.map_arrays import MapSet

    if agent == "qnav-hybrid":
        ranker = agent_drive.planner_ranker(LearnedPlanner(trained.model, "hybrid"))
    else:
        ranker = agent_drive.score_ranker(settings(regime)[0].rules(), sb3_scores(agent, trained.model))
    outcomes = []
    for grid, pairs in unseen:
        view = MapSet.build([grid], False).view()
        for s, g, h in pairs:
            _, _, budget = check_query(grid, s, g, 4)  # the hybrid planner's own budget
            outcomes.append(agent_drive.drive(view, ranker, s, h, g, budget, escape=escape))
    return outcomes


def bench_rl(config: RLBenchConfig, progress: Callable[[str], None] | None = None) -> RLBench:
    """Train every agent of ``config`` with every seed and judge it on the unseen maps."""
    from qnav.bench.rl_agents import train_qnav, train_sb3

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
    runs: dict[tuple[str, bool], list[Run]] = {(a, e): [] for a in config.agents for e in config.drives()}
    # qnav's learner first: under the general regime with no budget given, its steps are the budget.
    order = sorted(config.agents, key=lambda a: a != "qnav-hybrid")
    for seed in config.seeds:
        train = training_maps(config, seed)
        budget = config.budget()
        for agent in order:
            if progress:
                progress(f"{agent}, seed {seed}")
            if agent == "qnav-hybrid":
                trained = train_qnav(train, config.regime, seed, budget)
                budget = budget if budget is not None else trained.steps
            else:
                assert budget is not None  # qnav-hybrid ran first, or check() refused
                trained = train_sb3(agent, train, config.regime, budget, seed)
            for escape in config.drives():
                outcomes = _judge(agent, trained, config.regime, unseen, escape)
                runs[agent, escape].append(_run_from(agent, seed, escape, trained, outcomes, reference))
        for escape in config.drives():
            set_common([runs[a, escape][-1] for a in config.agents])
    summaries = [_summary(runs[a, e]) for e in config.drives() for a in config.agents]
    return RLBench(config, summaries, _machine())


def format_rl(bench: RLBench) -> str:
    """The text table: one row per agent and escape setting, and the verdicts of the intervals."""
    c = bench.config
    where = (
        "the general preset's maps"
        if c.regime == "general"
        else f"{c.train_maps} random {c.size[0]}x{c.size[1]} fields (density {c.density})"
    )
    budget = "the general preset's own" if c.budget() is None else f"{c.budget():,}"
    lines = [
        f"training: {where}; unseen: {c.eval_maps} fields x {c.pairs} pairs; budget {budget} env steps "
        f"for every agent; seeds {', '.join(map(str, c.seeds))}; 95% t-intervals over seeds",
        f"{'agent':13} {'esc':>3} {'success':>20} {'len/A* own':>21} {'len/A* common':>21} "
        f"{'train steps':>11} {'train s':>7} {'escapes':>7} {'ms/plan':>7}",
    ]
    for s in bench.summaries:
        lines.append(
            f"{s.agent:13} {'on' if s.escape else 'off':>3} {_iv(s.success, '.2f'):>20} "
            f"{_iv(s.length_ratio, '.3f'):>21} {_iv(s.length_ratio_common, '.3f'):>21} "
            f"{s.train_steps:>11,.0f} {s.train_seconds:>7.1f} {s.escape_share:>7.1%} "
            f"{1000 * s.seconds_per_plan:>7.2f}"
        )
    if len(c.seeds) < MIN_SEEDS:
        lines.append(f"{len(c.seeds)} seed(s): no intervals (they need {MIN_SEEDS} or more), no verdicts")
    lines.extend(verdicts(bench))
    return "\n".join(lines)


def _iv(iv: Interval, fmt: str) -> str:
    if iv.n == 0 or not math.isfinite(iv.mean):
        return "-"
    if not iv.known:
        return f"{iv.mean:{fmt}}"
    return f"{iv.mean:{fmt}} [{iv.lo:{fmt}}, {iv.hi:{fmt}}]"


def verdicts(bench: RLBench) -> list[str]:
    """Per peer and escape setting: is qnav-hybrid ahead on success, shorter on the common pairs?
    "yes" or "behind" only when the intervals separate, else "not shown"."""
    by = {(s.agent, s.escape): s for s in bench.summaries}
    out = []
    for (name, escape), peer in by.items():
        ours = by.get(("qnav-hybrid", escape))
        if ours is None or name == "qnav-hybrid":
            continue
        ahead = {1: "yes", -1: "no, behind", 0: "not shown (intervals overlap or unknown)"}
        # Success: higher is better; length: lower is better, so the peer's interval comes first.
        success = ahead[compare_intervals(ours.success, peer.success)]
        shorter = ahead[compare_intervals(peer.length_ratio_common, ours.length_ratio_common)]
        out.append(
            f"escape {'on' if escape else 'off'}: qnav-hybrid ahead of {name} on success? {success}; "
            f"shorter on the common pairs? {shorter}"
        )
    return out

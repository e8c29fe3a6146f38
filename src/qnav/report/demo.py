"""The end-to-end demo: the paper's whole pipeline on one map, four planners, figures, metrics.

Two training settings are run:

- the paper's: one fixed start and goal (the map's ``S`` and ``G``), Q-learning until the table
  converges (the paper reports 83 cycles and 1021 states), then the network and hybrid cycles;
- a random one: a new start and goal every episode, the same episode cap, so the table covers
  the whole map. The four-planner comparison uses this model, and it is the one saved.

Then one seeded random start and goal is planned by ``hybrid``, ``qlearning``, ``ann`` and
``astar``, drawn side by side, and the hybrid's run is animated. ``metrics.json`` holds every
figure, including an evaluation over ``pairs`` random start/goal pairs.

Who decided the steps: on the demo's own map the saved model's table knows almost every state
the robot meets, so its hybrid is, step for step, its Q-learning planner and the network never
ranks. To show the network at work the same planners are also evaluated on a map the table never
saw (``unseen_map``: a seeded random field of the demo map's size and obstacle share), where the
hybrid's ``network`` share is what the network decided. Both tables give every learned planner's
shield vetoes beside its (shield-guaranteed) 0 collisions.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from qnav.evaluate.compare import (
    DECISION_HEADER,
    Evaluation,
    decision_columns,
    evaluate,
    format_table,
    random_pairs,
)
from qnav.fileio.jsontext import json_text
from qnav.fileio.writing import atomic_write_bytes
from qnav.learn.model import save_model
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.pipeline import HybridConfig, PipelineResult, run_pipeline
from qnav.planners.registry import make_planner
from qnav.planners.result import PlanResult
from qnav.progress import LogMeter, Meter
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid
from qnav.world.load import load_map

PAPER = {
    "episodes": 83,
    "states": 1021,
    "agreement": 786 / 1021,
    "agreement_text": "77% (786/1021)",
    "training_collisions": 0,
    "hybrid_vs_ann": "shorter",
}
PLANNERS = ("hybrid", "qlearning", "ann", "astar")
#: The files :func:`run_demo` writes into its folder.
OUTPUT_NAMES = (
    "paths.png",
    "curves.png",
    "curves-paper-setting.png",
    "hybrid.gif",
    "model.npz",
    "metrics.json",
)
#: The seed of the unseen map is the demo's seed plus this.
UNSEEN_SEED_OFFSET = 7_919


def unseen_map(grid: Grid, seed: int) -> Grid:
    """A map the demo's table never saw: a random field of ``grid``'s size with its share of
    obstacle cells (one joined free component), seeded by ``seed + UNSEEN_SEED_OFFSET``."""
    density = round(1.0 - float(grid.free.mean()), 3)
    return random_field(
        grid.width, grid.height, density, seed=seed + UNSEEN_SEED_OFFSET, single_component=True
    )


@dataclass
class DemoResult:
    """Everything the demo measured and wrote."""

    grid: Grid
    paper_setting: PipelineResult
    random_setting: PipelineResult
    pair: tuple[tuple[int, int], tuple[int, int], int]
    plans: dict[str, PlanResult]
    evaluation: Evaluation
    files: dict[str, str]
    unseen: Evaluation | None = None  # the same planners on :func:`unseen_map`

    def metrics(self) -> dict[str, Any]:
        """The content of ``metrics.json``."""

        def setting(p: PipelineResult) -> dict[str, Any]:
            return {
                "converged": p.training.converged,
                "episodes": p.training.episodes,
                "states": p.training.states,
                "states_after_cycles": len(p.model.table),
                "training_collisions": p.training.training_collisions,
                "agreement": {rule: a.train for rule, a in p.agreement.items()},
                "agreement_held_out": {rule: a.held_out for rule, a in p.agreement.items()},
                "cycles": len(p.cycles),
                "cycles_stable": p.stable,
                "seconds": p.training.seconds,
            }

        rnd = self.random_setting
        return {
            "map": self.grid.name,
            "start": list(self.pair[0]),
            "goal": list(self.pair[1]),
            "heading": self.pair[2],
            "paper": PAPER,
            "paper_setting": setting(self.paper_setting),
            "random_setting": setting(rnd),
            # The headline figures are the paper setting's (the paper's own experiment).
            "episodes": self.paper_setting.training.episodes,
            "states": self.paper_setting.training.states,
            "training_collisions": self.paper_setting.training.training_collisions
            + rnd.training.training_collisions,
            "agreement": {rule: a.train for rule, a in self.paper_setting.agreement.items()},
            "planners": {name: r.to_dict() for name, r in self.plans.items()},
            "evaluation": self.evaluation.to_dict(),
            "unseen_map": None if self.unseen is None else self.unseen.to_dict(),
            "files": self.files,
        }


def _write_json(path: Path, data: dict[str, Any]) -> None:
    atomic_write_bytes(path, (json_text(data, indent=2) + "\n").encode(), force=True)


def run_demo(
    out: Path,
    map_spec: str = "builtin:paper-20x20",
    seed: int = 0,
    episodes: int = 20_000,
    pairs: int = 50,
    cycles: int = 20,
    meter: Meter | None = None,
) -> DemoResult:
    """Run the demo into the folder ``out`` (which the caller has checked may be written).

    ``meter`` shows its stages (a line as each starts, counts within: episodes, epochs, cycles,
    pairs); by default they are ``INFO`` records (:class:`~qnav.progress.LogMeter`)."""
    from qnav.plot.curves import plot_curves
    from qnav.plot.figure import save_figure
    from qnav.plot.paths import animate_run, plot_side_by_side

    meter = meter if meter is not None else LogMeter(prefix="demo: ")
    say = meter.say
    grid = load_map(map_spec)
    hybrid = HybridConfig(max_cycles=cycles)
    base = TrainConfig(learning=QLearningConfig(episodes=episodes))
    paper = None
    if grid.start is not None and grid.goal is not None:
        say("paper setting: fixed start and goal")
        paper_cfg = dataclasses.replace(base, learning=dataclasses.replace(base.learning, start_goal="fixed"))
        paper = run_pipeline(
            grid, paper_cfg, hybrid, seed, progress=lambda m: say(f"paper setting: {m}"), meter=meter
        )
    say("random setting: a new start and goal every episode")
    rnd_cfg = dataclasses.replace(base, learning=dataclasses.replace(base.learning, start_goal="random"))
    rnd = run_pipeline(
        grid, rnd_cfg, hybrid, seed, progress=lambda m: say(f"random setting: {m}"), meter=meter
    )
    paper = paper or rnd

    say("planning one random start and goal with all four planners")
    pair = random_pairs(grid, 1, seed)[0]
    planners = [make_planner(name, rnd.model) for name in PLANNERS]
    plans = {p.name: p.plan(grid, pair[0], pair[1], pair[2]) for p in planners}
    with meter.stage(f"evaluating on {grid.name}", pairs, "pairs") as stage:
        evaluation = evaluate(grid, planners, random_pairs(grid, pairs, seed + 1), progress=stage.update)
    other = unseen_map(grid, seed)
    with meter.stage(f"evaluating on a map the table never saw ({other.name})", pairs, "pairs") as stage:
        unseen = evaluate(other, planners, random_pairs(other, pairs, seed + 1), progress=stage.update)
    say("drawing the pictures")

    files = {
        "paths": str(
            save_figure(plot_side_by_side(grid, plans, pair[0], pair[1]), out / "paths.png", force=True)
        ),
        "curves": str(
            save_figure(
                plot_curves(rnd.training.stats, f"Q-learning on {grid.name}, random starts"),
                out / "curves.png",
                force=True,
            )
        ),
        "curves_paper_setting": str(
            save_figure(
                plot_curves(paper.training.stats, f"Q-learning on {grid.name}, fixed start and goal"),
                out / "curves-paper-setting.png",
                force=True,
            )
        ),
        "hybrid_gif": str(
            animate_run(
                grid,
                plans["hybrid"],
                pair[1],
                out / "hybrid.gif",
                force=True,
                title=f"hybrid on {grid.name}",
                start=pair[0],
            )
        ),
        "model": str(save_model(rnd.model, out / "model.npz", force=True)),
    }
    result = DemoResult(grid, paper, rnd, pair, plans, evaluation, files, unseen)
    files["metrics"] = str(out / "metrics.json")
    _write_json(out / "metrics.json", result.metrics())
    return result


def format_report(result: DemoResult) -> str:
    """The demo's tables: the paper's figures first, then this run's; then the planners."""

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}%"

    def row(label: str, p: PipelineResult) -> str:
        conv = "yes" if p.training.converged else "no (cap)"
        return (
            f"{label:34} {p.training.episodes:>8} {conv:>9} {p.training.states:>7} "
            f"{pct(p.agreement['paper'].train):>10} {pct(p.agreement['backprop'].train):>10} "
            f"{pct(p.agreement['paper'].held_out):>10} {p.training.training_collisions:>10}"
        )

    plans = result.plans
    hyb, ann = plans["hybrid"], plans["ann"]
    if hyb.success and ann.success:
        verdict = (
            "shorter"
            if hyb.length < ann.length - 1e-9
            else ("equal" if abs(hyb.length - ann.length) < 1e-9 else "LONGER")
        )
    else:
        verdict = f"hybrid {'ok' if hyb.success else 'failed'}, ann {'ok' if ann.success else 'failed'}"
    lines = [
        f"{'':34} {'episodes':>8} {'converged':>9} {'states':>7} {'agree WTA':>10} {'agree BP':>10} "
        f"{'held-out':>10} {'collisions':>10}",
        f"{'paper (Dubey et al. 2012)':34} {PAPER['episodes']:>8} {'yes':>9} {PAPER['states']:>7} "
        f"{'77.0%':>10} {'-':>10} {'-':>10} {0:>10}",
        row("qnav, paper setting (fixed S/G)", result.paper_setting),
        row("qnav, random starts and goals", result.random_setting),
        "",
        f"hybrid path vs ANN-only path: paper: shorter; qnav: {verdict} "
        f"({hyb.length:.2f} vs {ann.length:.2f} cells)",
        "",
        f"one random query {result.pair[0]} -> {result.pair[1]} (start heading {result.pair[2]}):",
        f"{'planner':10} {'success':>7} {'length':>8} {'/A*':>6} {'turns':>6} {'steps':>6} "
        f"{'collisions':>10} {DECISION_HEADER}",
    ]
    ref = plans["astar"].length
    for name, r in plans.items():
        ratio = f"{r.length / ref:.3f}" if r.success and ref > 0 else "-"
        length = f"{r.length:.2f}" if r.success else "-"
        lines.append(
            f"{name:10} {r.success!s:>7} {length:>8} {ratio:>6} {r.turns:>6} {r.steps:>6} {r.collisions:>10} "
            f"{decision_columns(r.decisions)}"
        )
    lines += [
        "",
        "collisions are 0 by the SCP shield's guarantee; vetoes: steps whose first choice the shield "
        "refused; table/net/rule/escape: who decided the steps",
        "",
        format_table(result.evaluation),
    ]
    if result.unseen is not None:
        lines += ["", "on a map its table never saw:", format_table(result.unseen)]
    return "\n".join(lines)

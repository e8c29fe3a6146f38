"""The paper's whole pipeline (Sections IV-V; the method in docs/method.md): Q-learning to
convergence, the network trained on the converged table, then hybrid cycles.

A cycle runs more episodes (paper: 15) guided by the network in states the table has not tried,
keeps updating the Q-table, retrains the network on it, and plans the probe route with the hybrid
planner, which the caller passes in (``probe_route``: learning knows no planner; the public
:func:`qnav.run_pipeline` passes the hybrid's drive). The cycles stop when, for
``stable_cycles`` (paper: 3) cycles in a row, the size of the state table, the Q-table and the
shortest route stayed the same (the paper's words); or at ``max_cycles``. "The Q-table stayed
the same" is read as: no state was added and no state's greedy action a*(s) changed. (Every
exploring episode nudges some Q-values, and a first update of a pair moves it by the whole TD
error, so asking that no value moves at all never ends.)

Beside it, the ANN-only network of the paper's Fig. 2 is trained without Q-learning, on states of
the same maps labelled by the SCP's goal-seeking rule.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.agreement import majority_agreement
from qnav.learn.encoders import FAR_BITS, Encoder, ego_key, features_batch, paper_key
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.model import Model
from qnav.learn.network import RULES, Agreement, Network, agreement, fit, split
from qnav.learn.optimal import MAX_SIDE, label_optimality
from qnav.learn.qlearning import TrainConfig, TrainResult, train
from qnav.learn.scp import scp_mask, seek_goal
from qnav.learn.table import QTable
from qnav.progress import LogMeter, Meter
from qnav.robot.map_arrays import MapSet
from qnav.robot.sensing import bearing, goal_distance
from qnav.world.grid import Cell, Grid

_HEADING_BITS = np.int64(~(np.int64(7) << 32))

log = logging.getLogger(__name__)


class Route(Protocol):
    """What a probe route tells the cycles: whether it arrived, its length, its cells."""

    success: bool
    length: float
    cells: list[Cell]


#: ``probe_route(model, grid, start, goal)``: the route the hybrid planner drives with ``model``.
ProbeRoute = Callable[[Model, Grid, Cell, Cell], Route]


@dataclass
class CycleRecord:
    """What one hybrid cycle changed."""

    cycle: int
    episodes: int
    new_states: int
    max_dq: float
    policy_changes: int
    route_success: bool
    route_length: float
    agreement: float
    unchanged: bool
    steps: int = 0  # environment steps of the cycle's episodes


@dataclass
class PipelineResult:
    """The model and every figure of the paper's pipeline."""

    model: Model
    training: TrainResult
    agreement: dict[str, Agreement]
    ann_agreement: float
    cycles: list[CycleRecord]
    stable: bool
    probe: tuple[Cell, Cell]
    #: Always answering the commonest table action of the fitted states, on those states.
    agreement_majority: float = float("nan")
    #: Share of the converged table's states whose greedy action is exactly optimal (value
    #: iteration, :mod:`qnav.learn.optimal`); ``None`` where it is not measured (several maps, a
    #: map over 64 cells a side, or more than :data:`MAX_OPTIMALITY_GOALS` training goals).
    label_optimality: float | None = None

    def summary(self) -> dict[str, object]:
        return {
            **self.training.summary(),
            "agreement": {rule: a.to_dict() for rule, a in self.agreement.items()},
            "agreement_majority": self.agreement_majority,
            "label_optimality": self.label_optimality,
            "ann_agreement_with_rule": self.ann_agreement,
            "cycles": [dataclasses.asdict(c) for c in self.cycles],
            "cycles_stable": self.stable,
            "states_after_cycles": len(self.model.table),
        }


def table_dataset(
    table: QTable, encoder: str, max_states: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The converged table's states as the network's inputs ``(n, 28)`` and labels a*(s) ``(n,)``.

    Under ``paper-heading`` keys the heading is dropped and a state seen with several headings
    keeps the label of its most visited one. With ``max_states``, only that many of the most
    visited states are kept (their labels are the most reliable, and fitting stays fast on tables
    of many maps).
    """
    kind = Encoder.parse(encoder)
    if kind is Encoder.FULL:
        raise ArgumentError("the network reads the paper's 28 values; the 'full' encoder has none")
    keys, best = table.greedy()
    _, _, visits = table.export()
    ok = best >= 0
    keys, best, weight = keys[ok], best[ok], visits[ok].sum(axis=1)
    if kind is Encoder.PAPER_HEADING:
        keys = keys & _HEADING_BITS
        order = np.lexsort((-weight, keys))
        keys, best = keys[order], best[order]
        first = np.r_[True, keys[1:] != keys[:-1]]
        keys, best = keys[first], best[first]
    if max_states is not None and len(keys) > max_states:
        weight_of = dict(zip(*_visit_weights(table), strict=True))
        w = np.array([weight_of.get(int(k), 0) for k in keys])
        keep = np.sort(np.argsort(-w, kind="stable")[:max_states])
        keys, best = keys[keep], best[keep]
    return features_batch(keys).astype(np.float64), best.astype(np.int64)


def _visit_weights(table: QTable) -> tuple[list[int], list[int]]:
    """Each paper key (heading bits dropped) and its total visits."""
    keys, _, visits = table.export()
    total: dict[int, int] = {}
    for k, v in zip((keys & _HEADING_BITS).tolist(), visits.sum(axis=1).tolist(), strict=True):
        total[k] = total.get(k, 0) + v
    return list(total), list(total.values())


def rule_dataset(
    grids: Sequence[Grid], config: TrainConfig, samples: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """States of ``grids`` (random poses and joined goals) labelled by the SCP's goal-seeking
    rule: the training data of the ANN-only planner, which never sees a Q-value."""
    maps = MapSet.build(grids, config.learning.corner_cutting)
    _, de, ae = config.state.arrays()
    ego = config.state.kind in (Encoder.EGO, Encoder.EGO_NEAR)  # keyed as the planner keys them
    rng = np.random.default_rng(seed)
    keys, labels = [], []
    seen: set[int] = set()
    for _ in range(samples * 4):
        if len(keys) >= samples:
            break
        m = int(rng.integers(len(grids)))
        lo, hi = maps.free_offset[m], maps.free_offset[m + 1]
        i = int(rng.integers(lo, hi))
        j = int(rng.integers(maps.region_start[i], maps.region_end[i]))
        if i == j:
            continue
        w, base = int(maps.width[m]), int(maps.offset[m])
        x, y = int(maps.free[i] % w), int(maps.free[i] // w)
        gx, gy = int(maps.free[j] % w), int(maps.free[j] // w)
        h = int(rng.integers(8))
        rel = bearing(x, y, h, gx, gy)
        window, distance = maps.windows[base + y * w + x], goal_distance(x, y, gx, gy)
        key = int(ego_key(window, h, rel, distance, de) if ego else paper_key(window, rel, distance, de, ae))
        if config.state.kind is Encoder.EGO_NEAR:
            key |= int(FAR_BITS)
        if key in seen:
            continue
        ahead = bool((maps.moves[base + y * w + x] >> h) & 1)
        seen.add(key)
        keys.append(key)
        labels.append(int(seek_goal(int(scp_mask(ahead, rel)), rel)))
    return features_batch(np.array(keys, dtype=np.int64)).astype(np.float64), np.array(labels, dtype=np.int64)


def _policy_changes(before: tuple[np.ndarray, np.ndarray], after: tuple[np.ndarray, np.ndarray]) -> int:
    """States whose greedy action a*(s) is new or different between two :meth:`QTable.greedy`."""
    old = dict(zip(before[0].tolist(), before[1].tolist(), strict=True))
    return sum(old.get(k) != a for k, a in zip(after[0].tolist(), after[1].tolist(), strict=True))


def _probe(grids: Sequence[Grid], maps: MapSet, seed: int) -> tuple[Cell, Cell]:
    g = grids[0]
    if g.start is not None and g.goal is not None:
        return g.start, g.goal
    rng = np.random.default_rng(seed)
    i = int(rng.integers(maps.free_offset[0], maps.free_offset[1]))
    j = i
    while j == i:
        j = int(rng.integers(maps.region_start[i], maps.region_end[i]))
    w = g.width
    return (int(maps.free[i] % w), int(maps.free[i] // w)), (int(maps.free[j] % w), int(maps.free[j] // w))


def train_pipeline(
    grids: Grid | Sequence[Grid],
    config: TrainConfig | None = None,
    hybrid: HybridConfig | None = None,
    seed: int = 0,
    *,
    probe_route: ProbeRoute,
    start: Cell | None = None,
    goal: Cell | None = None,
    progress: Callable[[str], None] | None = None,
    meter: Meter | None = None,
    step_budget: int | None = None,
) -> PipelineResult:
    """Q-learning, the network, the hybrid cycles and the ANN-only network, all from ``seed``;
    each cycle drives ``probe_route`` on the first map from the probe start to its goal (the
    planner-free half of :func:`qnav.run_pipeline`, which passes the hybrid planner).

    ``step_budget``: the environment steps of the Q-learning and the cycles together; the
    Q-learning stops when it is spent (:func:`~qnav.learn.qlearning.train`), each cycle gets what
    is left, and no cycle starts once nothing is. ``None``: no budget (the run is unchanged).

    ``progress`` is told each stage's name as it starts (each is also an ``INFO`` record of this
    module's logger); ``meter`` counts within the stages: Q-learning episodes, each network's
    epochs, hybrid cycles (each against its cap). Without one, the counts are ``INFO`` records
    too (:class:`~qnav.progress.LogMeter`), so ``logging.basicConfig(level=logging.INFO)`` shows
    a long run's progress."""
    grids = [grids] if isinstance(grids, Grid) else list(grids)
    config = config or TrainConfig()
    hybrid = hybrid or HybridConfig()
    meter = meter if meter is not None else LogMeter(log)

    def say(message: str) -> None:
        log.info("%s", message)
        if progress is not None:
            progress(message)

    say("Q-learning to convergence")
    stage = meter.stage("q-learning", config.learning.episodes, "episodes", until="converged")
    first = train(
        grids,
        config,
        seed,
        start=start,
        goal=goal,
        progress=lambda done, r: stage.update(done, _states(r)),
        step_budget=step_budget,
    )
    left = None if step_budget is None else step_budget - first.steps
    stage.close("converged" if first.converged else "episode cap reached")
    # The cycles train a copy: ``first`` keeps the converged table, so its figures (states,
    # the paper's 1021) stay those of the convergence, not of the cycles after it.
    table = copy.deepcopy(first.table)

    say("network on the converged table")
    x, y = table_dataset(table, config.state.encoder, hybrid.max_states)
    if len(y) < 2:
        raise ArgumentError("the Q-table has fewer than 2 states with a learned action; train longer")
    train_idx, held_idx = split(len(y), hybrid.network.holdout, seed)
    agreements: dict[str, Agreement] = {}
    nets: dict[str, Network] = {}
    for rule in RULES:
        cfg = dataclasses.replace(hybrid.network, rule=rule)
        label, note = f"network ({rule})", f"{len(y)} states"
        with meter.stage(label, cfg.epochs, "epochs", until="early stop", note=note) as st:
            nets[rule] = fit(x[train_idx], y[train_idx], cfg, seed, progress=st.update)
        agreements[rule] = agreement(nets[rule], x, y, train_idx, held_idx)
        log.info(
            "network (%s) on %d states: agreement %.1f%% (held out %.1f%%)",
            rule,
            len(y),
            100 * agreements[rule].train,
            100 * agreements[rule].held_out,
        )
    net = nets[hybrid.network.rule]
    majority = majority_agreement(y, train_idx)
    optimality = _label_optimality(first, grids, config)

    say("ANN-only network on the goal-seeking rule")
    rx, ry = rule_dataset(grids, config, hybrid.ann_samples, seed)
    note = f"{len(ry)} states"
    with meter.stage(
        "ANN-only network", hybrid.network.epochs, "epochs", until="early stop", note=note
    ) as st:
        ann = fit(rx, ry, hybrid.network, seed, progress=st.update)
    ann_agreement = float(np.mean(ann.act(rx) == ry))
    log.info("ANN-only network on %d states: agreement with the rule %.1f%%", len(ry), 100 * ann_agreement)

    maps = MapSet.build(grids, config.learning.corner_cutting)
    probe = (start, goal) if start is not None and goal is not None else _probe(grids, maps, seed)
    cycle_learning = dataclasses.replace(
        config.learning, episodes=hybrid.episodes_per_cycle, patience=1 << 30, epsilon=hybrid.cycle_epsilon
    )
    cycle_config = dataclasses.replace(config, learning=cycle_learning)
    cycle_net_config = dataclasses.replace(hybrid.network, epochs=hybrid.cycle_epochs)
    records: list[CycleRecord] = []
    calm, last_route = 0, None
    cycles = meter.stage("hybrid", hybrid.max_cycles, "cycles", until="stable")
    for c in range(1, hybrid.max_cycles + 1):
        if left is not None and left <= 0:
            break  # the step budget is spent
        say(f"hybrid cycle {c}")
        before = len(table)
        greedy_before = table.greedy()
        r = train(
            grids,
            cycle_config,
            seed + 1000 * c,
            start=start,
            goal=goal,
            table=table,
            network=net,
            step_budget=left,
        )
        if left is not None:
            left -= r.steps
        x, y = table_dataset(table, config.state.encoder, hybrid.max_states)
        train_idx, held_idx = split(len(y), hybrid.network.holdout, seed)
        # Warm start: the table changed a little, so a few epochs from the last weights suffice.
        net = fit(x[train_idx], y[train_idx], cycle_net_config, seed, net=net)
        model = Model(table, config, network=net, ann=ann)
        route = probe_route(model, grids[0], probe[0], probe[1])
        max_dq = float(r.stats["max_dq"].max()) if r.episodes else 0.0
        same_route = (
            last_route is not None
            and route.success == last_route[0]
            and math.isclose(route.length, last_route[1])
        )
        changes = _policy_changes(greedy_before, table.greedy())
        unchanged = len(table) == before and changes == 0 and same_route
        calm = calm + 1 if unchanged else 0
        last_route = (route.success, route.length)
        records.append(
            CycleRecord(
                cycle=c,
                episodes=r.episodes,
                new_states=len(table) - before,
                max_dq=max_dq,
                policy_changes=changes,
                route_success=route.success,
                route_length=route.length,
                agreement=agreement(net, x, y, train_idx, held_idx).all,
                unchanged=unchanged,
                steps=r.steps,
            )
        )
        log.debug("hybrid cycle %d: %s", c, records[-1])
        cycles.update(c, f"{len(table)} states")
        if calm >= hybrid.stable_cycles:
            break
    stable = calm >= hybrid.stable_cycles
    cycles.close("stable" if stable else "cycle cap reached")
    log.info(
        "hybrid cycles: %d (%s), %d states", len(records), "stable" if stable else "cap reached", len(table)
    )
    meta = {
        "seed": seed,
        "maps": first.maps,
        "training": first.summary(),
        "agreement": {rule: a.to_dict() for rule, a in agreements.items()},
        "cycles": [dataclasses.asdict(rec) for rec in records],
        "network_config": dataclasses.asdict(hybrid.network),
    }
    model = Model(table, config, meta, network=net, ann=ann, hybrid=hybrid)
    return PipelineResult(
        model, first, agreements, ann_agreement, records, stable, probe, majority, optimality
    )


def _states(recent: dict[str, float]) -> str:
    """A Q-learning chunk's figures as a stage note."""
    return f"{int(recent['states'])} states"


#: Label optimality is measured for at most this many distinct training goals (one value
#: iteration each); random goals everywhere on a map would cost one per free cell.
MAX_OPTIMALITY_GOALS = 16


def _label_optimality(first: TrainResult, grids: Sequence[Grid], config: TrainConfig) -> float | None:
    """:func:`~qnav.learn.optimal.label_optimality` of the converged table on its one training
    map, over the training run's (start, goal) pairs; ``None`` where it is not measured."""
    if len(grids) != 1 or max(grids[0].width, grids[0].height) > MAX_SIDE:
        return None
    pairs = sorted({((int(s[0]), int(s[1])), (int(s[3]), int(s[4]))) for s in first.starts})
    if not pairs or len({g for _, g in pairs}) > MAX_OPTIMALITY_GOALS:
        return None
    return label_optimality(first.table, grids[0], pairs, config)

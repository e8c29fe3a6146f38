"""Training presets: a name for a set of choices, applied over a configuration.

A preset overrides fields of the sections ``state`` (:class:`~qnav.learn.state.StateConfig`),
``reward`` (:class:`~qnav.learn.reward.RewardConfig`), ``learning``
(:class:`~qnav.learn.qlearning.QLearningConfig`) and ``hybrid``
(:class:`~qnav.learn.hybrid.HybridConfig`), and may name its own training maps (``maps``:
generated map kinds, :mod:`qnav.world.generators.registry`, used when no map is given). It is
applied after a ``--config`` file and before single command-line flags, so ``qnav train --preset
paper --episodes 300`` is the paper's preset with a smaller cap. The presets are listed in
docs/method.md ("Presets").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from qnav.errors import ArgumentError

# The configurations are imported where a preset is applied: the command line lists the presets
# (``qnav train --help``) without importing the learner.
if TYPE_CHECKING:
    from qnav.learn.hybrid_config import HybridConfig
    from qnav.learn.qlearning import TrainConfig
    from qnav.world.grid import Grid

#: The general preset's distance levels: under 1.5, 3 and 6 cells, then one level for every
#: distance past the window's reach (the two top thresholds are never met on a map).
GENERAL_DISTANCE_EDGES = (1.5, 3.0, 6.0, 1e9, 2e9)


@dataclass(frozen=True)
class Preset:
    """One preset: what it is for, and the fields it sets in each section."""

    description: str
    learning: Mapping[str, Any] = field(default_factory=dict)
    hybrid: Mapping[str, Any] = field(default_factory=dict)
    state: Mapping[str, Any] = field(default_factory=dict)
    reward: Mapping[str, Any] = field(default_factory=dict)
    #: ``(spec, count)``: ``count`` maps of the generated kind ``spec`` ("rooms:40x40"), seeded
    #: from the training seed (:func:`preset_maps`).
    maps: tuple[tuple[str, int], ...] = ()
    #: Run the whole hybrid pipeline (network, cycles) as ``qnav train --hybrid`` does.
    pipeline: bool = False


#: The presets by name.
PRESETS: dict[str, Preset] = {
    "paper": Preset(
        description=(
            "the paper's reading of Section IV: random actions inside the SCP (epsilon 1), episodes "
            "that end at the goal (a step budget of 50 x (width + height) only as a safety net, its "
            "hits counted as timeouts), converged when the table's states have not changed for 3 "
            "episodes in a row; then the network on the converged table and cycles of 15 episodes "
            "until 3 unchanged cycles"
        ),
        # The stop rule: the paper's "converged" read as the table's states unchanged for 3
        # episodes (83 episodes and 1021 states in the paper; 65-118 and 941-1089 here over seeds
        # 0-4). Also requiring no greedy action to change (``policy``) never settles under random
        # exploration: 2206-3319 episodes, 1590-1632 states (docs/measurements.md).
        learning={"epsilon": 1.0, "stop_rule": "states", "patience": 3, "steps_per_side": 50},
        hybrid={"episodes_per_cycle": 15, "stable_cycles": 3},
    ),
    "general": Preset(
        description=(
            "the general-purpose policy (shipped as builtin:general): trained on generated maps of "
            "every kind (random fields of 3 densities and 2 sizes, rooms with doors, mazes of corridor "
            "widths 1-3, corridors, open halls), the ego-near state (window turned with the robot, "
            "the 13 nearest cells, a signed bearing), the path distance as the reward's potential, "
            "goals at most 10 cells away along the free cells, 300,000 episodes and 2 hybrid cycles"
        ),
        # Why each choice: docs/measurements.md ("The general preset").
        state={"encoder": "ego-near", "distance_edges": GENERAL_DISTANCE_EDGES},
        reward={"w_geodesic": 1.0, "w_distance": 0.0, "w_bearing": 0.0, "w_clearance": 0.0, "turn_cost": 0.5},
        learning={
            "episodes": 300_000,
            "stop_rule": "dq",
            "epsilon": 0.2,
            "start_goal": "random",
            "goal_radius": 10.0,
        },
        hybrid={"max_cycles": 2, "stable_cycles": 1},
        pipeline=True,
        maps=(
            ("random:32x32:density=0.1", 3),
            ("random:32x32:density=0.2", 3),
            ("random:32x32:density=0.3", 3),
            ("random:48x48:density=0.15", 2),
            ("random:48x48:density=0.25", 2),
            ("rooms:40x40", 4),
            ("maze:40x40:corridor=1", 2),
            ("maze:40x40:corridor=2", 1),
            ("maze:40x40:corridor=3", 1),
            ("corridors:40x40", 4),
            ("hall:40x40", 4),
        ),
    ),
}


def preset(name: str) -> Preset:
    """The preset called ``name``; an unknown name raises :class:`ArgumentError` listing the known ones."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ArgumentError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None


def apply_preset(
    name: str | None, config: TrainConfig, hybrid: HybridConfig | None = None
) -> tuple[TrainConfig, HybridConfig]:
    """``(config, hybrid)`` with preset ``name``'s fields set (``None``: unchanged; ``hybrid``
    defaults to :class:`HybridConfig`)."""
    from qnav.learn.hybrid_config import HybridConfig

    hybrid = hybrid or HybridConfig()
    if name is None:
        return config, hybrid
    p = preset(name)
    config = dataclasses.replace(
        config,
        state=dataclasses.replace(config.state, **p.state),
        reward=dataclasses.replace(config.reward, **p.reward),
        learning=dataclasses.replace(config.learning, **p.learning),
    )
    return config, dataclasses.replace(hybrid, **p.hybrid)


def preset_maps(name: str, seed: int) -> list[Grid]:
    """The training maps of preset ``name`` for ``seed`` (none if it names none): map ``i`` of
    an entry is generated with seed ``seed * 1_000_003 + 1_009 * entry + i``."""
    from qnav.world.generators.registry import generate_spec

    return [
        generate_spec(spec, seed * 1_000_003 + 1_009 * e + i)
        for e, (spec, count) in enumerate(preset(name).maps)
        for i in range(count)
    ]

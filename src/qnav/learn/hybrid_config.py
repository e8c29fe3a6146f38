"""The settings of the paper's network stage and hybrid cycles (:class:`HybridConfig`).

Kept apart from :mod:`qnav.learn.hybrid` so that model files (:mod:`qnav.learn.model`, which the
pipeline builds) and the TOML configuration (:mod:`qnav.learn.config`) can hold these settings
without importing the pipeline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from qnav.errors import ArgumentError
from qnav.learn.network import NetworkConfig


@dataclass(frozen=True)
class HybridConfig:
    """Settings of the network stage and the hybrid cycles.

    ``cycle_epsilon`` is the exploration of the cycles' episodes: 0 by default, because the paper's
    cycles are guided by the network toward an optimised path, not explored at random. Each cycle
    retrains the network for ``cycle_epochs`` epochs starting from the previous cycle's weights.
    ``max_states`` caps the states the network is fitted on (the most visited ones).
    """

    network: NetworkConfig = field(default_factory=NetworkConfig)
    max_states: int = 20_000
    episodes_per_cycle: int = 15
    cycle_epsilon: float = 0.0
    cycle_epochs: int = 3
    stable_cycles: int = 3
    max_cycles: int = 20
    ann_samples: int = 4000

    def __post_init__(self) -> None:
        if self.max_states < 2:
            raise ArgumentError(f"hybrid config: max_states {self.max_states} must be at least 2")
        if not 0 <= self.cycle_epsilon <= 1:
            raise ArgumentError(f"hybrid config: cycle_epsilon {self.cycle_epsilon} must be in [0, 1]")
        if (
            self.episodes_per_cycle < 1
            or self.cycle_epochs < 1
            or self.stable_cycles < 1
            or self.max_cycles < 1
            or self.ann_samples < 10
        ):
            raise ArgumentError(
                "hybrid config: episodes_per_cycle, cycle_epochs, stable_cycles, max_cycles must be >= 1, "
                "ann_samples >= 10"
            )

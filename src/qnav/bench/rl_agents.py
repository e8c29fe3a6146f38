"""The agents of ``qnav bench rl`` (:mod:`qnav.bench.rl`), trained and turned into rankers for the
shared drive (:mod:`qnav.bench.agent_drive`).

- ``qnav-hybrid``: :func:`qnav.learn.hybrid.train_pipeline` (Q-learning under the SCP, the network,
  the hybrid cycles) with the hybrid planner's probe route, under the environment-step budget
  (the Q-learning and the cycles together stop when it is spent); ranked as the hybrid planner
  ranks (table, else network).
- ``maskable-ppo`` (sb3-contrib), ``ppo`` and ``dqn`` (Stable-Baselines3), default
  hyper-parameters and ``MlpPolicy``, on ``qnav/GridNav-v0`` under the same training
  configuration as qnav's learner (the same 28-value observations), one environment per
  training map, for the budget (SB3 runs whole rollouts, so it may overshoot by less than one:
  ``train_steps`` says what each spent). MaskablePPO sees the SCP's mask while it learns; PPO and
  DQN do not. Ranked by their scores: the policy's logits (PPO, MaskablePPO), Q-values (DQN).

torch runs one thread (a shared 2-core machine; more threads only contend).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qnav.learn.config import RunConfig
from qnav.learn.hybrid import HybridConfig, train_pipeline
from qnav.learn.qlearning import TrainConfig
from qnav.world.grid import Grid

#: The training regimes: ``random`` (qnav's default settings with ``qnav train``'s stopping rule on
#: random fields) and ``general`` (the general preset, the recipe of ``builtin:general``, on its maps).
REGIMES = ("random", "general")


@dataclass
class Trained:
    """A trained agent: what it is (a qnav model or an SB3 model), its steps, seconds and a note."""

    model: Any
    steps: int
    seconds: float
    note: str = ""


def settings(regime: str) -> tuple[TrainConfig, HybridConfig]:
    """qnav's training settings of ``regime``; the SB3 agents' environments use the same
    ``TrainConfig`` (observations and rewards as qnav's learner sees them)."""
    run = RunConfig()
    if regime == "general":
        from qnav.learn.presets import apply_preset

        return apply_preset("general", run.train, run.hybrid)
    learning = dataclasses.replace(run.train.learning, stop_rule="states")  # ``qnav train``'s rule
    return dataclasses.replace(run.train, learning=learning), run.hybrid


def train_qnav(train: Sequence[Grid], regime: str, seed: int, budget: int | None) -> Trained:
    """The whole pipeline on ``train`` under ``budget`` environment steps (``None``: none)."""
    from qnav.planners.pipeline import hybrid_probe

    config, hybrid = settings(regime)
    t0 = time.perf_counter()
    result = train_pipeline(train, config, hybrid, seed, probe_route=hybrid_probe, step_budget=budget)
    seconds = time.perf_counter() - t0
    q = result.training.steps
    cycles = sum(c.steps for c in result.cycles)
    stop = result.training.stop_rule
    note = f"{q:,} Q-learning steps ({stop}) + {len(result.cycles)} cycles, {cycles:,} steps"
    return Trained(result.model, q + cycles, seconds, note)


def train_sb3(agent: str, train: Sequence[Grid], regime: str, steps: int, seed: int) -> Trained:
    """SB3 agent ``agent`` on one ``qnav/GridNav-v0`` per map of ``train`` for ``steps`` steps."""
    import gymnasium as gym
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    import qnav.env  # noqa: F401 (registers qnav/GridNav-v0)

    torch.set_num_threads(1)
    config = settings(regime)[0]
    vec = DummyVecEnv([(lambda g=g: gym.make("qnav/GridNav-v0", map=g, config=config)) for g in train])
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
    return Trained(model, int(model.num_timesteps), time.perf_counter() - t0)


def sb3_scores(agent: str, model: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``scores(observation)``: the 7 action scores of a trained SB3 agent (logits or Q-values)."""
    import torch

    def scores(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            tensor, _ = model.policy.obs_to_tensor(obs)
            if agent == "dqn":
                return model.q_net(tensor)[0].numpy()
            return model.policy.get_distribution(tensor).distribution.logits[0].numpy()

    return scores

"""Gymnasium environments. Importing qnav registers ``qnav/GridNav-v0``; without an import,
``gymnasium.make("qnav:qnav/GridNav-v0")`` imports qnav first (Gymnasium's module prefix)."""

from __future__ import annotations

import gymnasium as gym

from qnav.env.gridnav import GridNavEnv

ENV_ID = "qnav/GridNav-v0"


def register_envs() -> None:
    """Register qnav's environments with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="qnav.env.gridnav:GridNavEnv")


register_envs()

__all__ = ["ENV_ID", "GridNavEnv", "register_envs"]

"""Gymnasium environments. Importing qnav registers ``qnav/GridNav-v0``."""

from __future__ import annotations

import gymnasium as gym

from qnav.env.gridnav import GridNavEnv

ENV_ID = "qnav/GridNav-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="qnav.env.gridnav:GridNavEnv")

__all__ = ["ENV_ID", "GridNavEnv"]

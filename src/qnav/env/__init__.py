"""Gymnasium environments. ``import qnav`` registers ``qnav/GridNav-v0`` (see :mod:`qnav._register`);
``gymnasium.make("qnav:qnav/GridNav-v0")`` imports qnav first (Gymnasium's module prefix)."""

from __future__ import annotations

from qnav._register import ENV_ID, register_envs
from qnav.env.gridnav import GridNavEnv

register_envs()

__all__ = ["ENV_ID", "GridNavEnv", "register_envs"]

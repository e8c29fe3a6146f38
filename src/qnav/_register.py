"""Register qnav's Gymnasium environments on ``import qnav``, cheaply (importing this module registers).

Gymnasium's registry takes an entry-point *string* (``"module:Class"``), so registering imports
neither the environment module nor numba; Gymnasium itself is imported only when it is installed
(``importlib.util.find_spec``). This is what makes ``gymnasium.make("qnav:qnav/GridNav-v0")`` work:
Gymnasium imports ``qnav`` for the ``qnav:`` prefix, then looks the id up in its registry.
"""

from __future__ import annotations

import importlib.util

ENV_ID = "qnav/GridNav-v0"
ENTRY_POINT = "qnav.env.gridnav:GridNavEnv"


def register_envs() -> bool:
    """Register ``qnav/GridNav-v0`` with Gymnasium (idempotent); False when Gymnasium is not installed."""
    if importlib.util.find_spec("gymnasium") is None:
        return False
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=ENTRY_POINT)
    return True


register_envs()

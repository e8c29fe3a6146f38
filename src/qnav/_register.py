"""Register qnav's Gymnasium environments on ``import qnav``, cheaply (importing this module registers).

Gymnasium's registry takes an entry-point *string* (``"module:Class"``), so registering imports
neither the environment module nor numba. Nor does it import Gymnasium: ``import qnav`` stays
free of it (``qnav --help`` starts at once). If Gymnasium is already loaded the id is registered
at once; else a finder on ``sys.meta_path`` registers it the moment Gymnasium is first imported,
whatever the order of a program's imports. This is what makes
``gymnasium.make("qnav:qnav/GridNav-v0")`` work: Gymnasium imports ``qnav`` for the ``qnav:``
prefix, then looks the id up in its registry.
"""

from __future__ import annotations

import contextlib
import importlib.util
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType

ENV_ID = "qnav/GridNav-v0"
ENTRY_POINT = "qnav.env.gridnav:GridNavEnv"


def register_envs() -> bool:
    """Register ``qnav/GridNav-v0`` with Gymnasium (idempotent; imports Gymnasium); False when
    Gymnasium is not installed."""
    if importlib.util.find_spec("gymnasium") is None:
        return False
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=ENTRY_POINT)
    return True


class _RegisterOnImport:
    """A ``sys.meta_path`` finder that, asked for ``gymnasium``, finds it with the other finders
    and has its loader register qnav's environments once the module has run. It takes itself off
    ``sys.meta_path`` at that first request: it acts once."""

    def find_spec(
        self, name: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if name != "gymnasium":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)  # the other finders' answer
        loader = spec.loader if spec is not None else None
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run_module = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            run_module(module)
            del loader.exec_module  # the loader's own method again, for any later use
            register_envs()

        # A loader that takes no attributes leaves it to qnav.env.register_envs() (or `import qnav.env`).
        with contextlib.suppress(AttributeError, TypeError):
            loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def _register_now_or_on_import() -> None:
    """Register now if Gymnasium is loaded, else when it is imported (nothing if it never is)."""
    gym = sys.modules.get("gymnasium")
    if gym is not None and hasattr(gym, "register"):
        register_envs()
    elif "gymnasium" not in sys.modules and not any(isinstance(f, _RegisterOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnImport())


_register_now_or_on_import()

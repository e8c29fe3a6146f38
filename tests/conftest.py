"""Shared test setup: a fresh numba cache per run, hypothesis settings sized for CI, and the
session's trained model.

**A fresh numba cache.** numba caches compiled functions and does not notice when a helper it
inlined from another file changed, so a cache kept between runs can run stale code. Unless
``NUMBA_CACHE_DIR`` is already set (``make test`` sets its own), this file points it at a new
temporary folder before anything imports numba, and removes the folder when the run ends. Every
run therefore compiles once (subprocesses and worker processes inherit the variable and share
the folder).

**Slow tests.** A test that takes seconds (the demo, whole benchmark suites, Ray, the scaling
bench, anything over ~5 s on a 2-core machine) carries ``@pytest.mark.slow`` itself (the marker
is registered in ``pyproject.toml``), so ``pytest -m "not slow"`` is the fast inner loop and
``pytest`` or ``make test`` runs everything. To find new slow tests:
``pytest -p no:cacheprovider --durations=40`` on a full run.
"""

from __future__ import annotations

import os
import shutil
import tempfile

_OWN_NUMBA_CACHE = None if os.environ.get("NUMBA_CACHE_DIR") else tempfile.mkdtemp(prefix="qnav-numba-")
if _OWN_NUMBA_CACHE is not None:
    os.environ["NUMBA_CACHE_DIR"] = _OWN_NUMBA_CACHE

import pytest  # noqa: E402  (after the cache is chosen: nothing above may import numba)
from hypothesis import HealthCheck, settings  # noqa: E402

from qnav.learn.model import Model  # noqa: E402
from qnav.learn.qlearning import QLearningConfig, TrainConfig  # noqa: E402
from qnav.planners.pipeline import HybridConfig, run_pipeline  # noqa: E402
from qnav.world.load import load_map  # noqa: E402


def pytest_unconfigure(config: pytest.Config) -> None:
    if _OWN_NUMBA_CACHE is not None:
        shutil.rmtree(_OWN_NUMBA_CACHE, ignore_errors=True)


settings.register_profile(
    "qnav", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("qnav")


@pytest.fixture(scope="session")
def paper_model() -> Model:
    """A small model, trained once per test run: random starts and goals on the paper map, two
    short hybrid cycles (the table, the hybrid's network and the ANN-only network). Test modules
    take a deep copy, so none sees another's changes."""
    config = TrainConfig(learning=QLearningConfig(episodes=2000, start_goal="random"))
    hybrid = HybridConfig(max_cycles=2, ann_samples=2000)
    return run_pipeline(load_map("builtin:paper-20x20"), config, hybrid, seed=0).model

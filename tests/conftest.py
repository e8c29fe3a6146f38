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

**In parallel.** ``make test`` runs the tests in worker processes (pytest-xdist, ``-n 2 --dist
worksteal``): each worker starts on its own run of the tests in collection order and, when it
runs out, takes half of what another has left, so a file's tests may be split between workers
(a module fixture is then built once on each) and which tests share a process changes from run to
run. The workers inherit the controller's ``NUMBA_CACHE_DIR`` and share that one cache (numba
writes its cache files whole, by rename). Nothing may therefore depend on what an earlier test
left in the process: a test that leaves a pyplot figure open fails itself (below), instead of
failing whichever test happens to count pyplot's figures next.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

_OWN_NUMBA_CACHE = None if os.environ.get("NUMBA_CACHE_DIR") else tempfile.mkdtemp(prefix="qnav-numba-")
if _OWN_NUMBA_CACHE is not None:
    os.environ["NUMBA_CACHE_DIR"] = _OWN_NUMBA_CACHE
# The run's cache is "fresh" when it is still empty as the run starts (decided once, before any
# worker starts: the workers inherit the variable); see ``fresh_numba_cache`` below.
_FRESH = "QNAV_TEST_FRESH_NUMBA_CACHE"
if _FRESH not in os.environ and "PYTEST_XDIST_WORKER" not in os.environ:
    _cache = os.environ["NUMBA_CACHE_DIR"]
    os.environ[_FRESH] = _cache if not os.path.isdir(_cache) or not os.listdir(_cache) else ""

import pytest  # noqa: E402  (after the cache is chosen: nothing above may import numba)
from hypothesis import HealthCheck, settings  # noqa: E402

from qnav.learn.model import Model, load_model, save_model  # noqa: E402
from qnav.learn.qlearning import QLearningConfig, TrainConfig  # noqa: E402
from qnav.planners.pipeline import HybridConfig, run_pipeline  # noqa: E402
from qnav.world.load import load_map  # noqa: E402


def pytest_unconfigure(config: pytest.Config) -> None:
    if _OWN_NUMBA_CACHE is not None:
        shutil.rmtree(_OWN_NUMBA_CACHE, ignore_errors=True)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked ``fills_numba_cache`` go first (every worker reorders alike, so the first one
    opens the first worker's share of the run)."""
    items.sort(key=lambda item: item.get_closest_marker("fills_numba_cache") is None)  # stable


_tests_begun = 0


@pytest.hookimpl(tryfirst=True)  # before the fixtures are set up
def pytest_runtest_setup(item: pytest.Item) -> None:
    global _tests_begun
    _tests_begun += 1


@pytest.fixture
def fresh_numba_cache(tmp_path: Path) -> Path:
    """An empty numba cache for a test whose real processes must compile from nothing (mark the
    test ``fills_numba_cache``). When the run's own cache was empty as the run began and this is
    the first test of its process, that is the run's cache: what the test compiles, the rest of
    the run then finds (instead of compiling every kernel twice). Another worker may be writing
    into it meanwhile, but its first kernel takes seconds to compile, longer than the test's
    first process takes to look its kernels up. Otherwise, a new empty folder."""
    shared = os.environ.get(_FRESH, "")
    if _tests_begun == 1 and shared and shared == os.environ.get("NUMBA_CACHE_DIR"):
        return Path(shared)
    return tmp_path / "numba-cache"


@pytest.fixture(autouse=True)
def _no_pyplot_figure_left_open() -> Iterator[None]:
    """Fail the test that leaves a pyplot figure open (qnav's figures never go through pyplot's
    registry), then close what it left, so the leak is reported where it happens and not by a
    later test that counts ``plt.get_fignums()``."""
    plt = sys.modules.get("matplotlib.pyplot")  # never imported here: importing it is a test's business
    before = set(plt.get_fignums()) if plt is not None else set()
    yield
    plt = sys.modules.get("matplotlib.pyplot")
    left = sorted(set(plt.get_fignums()) - before) if plt is not None else []
    if left:
        for num in left:
            plt.close(num)
        pytest.fail(f"the test left pyplot figure(s) {left} open", pytrace=False)


settings.register_profile(
    "qnav", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("qnav")


def _train_paper_model() -> Model:
    config = TrainConfig(learning=QLearningConfig(episodes=2000, start_goal="random"))
    hybrid = HybridConfig(max_cycles=2, ann_samples=2000)
    return run_pipeline(load_map("builtin:paper-20x20"), config, hybrid, seed=0).model


@pytest.fixture(scope="session")
def paper_model(tmp_path_factory: pytest.TempPathFactory) -> Model:
    """A small model, trained once per test run: random starts and goals on the paper map, two
    short hybrid cycles (the table, the hybrid's network and the ANN-only network). Test modules
    take a deep copy, so none sees another's changes.

    The first process to ask trains and saves it in the run's temporary folder (under
    pytest-xdist, the folder above the workers' own, which they share; a lock makes the others
    wait), and every process loads that file, the one that trained it too: the workers test the
    same model and the run trains it once."""
    base = tmp_path_factory.getbasetemp()
    path = (base.parent if "PYTEST_XDIST_WORKER" in os.environ else base) / "paper-model.npz"
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not path.exists():
            save_model(_train_paper_model(), path)
    return load_model(path)

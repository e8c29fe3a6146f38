"""Shared test setup: a fresh numba cache per run, the ``slow`` marks, hypothesis settings sized
for CI, and the session's trained model.

**A fresh numba cache.** numba caches compiled functions and does not notice when a helper it
inlined from another file changed, so a cache kept between runs can run stale code. Unless
``NUMBA_CACHE_DIR`` is already set (``make test`` sets its own), this file points it at a new
temporary folder before anything imports numba, and removes the folder when the run ends. Every
run therefore compiles once (subprocesses and worker processes inherit the variable and share
the folder).

**Slow tests.** :data:`SLOW` lists, by id relative to ``tests/``, the tests that take seconds
each (the demo, whole benchmark suites, Ray, the scaling bench, anything over ~5 s on a 2-core
machine). :func:`pytest_collection_modifyitems` marks them ``slow`` (the marker is registered in
``pyproject.toml``), so ``pytest -m "not slow"`` is the fast inner loop and ``pytest`` or
``make test`` runs everything. An id is ``folder/test_module.py`` (every test in it) or
``folder/test_module.py::test_name`` (every parametrisation of that test).
``tests/test_slow_marks.py`` checks that every id still names a test, so a renamed or moved test
is not silently dropped from the list. To find new slow tests:
``pytest -p no:cacheprovider --durations=40`` on a full run.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

_OWN_NUMBA_CACHE = None if os.environ.get("NUMBA_CACHE_DIR") else tempfile.mkdtemp(prefix="qnav-numba-")
if _OWN_NUMBA_CACHE is not None:
    os.environ["NUMBA_CACHE_DIR"] = _OWN_NUMBA_CACHE

import pytest  # noqa: E402  (after the cache is chosen: nothing above may import numba)
from hypothesis import HealthCheck, settings  # noqa: E402

from qnav.learn.model import Model  # noqa: E402
from qnav.learn.qlearning import QLearningConfig, TrainConfig  # noqa: E402
from qnav.planners.pipeline import HybridConfig, run_pipeline  # noqa: E402
from qnav.world.load import load_map  # noqa: E402

TESTS = Path(__file__).resolve().parent

#: Tests marked ``slow``: ``folder/test_module.py`` or ``folder/test_module.py::test_name``, with
#: the time each took on a full run (2 cores, fresh cache).
SLOW: tuple[str, ...] = (
    "learn/test_builtin_model.py::test_the_recipe_gives_the_shipped_model_back",
    "learn/test_geodesic.py",
    "learn/test_ego_encoder.py::test_ego_near_keeps_13_cells_and_has_fewer_states",
    # the demo, end to end (14-28 s each)
    "cli/test_commands.py::test_the_default_demo_meets_its_promises",
    "cli/test_commands.py::test_demo_runs_again_into_its_own_folder_with_the_same_figures",
    "cli/test_commands.py::test_demo_refuses_a_folder_it_did_not_make",
    "cli/test_commands.py::test_demo_into_an_empty_existing_folder",
    "cli/test_commands.py::test_demo_on_a_map_without_a_stored_start_and_goal",
    # whole benchmark suites: the smoke suite on every backend, Ray included (2-13 s each)
    "bench/test_suite.py::test_smoke_suite_writes_a_tidy_table_summary_and_figures",
    "bench/test_suite.py::test_a_rerun_skips_every_finished_job",
    "bench/test_suite.py::test_an_interrupted_run_resumes_only_the_missing_jobs",
    "bench/test_suite.py::test_a_failing_job_is_recorded_and_the_others_go_on",
    "bench/test_suite.py::test_the_cli_runs_a_suite_file_and_prints_its_table",
    "bench/test_suite.py::test_files_of_jobs_the_suite_no_longer_has_are_left_out",
    "bench/test_suite.py::test_the_process_pool_and_in_process_runs_give_the_same_table",
    "bench/test_suite.py::test_ray_runs_the_same_jobs_with_the_same_table",
    "cli/test_progress_cli.py::test_a_resumed_suite_counts_only_the_jobs_left",
    "bench/test_suite_moving.py::test_a_suite_with_moving_obstacles_runs_every_robot_on_the_same_schedules",
    # the scaling bench, 16x16 and 32x32 (17 s for the module's run, 5 s for the CLI's)
    "bench/test_scaling.py::test_tiny_run_is_sane",
    "bench/test_scaling.py::test_cli_writes_png_and_json",
    # a model of its own, trained with corner cutting (5 s)
    "evaluate/test_moving.py::test_with_corner_cutting_no_robot_beats_the_static_reference",
    # hostile inputs run as real processes: a second training, kill -9 of a suite, big-map demos (7-60 s)
    "cli/test_outputs_hostile.py::test_the_loser_of_two_trainings_into_one_out_is_told_at_once",
    "bench/test_suite_hostile.py::test_kill_9_of_a_suite_leaves_no_worker_or_resource_tracker",
    "report/test_demo_bounds.py",
    # the rl extra: MaskablePPO trained on gym.make(...) (6 s), and qnav bench rl --quick (1-2 min)
    "env/test_gridnav_users.py::test_maskable_ppo_trains_on_gym_make_with_no_wrapper",
    "bench/test_rl.py::test_quick_run_trains_and_judges_every_agent",
)


def slow_id(item: pytest.Item) -> tuple[str, str]:
    """The ids an item answers to in :data:`SLOW`: its module's and its test function's."""
    module = item.path.resolve().relative_to(TESTS).as_posix()
    name = getattr(item, "originalname", item.name)
    return module, f"{module}::{name}"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    slow = set(SLOW)
    for item in items:
        if slow.intersection(slow_id(item)):
            item.add_marker(pytest.mark.slow)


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

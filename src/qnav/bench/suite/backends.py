"""Where jobs run: in this process, in a local process pool, or on a Ray cluster.

Every backend takes the same jobs and yields ``(key, record)`` in completion order; a job that
raises yields an error record instead (its error and a short traceback), so one job's fault is
recorded and the others go on. Jobs are pure, so every backend gives the same records.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from qnav.bench.suite.schema import MapSpec, Regime
from qnav.errors import ArgumentError

BACKENDS = ("local", "serial", "ray")

#: ``job(spec, regime, seed, planners) -> record``, as :func:`qnav.bench.suite.job.run_job`.
Job = Callable[[MapSpec, Regime, int, Sequence[str]], dict[str, Any]]
#: One job to run: its key, map, regime and seed.
Todo = tuple[str, MapSpec, Regime, int]
Results = Iterator[tuple[str, dict[str, Any]]]


def error_record(spec: MapSpec, regime: Regime, seed: int, exc: BaseException) -> dict[str, Any]:
    """The record of a job that raised ``exc``."""
    return {
        "status": "error",
        "map": spec.label,
        "regime": regime.name,
        "seed": seed,
        "error": f"{type(exc).__name__}: {exc}",
        "traceback": "".join(traceback.format_exception(exc, limit=5)),
    }


def run_jobs(
    todo: Sequence[Todo],
    planners: Sequence[str],
    job: Job,
    backend: str,
    workers: int | None = None,
    address: str | None = None,
    settings: dict[str, dict[str, Any]] | None = None,
) -> Results:
    """Run the jobs on ``backend`` (one of :data:`BACKENDS`); ``workers``: processes of the local
    pool (default one per core, at most one per job) or CPUs of a local Ray; ``address``: a Ray
    cluster (default: start a local one). ``settings`` (the suite's per-planner settings) goes to
    every job as ``settings=`` when there are any."""
    if settings:
        job = _Configured(job, settings)
    if backend == "serial" or not todo:
        return _serial(todo, planners, job)
    if backend == "local":
        return _local(todo, planners, job, workers)
    if backend == "ray":
        return _ray(todo, planners, job, workers, address)
    raise ArgumentError(f"--backend: {backend!r} is not one of {', '.join(BACKENDS)}")


class _Configured:
    """``job`` with the suite's planner ``settings`` bound (a picklable object, not a closure, so
    a process pool can send it)."""

    def __init__(self, job: Job, settings: dict[str, dict[str, Any]]) -> None:
        self.job, self.settings = job, settings

    def __call__(self, spec: MapSpec, regime: Regime, seed: int, planners: Sequence[str]) -> dict[str, Any]:
        return self.job(spec, regime, seed, planners, settings=self.settings)  # type: ignore[call-arg]


def _call(job: Job, spec: MapSpec, regime: Regime, seed: int, planners: Sequence[str]) -> dict[str, Any]:
    return job(spec, regime, seed, planners)


def _serial(todo: Sequence[Todo], planners: Sequence[str], job: Job) -> Results:
    for key, spec, regime, seed in todo:
        try:
            yield key, job(spec, regime, seed, planners)
        except Exception as exc:  # one job's fault is recorded; the others go on
            yield key, error_record(spec, regime, seed, exc)


#: Seconds between a worker's checks that its parent is still alive.
PARENT_POLL_SECONDS = 0.5
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def end_with_parent(parent: int) -> None:
    """Make this (worker) process end when the process ``parent`` dies, even by ``kill -9``
    (which runs no clean-up): on Linux the kernel sends SIGKILL on the parent's death
    (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread polls the parent's pid and exits
    when the process is re-parented. A pool's initializer."""
    import os
    import signal
    import sys
    import threading
    import time

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - the thread below still works
            pass
    if os.getppid() != parent:  # it died before the line above took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_SECONDS)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="qnav-parent-watch", daemon=True).start()


def _local(todo: Sequence[Todo], planners: Sequence[str], job: Job, workers: int | None) -> Results:
    import concurrent.futures as cf
    import multiprocessing
    import os

    n = workers or min(len(todo), os.cpu_count() or 1)
    # spawn, not fork: numba and BLAS threads do not survive a fork cleanly.
    # Workers watch this process, so a killed run leaves none behind (and with them ends the
    # resource tracker, whose pipe they hold).
    with cf.ProcessPoolExecutor(
        n,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=end_with_parent,
        initargs=(os.getpid(),),
    ) as pool:
        futures = {
            pool.submit(job, spec, regime, seed, planners): (key, spec, regime, seed)
            for key, spec, regime, seed in todo
        }
        for fut in cf.as_completed(futures):
            key, spec, regime, seed = futures[fut]
            try:
                yield key, fut.result()
            except Exception as exc:
                yield key, error_record(spec, regime, seed, exc)


def _ray(
    todo: Sequence[Todo], planners: Sequence[str], job: Job, workers: int | None, address: str | None
) -> Results:
    try:
        import ray
    except ImportError:
        raise ArgumentError("--backend ray needs ray: pip install 'qnav[distributed]'") from None
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            num_cpus=workers if address is None else None,
            include_dashboard=False,
            log_to_driver=False,
            ignore_reinit_error=True,
        )
    try:
        remote = ray.remote(_call)  # a plain function: Ray takes no callable object
        refs = {
            remote.remote(job, spec, regime, seed, planners): (key, spec, regime, seed)
            for key, spec, regime, seed in todo
        }
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            key, spec, regime, seed = refs[done[0]]
            try:
                yield key, ray.get(done[0])
            except Exception as exc:
                yield key, error_record(spec, regime, seed, exc)
    finally:
        if started:
            ray.shutdown()

"""Running a suite: the jobs not finished in the results folder, on a backend, then the tables.

:func:`run_suite` writes ``results.csv`` (tidy, one row per plan) and ``summary.json``, both rebuilt
from the job files, and returns a :class:`SuiteRun` holding what the suite's figures need (the
summary and the job records); the figures are drawn by :func:`qnav.report.suite.draw_suite_figures`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from qnav.bench.stats import summarise
from qnav.bench.suite.backends import BACKENDS, Job, Todo, run_jobs
from qnav.bench.suite.job import run_job
from qnav.bench.suite.manifest import claim_results_folder
from qnav.bench.suite.rows import csv_text
from qnav.bench.suite.schema import Suite
from qnav.bench.suite.store import collect_rows, is_finished, job_key, load_records, save_job
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text
from qnav.fileio.writing import atomic_write_bytes, claim_folder
from qnav.progress import Meter

log = logging.getLogger(__name__)


@dataclass
class SuiteRun:
    """What a run of a suite did: the jobs it ran now, skipped as finished, and that failed; and
    what it left in ``out``: the ``summary`` (as ``summary.json``) and every job ``record`` of the
    suite there, finished or failed."""

    suite: Suite
    out: Path
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    records: list[dict[str, Any]] = field(default_factory=list)


def run_suite(
    suite: Suite,
    out: Path,
    progress: Callable[[str], None] | None = None,
    job: Job = run_job,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    force: bool = False,
    meter: Meter | None = None,
) -> SuiteRun:
    """Run every job of ``suite`` not finished in ``out``, then rebuild ``results.csv`` and
    ``summary.json``.

    ``backend``: ``"local"`` (a process pool of ``workers`` processes, default one per core),
    ``"serial"`` (in this process) or ``"ray"`` (a Ray cluster at ``address``, or a local Ray
    with ``workers`` CPUs). Jobs are pure, so every backend gives the same keys and results.
    ``progress`` is called with each job's key as it finishes; ``meter`` counts the jobs left to
    run (a resumed run says once how many were done before and counts only the others).

    The folder is locked for the run (a second run into it is refused at once) and must be this
    suite's (:func:`~qnav.bench.suite.manifest.claim_results_folder`; ``force`` takes over
    another suite's folder). Damaged job files are run again.
    """
    if backend not in BACKENDS:
        raise ArgumentError(f"--backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    out = Path(out)
    with claim_folder(out, "--out"):
        claim_results_folder(out, suite, force)
        return _run(suite, out, progress, job, backend, (workers, address), meter or Meter())


def _run(
    suite: Suite,
    out: Path,
    progress: Callable[[str], None] | None,
    job: Job,
    backend: str,
    where: tuple[int | None, str | None],
    meter: Meter,
) -> SuiteRun:
    jobs_dir = out / "jobs"
    jobs_dir.mkdir(parents=True, exist_ok=True)
    run = SuiteRun(suite, out)
    todo: list[Todo] = []
    for spec, regime, seed in suite.jobs():
        key = job_key(spec, regime, seed)
        if is_finished(jobs_dir, key):
            run.skipped.append(key)
        else:
            todo.append((key, spec, regime, seed))
    if run.skipped:
        meter.say(f"suite {suite.name}: {len(run.skipped)} done before, {len(todo)} to run")
    log.info(
        "suite %s: %d jobs, %d done before, %d to run on %s",
        suite.name,
        len(run.skipped) + len(todo),
        len(run.skipped),
        len(todo),
        backend,
    )
    with meter.stage(f"suite {suite.name}", len(todo), "jobs") as stage:
        for key, record in run_jobs(todo, suite.planners, job, backend, *where, suite.settings):
            if progress:
                progress(key)
            if record.get("status") == "done":
                run.ran.append(key)
                log.debug("job %s done", key)
            else:
                run.failed[key] = record["error"]
                log.warning("job %s failed: %s", key, record["error"])
            save_job(jobs_dir, key, record)
            stage.advance(1, key[:40])
    order = {key: i for i, (key, *_rest) in enumerate(todo)}
    run.ran.sort(key=order.__getitem__)
    rows = collect_rows(out, suite)
    run.records = load_records(out, suite)
    atomic_write_bytes(out / "results.csv", csv_text(rows).encode(), force=True)
    run.summary = summarise(suite, rows, run.records)
    atomic_write_bytes(out / "summary.json", (json_text(run.summary, indent=2) + "\n").encode(), force=True)
    log.info("suite %s: %d run, %d failed; results in %s", suite.name, len(run.ran), len(run.failed), out)
    return run

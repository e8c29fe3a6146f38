"""Where a suite run keeps its jobs: a key per job, one CSV and one JSON record per finished job
in ``OUT/jobs/``, and the tables rebuilt from them.

A job's key is its map, regime and seed, readable, plus a digest of their full settings, so that
editing a suite never reuses a result made under the old ones. A finished job's rows are written
atomically to ``jobs/KEY.csv``, then its record to ``jobs/KEY.json``: the record's presence (with
``status = "done"``) marks the job finished, so a killed run resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from qnav.bench.suite.rows import csv_text, read_rows
from qnav.bench.suite.schema import MapSpec, Regime, Suite
from qnav.fileio import atomic_write_bytes


def job_key(spec: MapSpec, regime: Regime, seed: int) -> str:
    """A file-safe key of a job: ``LABEL__REGIME__sSEED-DIGEST`` (8 hex digits of SHA-1 over the
    map's and regime's settings and the seed)."""
    fields = dataclasses.asdict(spec)
    if spec.obstacles is None:  # absent, not null: the keys of suites without obstacles stay as they were
        del fields["obstacles"]
    training = dataclasses.asdict(regime)
    if regime.preset is None:  # the same: absent, not null
        del training["preset"]
    settings = json.dumps([fields, training, seed], sort_keys=True)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in f"{spec.label}__{regime.name}__s{seed}")
    return f"{safe}-{hashlib.sha1(settings.encode()).hexdigest()[:8]}"


def suite_keys(suite: Suite) -> list[str]:
    """The job keys of ``suite``, in run order."""
    return [job_key(m, r, s) for m, r, s in suite.jobs()]


def is_finished(jobs_dir: Path, key: str) -> bool:
    """Whether ``jobs_dir`` holds a finished record of ``key`` (a damaged record is not)."""
    path = jobs_dir / f"{key}.json"
    if not path.exists():
        return False
    try:
        return json.loads(path.read_text()).get("status") == "done"
    except (OSError, ValueError):
        return False


def save_job(jobs_dir: Path, key: str, record: dict[str, Any]) -> None:
    """Write a job's outcome: a finished job's rows (popped from ``record``) to ``KEY.csv``, then
    the record to ``KEY.json``, last, since its presence marks the job finished."""
    if record.get("status") == "done":
        atomic_write_bytes(jobs_dir / f"{key}.csv", csv_text(record.pop("rows")).encode(), force=True)
    atomic_write_bytes(jobs_dir / f"{key}.json", (json.dumps(record) + "\n").encode(), force=True)


def load_records(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The records of ``suite``'s jobs in ``out/jobs``, finished or failed. Files of other jobs
    (say, from before the suite was edited) are left out."""
    records = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.json"
        try:
            records.append(json.loads(p.read_text()))
        except (OSError, ValueError):
            continue
    return records


def collect_rows(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The result rows of ``suite``'s finished jobs in ``out``, with numbers parsed."""
    rows = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.csv"
        if p.is_file():
            rows.extend(read_rows(p))
    return rows

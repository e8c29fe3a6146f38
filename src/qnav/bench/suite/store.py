"""Where a suite run keeps its jobs: a key per job, one CSV and one JSON record per finished job
in ``OUT/jobs/``, and the tables rebuilt from them.

A job's key is its map, regime and seed, readable, plus a digest of their full settings, so that
editing a suite never reuses a result made under the old ones. A finished job's rows are written
atomically to ``jobs/KEY.csv``, then its record to ``jobs/KEY.json``: the record's presence (with
``status = "done"``) marks the job finished, so a killed run resumes where it stopped.

A record also keeps the digest of the qnav code that made it (:func:`code_identity`: every
source file and shipped model of the package). A job made by other code, say before an upgrade
that changed a default or the shipped model, is not finished: a resumed run makes it again rather
than mixing results of two versions of qnav.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import hashlib
import io
import json
from pathlib import Path
from typing import Any

from qnav.bench.suite.rows import csv_text, read_rows
from qnav.bench.suite.schema import MapSpec, Regime, Suite
from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes

#: Map settings added after suites kept manifests: left out of a key and of the suite's identity
#: (:func:`~qnav.bench.suite.manifest.suite_identity`) when unset.
SINCE_MANIFEST = ("known", "sense_radius")
#: Map and regime settings added after the first suites: left out of a key when unset.
_LATER_MAP = ("obstacles", "generate", *SINCE_MANIFEST)
_LATER_REGIME = ("preset", "model")


def _set(settings: dict[str, object], later: tuple[str, ...]) -> dict[str, object]:
    return {k: v for k, v in settings.items() if v is not None or k not in later}


def job_key(spec: MapSpec, regime: Regime, seed: int) -> str:
    """A file-safe key of a job: ``LABEL__REGIME__sSEED-DIGEST`` (8 hex digits of SHA-1 over the
    map's and regime's settings and the seed)."""
    # A setting added after a suite was first run is absent, not null, when unset, so the keys of
    # suites that do not use it stay as they were (and their result folders resume).
    fields = _set(dataclasses.asdict(spec), _LATER_MAP)
    training = _set(dataclasses.asdict(regime), _LATER_REGIME)
    settings = json.dumps([fields, training, seed], sort_keys=True)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in f"{spec.label}__{regime.name}__s{seed}")
    return f"{safe}-{hashlib.sha1(settings.encode()).hexdigest()[:8]}"


def suite_keys(suite: Suite) -> list[str]:
    """The job keys of ``suite``, in run order."""
    return [job_key(m, r, s) for m, r, s in suite.jobs()]


#: The record's field holding the SHA-1 of its job's CSV (so a damaged CSV is found and re-run).
ROWS_DIGEST = "rows_sha1"


def rows_intact(path: Path, digest: str | None) -> bool:
    """Whether the job CSV ``path`` is whole: its SHA-1 is ``digest`` (records written since the
    digest was kept), or, for older records, every line has the header's fields and every cell
    parses."""
    try:
        if not path.is_file():
            return False
        data = path.read_bytes()
        if digest is not None:
            return hashlib.sha1(data).hexdigest() == digest
        text = data.decode("utf-8")
        if not text.endswith("\n"):
            return False
        lines = list(csv.reader(io.StringIO(text)))
        if not lines or any(len(line) != len(lines[0]) for line in lines):
            return False
        read_rows(path)
    except (OSError, ValueError, TypeError, UnicodeDecodeError, csv.Error):
        return False
    return True


#: The record's field holding the :func:`code_identity` of the code that made it.
CODE_DIGEST = "code_sha1"


@functools.cache
def code_identity() -> str:
    """SHA-1 (12 hex digits) over every ``.py`` file and shipped model (``.npz``) of the installed
    ``qnav`` package, by path and content: what decides a job's results besides its settings."""
    import qnav

    root = Path(qnav.__file__).parent
    digest = hashlib.sha1()
    for path in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".npz") and p.is_file()):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


def is_finished(jobs_dir: Path, key: str) -> bool:
    """Whether ``jobs_dir`` holds a finished record of ``key``, made by this code
    (:func:`code_identity`), and its whole CSV (a damaged or truncated record or CSV is not
    finished, nor is one other code made, so the job runs again)."""
    path = jobs_dir / f"{key}.json"
    try:
        if not path.is_file():
            return False
        record = json.loads(path.read_text())
        if not isinstance(record, dict) or record.get("status") != "done":
            return False
    except (OSError, ValueError):
        return False
    if record.get(CODE_DIGEST) != code_identity():
        return False
    digest = record.get(ROWS_DIGEST)
    return rows_intact(jobs_dir / f"{key}.csv", digest if isinstance(digest, str) else None)


def save_job(jobs_dir: Path, key: str, record: dict[str, Any]) -> None:
    """Write a job's outcome: a finished job's rows (popped from ``record``) to ``KEY.csv``, then
    the record, with the CSV's digest, to ``KEY.json``, last, since its presence marks the job
    finished."""
    if record.get("status") == "done":
        data = csv_text(record.pop("rows")).encode()
        atomic_write_bytes(jobs_dir / f"{key}.csv", data, force=True)
        record = {**record, ROWS_DIGEST: hashlib.sha1(data).hexdigest(), CODE_DIGEST: code_identity()}
    atomic_write_bytes(jobs_dir / f"{key}.json", (json.dumps(record) + "\n").encode(), force=True)


def load_records(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The records of ``suite``'s jobs in ``out/jobs``, finished or failed. Files of other jobs
    (say, from before the suite was edited) are left out."""
    records = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.json"
        try:
            record = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(record, dict):
            record.pop(ROWS_DIGEST, None)
            record.pop(CODE_DIGEST, None)
            records.append(record)
    return records


def collect_rows(out: Path, suite: Suite) -> list[dict[str, Any]]:
    """The result rows of ``suite``'s finished jobs in ``out``, with numbers parsed."""
    rows = []
    for key in suite_keys(suite):
        p = out / "jobs" / f"{key}.csv"
        if p.is_file():
            try:
                rows.extend(read_rows(p))
            except (ValueError, TypeError, UnicodeDecodeError, csv.Error) as exc:
                raise ArgumentError(
                    f"{p}: damaged job file ({exc}); delete it to run the job again"
                ) from None
    return rows

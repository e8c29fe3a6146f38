"""Which suite a results folder belongs to: ``OUT/suite.json`` names the suite and digests its settings.

A run into a folder another suite (or the same suite with other settings) made would mix two
suites' tables and replace the first one's ``results.csv``, ``summary.json`` and figures, so it
is refused unless forced. A folder from before manifests were kept is adopted if every job file in
it is one of this suite's jobs; otherwise it is refused the same way.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from qnav.bench.suite.schema import Suite
from qnav.bench.suite.store import SINCE_MANIFEST, suite_keys
from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes

MANIFEST = "suite.json"


def suite_identity(suite: Suite) -> dict[str, str]:
    """The suite's name and a SHA-1 (12 hex digits) over everything that decides its results:
    seeds, planners, regimes and maps (not its description or where it was read from)."""
    settings = dataclasses.asdict(suite)
    for cosmetic in ("description", "source"):
        settings.pop(cosmetic, None)
    if not settings.get("settings"):  # absent, not empty, so the digests of suites without any stay
        settings.pop("settings", None)
    for entry in settings["maps"]:  # unset later settings: absent, so old folders stay this suite's
        for key in SINCE_MANIFEST:
            if entry.get(key) is None:
                entry.pop(key, None)
    text = json.dumps(settings, sort_keys=True, default=str)
    return {"name": suite.name, "digest": hashlib.sha1(text.encode()).hexdigest()[:12]}


def _recorded(out: Path) -> dict[str, Any] | None:
    path = out / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = None
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        return {"name": "?", "digest": "a damaged suite.json"}
    return data


def claim_results_folder(out: Path, suite: Suite, force: bool = False) -> None:
    """Refuse ``out`` if it holds another suite's results (unless ``force``), then record this
    suite in it. One line names both suites."""
    mine = suite_identity(suite)
    theirs = _recorded(out)
    if theirs is None and (out / "jobs").is_dir():
        known = {f"{k}.json" for k in suite_keys(suite)}
        foreign = [p.name for p in (out / "jobs").glob("*.json") if p.name not in known]
        if foreign:
            theirs = {
                "name": "?",
                "digest": f"an unrecorded one ({len(foreign)} job files not of this suite)",
            }
    same = theirs is not None and (theirs.get("name"), theirs.get("digest")) == (mine["name"], mine["digest"])
    if theirs is not None and not same and not force:
        raise ArgumentError(
            f"--out: {out} holds the results of suite {theirs.get('name')!r} ({theirs.get('digest')}), "
            f"not of suite {mine['name']!r} ({mine['digest']}); pass --force or pick another folder"
        )
    if not same:
        atomic_write_bytes(out / MANIFEST, (json.dumps(mine, indent=2) + "\n").encode(), force=True)

"""``qnav compile`` fills numba's cache: afterwards a plan by a learned planner compiles nothing
(no notice on stderr), and a second ``qnav compile`` finds every step cached. Real processes
with an empty cache (``fresh_numba_cache``: the run's own when it is still empty), so the first
run really compiles."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from qnav.planners.registry import planner_names


def _qnav(*argv: str, cache: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    command = [sys.executable, "-c", "import sys; from qnav.cli.main import main; sys.exit(main())", *argv]
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=1800)


@pytest.mark.slow
@pytest.mark.fills_numba_cache
def test_compile_fills_the_cache_every_command_then_finds(fresh_numba_cache: Path) -> None:
    cache = fresh_numba_cache
    first = _qnav("compile", cache=cache)
    assert first.returncode == 0, first.stderr
    lines = first.stderr.splitlines()
    assert lines[0].startswith("qnav: compiling its kernels")
    steps = [line for line in lines if line.startswith("qnav compile: [")]
    labels = [*(f"planner {name}" for name in planner_names(static=True)), "training loop"]
    assert [step.split("] ")[1].split(":")[0] for step in steps] == labels
    assert "compiled in" in steps[0]

    plan = _qnav(
        "plan", "--model", "builtin:general", "--planner", "global-local", "--map", "builtin:paper-20x20",
        "--json", cache=cache,
    )  # fmt: skip
    assert plan.returncode == 0, plan.stderr
    assert plan.stderr == ""  # nothing left to compile, so no notice
    assert json.loads(plan.stdout)["success"] is True

    again = _qnav("compile", cache=cache)
    assert again.returncode == 0 and "compiling" not in again.stderr
    assert all("cached" in line for line in again.stderr.splitlines())

"""numba's compilation seen from qnav: the notice on the first compilation, the clock timed
sections leave out, and the per-kernel record. Each check that needs a cold cache runs in a
fresh interpreter with an empty ``NUMBA_CACHE_DIR``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np

from qnav.compiling import compile_record, compile_seconds
from qnav.evaluate.timing import timed_plan
from qnav.planners.result import PlanResult
from qnav.world.grid import Grid

# numba imported only after the clock was asked for, so the import hook must install it; two
# calls of one kernel compile once.
_SCRIPT = """
import json, sys, time
from qnav.compiling import announce_compiling, compile_record, compile_seconds
assert compile_seconds() == 0.0 and "numba" not in sys.modules
done = announce_compiling()
import numba
def twice(x):
    return 2 * x
kernel = numba.njit(twice)
after_import = compile_seconds()
cpu0 = time.process_time()
kernel(3); kernel(4)
cpu = time.process_time() - cpu0
compiled = compile_seconds()
kernel(5)
done()
print(json.dumps([after_import, compiled, compile_seconds(), compile_record(), cpu]))
"""


def _fresh(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def test_the_first_compilation_is_announced_once_and_timed(tmp_path: Path) -> None:
    done = _fresh(_SCRIPT, tmp_path)
    assert done.returncode == 0, done.stderr
    after_import, compiled, end, record, cpu = json.loads(done.stdout)
    assert after_import == 0.0 < compiled == end
    # The record is CPU seconds (LLVM may use more than one thread, so it can pass the wall clock).
    assert list(record) == ["__main__.twice"] and 0 < record["__main__.twice"] <= cpu
    lines = done.stderr.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("qnav: compiling its kernels (first run only")
    assert lines[1] == f"qnav: compiled in {compiled:.1f} s (cached for the next runs)"


def test_no_compilation_no_notice(tmp_path: Path) -> None:
    code = "from qnav.compiling import announce_compiling\nimport numba\nannounce_compiling()()"
    done = _fresh(code, tmp_path)
    assert done.returncode == 0 and done.stderr == ""


class _CompilesAPlan:
    """A planner whose plan compiles a new kernel (as a cold cache would)."""

    name = "compiles"

    def plan(self, grid: Grid, start, goal, heading: int = 0) -> PlanResult:  # type: ignore[no-untyped-def]
        def lengths(a):  # type: ignore[no-untyped-def]
            return a.sum() * 1.5

        length = numba.njit(lengths)(np.arange(4.0))
        return PlanResult(self.name, True, [start, goal], float(length), 0, 0.0)


def test_timed_plan_leaves_compilation_out() -> None:
    grid = Grid(np.ones((3, 3), dtype=bool))
    c0 = compile_seconds()
    result, took = timed_plan(_CompilesAPlan(), grid, (0, 0), (2, 2), 0)
    compiled = compile_seconds() - c0
    assert result.length == 9.0
    # the plan itself is a few microseconds; the compilation it did is tens of milliseconds
    assert compiled > 0 and took < compiled / 10
    assert any(name.endswith("_CompilesAPlan.plan.<locals>.lengths") for name in compile_record())

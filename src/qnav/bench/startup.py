"""How long the command line takes to answer: each command's wall time in a fresh interpreter,
against the peer every Python user knows, ``python -c "import numpy"``, timed in the same run.

A command runs as ``python -m qnav ...`` in a new process (no numba compiling: none of the
commands timed here compiles), the rounds interleaved so a burst of load on a shared machine
hits every command alike; the fastest round counts, as ``timeit`` takes it. The target of
issue 20 is at most 3 times the peer.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import qnav
from qnav.errors import QnavError

#: The commands timed by default: the ones a user types first.
DEFAULT_COMMANDS: tuple[tuple[str, ...], ...] = (
    ("--help",),
    ("maps",),
    ("plan", "--help"),
    ("evaluate", "--help"),
    ("train", "--help"),
    ("bench", "--help"),
)
#: The peer's command line, and as a reader sees it.
PEER = (sys.executable, "-c", "import numpy")
PEER_TEXT = "python -c 'import numpy'"


@dataclass(frozen=True)
class StartupTime:
    """One command's fastest wall time in seconds over the rounds, and its ratio to the peer's."""

    command: str
    seconds: float
    ratio: float


def _wall(argv: Sequence[str], env: dict[str, str]) -> float:
    begin = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    took = time.perf_counter() - begin
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise QnavError(f"bench startup: {' '.join(argv[2:])} exited {done.returncode}: {last}")
    return took


def _this_qnav() -> dict[str, str]:
    """The environment of a timed command: this process's, with this qnav's folder first on the
    path, so the command run is the qnav being measured and not another installed copy."""
    src = str(Path(qnav.__file__).resolve().parents[1])
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": src + (os.pathsep + path if path else "")}


def bench_startup(
    commands: Sequence[Sequence[str]] = DEFAULT_COMMANDS,
    rounds: int = 5,
    progress: Callable[[int], None] | None = None,
) -> tuple[float, list[StartupTime]]:
    """``(peer seconds, one StartupTime per command)``: each of ``commands`` (qnav's arguments)
    and the peer run once per round, in turn, ``rounds`` times; the fastest round of each counts.
    ``progress(round)`` is called after each round."""
    lines = [PEER, *([sys.executable, "-m", "qnav", *c] for c in commands)]
    env = _this_qnav()
    best = [float("inf")] * len(lines)
    for r in range(rounds):
        for i, argv in enumerate(lines):
            best[i] = min(best[i], _wall(argv, env))
        if progress is not None:
            progress(r + 1)
    peer = best[0]
    return peer, [
        StartupTime("qnav " + " ".join(c), s, s / peer) for c, s in zip(commands, best[1:], strict=True)
    ]

"""The demo on big maps runs to the end in bounded memory and writes every file: the 512x512
built-in maze and a 1000x1000 map, each in its own process, its peak resident memory measured."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from qnav.report.demo import OUTPUT_NAMES

ROOT = Path(__file__).resolve().parents[2]
LIMIT_KB = 2 * 1024 * 1024  # 2 GiB
#: Runs the demo as a child and prints its peak resident memory (KiB) and exit code.
MEASURE = (
    "import resource, subprocess, sys\n"
    "argv = [sys.executable, '-m', 'qnav', *sys.argv[1:]]\n"
    "code = subprocess.run(argv, stdout=subprocess.DEVNULL).returncode\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, code)\n"
)


def _big_map(folder: Path) -> Path:
    """A 1000x1000 MovingAI map: open, with walls across it every 100 rows, gaps every 200 columns."""
    rows = []
    for y in range(1000):
        row = ["."] * 1000
        if y % 100 == 50:
            row = ["@" if x % 200 > 20 else "." for x in range(1000)]
        rows.append("".join(row))
    path = folder / "big.map"
    path.write_text("type octile\nheight 1000\nwidth 1000\nmap\n" + "\n".join(rows) + "\n")
    return path


@pytest.mark.slow
@pytest.mark.parametrize("which", ["maze512", "big1000"])
def test_the_demo_on_a_big_map_writes_every_file_in_bounded_memory(tmp_path, which):
    spec = "builtin:maze512-32-9" if which == "maze512" else str(_big_map(tmp_path))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    args = ["demo", "--map", spec, "--out", str(out), "--episodes", "300", "--pairs", "3", "--cycles", "1"]
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, *args], env=env, capture_output=True, text=True, timeout=600
    )
    peak_kb, code = (int(v) for v in done.stdout.split())
    assert code == 0, done.stderr
    assert peak_kb < LIMIT_KB, f"peak {peak_kb / 1024:.0f} MiB"
    for name in OUTPUT_NAMES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    with Image.open(out / "hybrid.gif") as gif:
        assert max(gif.size) <= 1024
    for name in ("paths.png", "curves.png"):
        with Image.open(out / name) as png:
            assert max(png.size) <= 2048
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["map"] and set(metrics["files"]) >= {"model", "hybrid_gif", "paths", "metrics"}

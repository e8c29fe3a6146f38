"""qnav leaves matplotlib's backend to its user: importing any qnav module, or drawing and
saving a figure, neither selects a backend nor leaves a figure open in pyplot."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"

# Every qnav module imported (``__main__`` would run the CLI), then a map drawn and saved.
SCRIPT = """
import json, pkgutil, sys
import matplotlib
{select}
before = matplotlib.get_backend()
import qnav
names = [m.name for m in pkgutil.walk_packages(qnav.__path__, "qnav.") if m.name != "qnav.__main__"]
for name in names:
    __import__(name)
after_import = matplotlib.get_backend()
from qnav.plot.figure import save_figure
from qnav.plot.map_drawing import plot_map
from qnav.world.load import load_map
save_figure(plot_map(load_map("builtin:empty-room")), sys.argv[1])
import matplotlib.pyplot as plt
print(json.dumps({{"before": before, "after_import": after_import, "after_save": matplotlib.get_backend(),
                  "modules": len(names), "figures": plt.get_fignums()}}))
"""


@pytest.mark.parametrize(
    ("select", "env_backend", "backend"),
    [("", "svg", "svg"), ('matplotlib.use("pdf")', None, "pdf")],
    ids=["MPLBACKEND=svg", "matplotlib.use(pdf)"],
)
def test_importing_qnav_and_saving_keeps_the_users_backend(tmp_path, select, env_backend, backend):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    env.pop("MPLBACKEND", None)
    if env_backend:
        env["MPLBACKEND"] = env_backend
    out = tmp_path / "map.png"
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(select=select), str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout.strip().splitlines()[-1])
    assert seen["before"] == backend
    assert seen["after_import"] == backend and seen["after_save"] == backend
    assert seen["modules"] >= 40  # the walk really imported the package
    assert seen["figures"] == []
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_qnav_source_selects_a_backend_or_uses_pyplot():
    """The rule in words, checked on the text: library code never calls ``matplotlib.use`` and
    never imports pyplot (figures come from :func:`qnav.plot.figure.new_figure`)."""
    offenders = [
        str(p.relative_to(SRC))
        for p in (SRC / "qnav").rglob("*.py")
        if any(
            s in line
            for line in p.read_text(encoding="utf-8").splitlines()
            if not line.lstrip().startswith("#")
            for s in ("matplotlib.use(", "import matplotlib.pyplot", "from matplotlib import pyplot")
        )
    ]
    assert offenders == []

"""``qnav bench scaling``: a tiny run gives sane figures, the CLI writes its PNG and JSON, bad
arguments are refused in one line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from qnav.bench.scaling import PLANNERS, ScalingResult, bench_scaling, check_sides, fit_loglog
from qnav.cli.main import main
from qnav.errors import ArgumentError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TINY = ["--sides", "16", "32", "--steps", "5000", "--episodes", "150", "--pairs", "2"]


@pytest.fixture(scope="module")
def tiny() -> ScalingResult:
    return bench_scaling([32, 16, 16], steps=5000, episodes=150, pairs=3, seed=1)


@pytest.mark.slow
def test_tiny_run_is_sane(tiny: ScalingResult) -> None:
    assert tiny.sides == [16, 32]  # sorted, duplicates dropped
    assert [s.side for s in tiny.sizes] == [16, 32]
    for s in tiny.sizes:
        assert s.cells == s.side**2
        assert 0 < s.free_cells <= s.cells
        assert s.steps > 0 and s.steps_per_second > 0
        assert s.peak_mb > 0 and s.states > 0
        assert isinstance(s.converged, bool)
        assert 1 <= s.episodes <= s.episode_cap == 150
        assert s.capped == (not s.converged)
        assert s.converge_distance > 0
        assert [p.planner for p in s.plans] == list(PLANNERS)
        for p in s.plans:
            assert p.seconds_per_plan > 0
            assert 0.0 <= p.success_rate <= 1.0
        assert s.plan("astar") is not None and s.plan("astar").success_rate == 1.0
    for f in tiny.fits:
        assert f.points == 2
        assert math.isfinite(f.slope) and math.isfinite(f.r2), f
    side, cells = tiny.fit("peak_mb", "side"), tiny.fit("peak_mb", "cells")
    assert side is not None and cells is not None
    assert cells.slope == pytest.approx(side.slope / 2)
    json.dumps(tiny.to_dict())  # serialisable as is


def test_fit_recovers_a_power_law() -> None:
    x = np.array([16, 32, 64, 128])
    f = fit_loglog("q", "side", x, 3.0 * x**1.5)
    assert f.slope == pytest.approx(1.5)
    assert f.r2 == pytest.approx(1.0)
    assert f.predict(256) == pytest.approx(3.0 * 256**1.5)
    assert math.isnan(fit_loglog("q", "side", [16, 32], [0.0, -1.0]).slope)  # no usable points


@pytest.mark.parametrize("sides", [[1, 16], [0, 16], [16, 5000], [16], [32, 32]])
def test_bad_sides_refused(sides: list[int]) -> None:
    with pytest.raises(ArgumentError, match="--sides"):
        check_sides(sides)


def _run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_cli_writes_png_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "s.png"
    code, out, err = _run(capsys, "bench", "scaling", *TINY, "--out", png, "--json")
    assert code == 0, err
    assert png.read_bytes().startswith(PNG_SIGNATURE)
    assert f"qnav bench: wrote {png}" in err.splitlines()
    data = json.loads(out)
    assert {"sides", "steps", "episode_cap", "pairs", "seed", "seconds", "sizes", "fits", "out"} <= set(data)
    assert data["sides"] == [16, 32]
    row = data["sizes"][0]
    for key in ("side", "cells", "steps_per_second", "episodes", "converged", "capped", "states", "peak_mb"):
        assert key in row
    assert isinstance(row["converged"], bool)
    assert {p["planner"] for p in row["plans"]} == set(PLANNERS)
    assert {(f["quantity"], f["against"]) for f in data["fits"]} >= {
        ("steps_per_second", "side"),
        ("episodes", "cells"),
        ("plan_seconds_hybrid", "side"),
        ("peak_mb", "side"),
    }

    # The same name again: refused before any work, unless --force.
    code, out, err = _run(capsys, "bench", "scaling", *TINY, "--out", png)
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "--force" in err

    code, out, _ = _run(capsys, "bench", "scaling", *TINY, "--out", png, "--force")
    assert code == 0
    assert out.splitlines()[0].split()[:3] == ["side", "cells", "steps/s"]
    assert "growth exponent" in out and "plan_seconds_astar" in out


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--sides", "1", "16"], "--sides"),
        (["--sides", "0", "16"], "--sides"),
        (["--sides", "16", "8192"], "--sides"),
        (["--sides", "16"], "--sides"),
        (["--steps", "-5"], "--steps"),
        (["--episodes", "0"], "--episodes"),
        (["--pairs", "-1"], "--pairs"),
        (["--seed", "-1"], "--seed"),
        (["--out", "s.jpg"], "--out"),
        (["--sides", "16", "x"], "invalid int"),
    ],
)
def test_cli_refuses_bad_arguments(
    extra: list[str], word: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bench", "scaling", "--out", tmp_path / "s.png", *extra]
    code, out, err = _run(capsys, *argv)
    assert code == 2, err
    assert out == ""
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert word in err
    assert not (tmp_path / "s.png").exists()


def test_fit_is_linregress_with_the_slope_standard_error() -> None:
    x = np.array([16, 32, 64, 128, 256, 512], dtype=float)
    noise = np.exp(np.random.default_rng(5).normal(0.0, 0.1, size=x.size))
    y = 2.0 * x**1.3 * noise
    f = fit_loglog("q", "side", x, y)
    lx, ly = np.log(x), np.log(y)
    slope, intercept = np.polyfit(lx, ly, 1)
    residual = ly - (slope * lx + intercept)
    stderr = math.sqrt(float((residual**2).sum()) / (x.size - 2) / float(((lx - lx.mean()) ** 2).sum()))
    assert f.slope == pytest.approx(slope) and f.intercept == pytest.approx(intercept)
    assert f.slope_stderr == pytest.approx(stderr) and 0 < f.slope_stderr < 0.1
    assert abs(f.slope - 1.3) < 3 * f.slope_stderr  # the true exponent within three errors
    assert math.isfinite(f.intercept_stderr) and 0.9 < f.r2 < 1.0
    by_cells = fit_loglog("q", "cells", x**2, y)
    assert by_cells.slope_stderr == pytest.approx(f.slope_stderr / 2)
    exact = fit_loglog("q", "side", x, 3.0 * x**1.5)
    assert exact.slope_stderr == pytest.approx(0.0, abs=1e-12)
    two = fit_loglog("q", "side", [16, 32], [1.0, 4.0])
    assert two.slope == pytest.approx(2.0) and math.isnan(two.slope_stderr)  # no residual to measure
    flat = fit_loglog("q", "side", x, np.full(x.size, 7.0))
    assert flat.slope == 0.0 and flat.r2 == 1.0 and flat.slope_stderr == 0.0

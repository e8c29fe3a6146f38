"""A results folder under attack: another suite's folder, damaged job files, a second run into
the same folder, a folder under a file, and ``kill -9`` of a running suite (no worker survives)."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qnav.bench.suite import parse_suite, run_job, run_suite
from qnav.bench.suite.manifest import MANIFEST, suite_identity
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.fileio.writing import claim_folder

ROOT = Path(__file__).resolve().parents[2]
TINY = """
name = "{name}"
seeds = [0, 1]
planners = ["astar"]
[[regimes]]
name = "self"
episodes = {episodes}
cycles = 1
epochs = 5
[[maps]]
map = "builtin:empty-room"
pairs = 2
"""


def tiny(name: str = "tiny", episodes: int = 50):  # type: ignore[no-untyped-def]
    return parse_suite(TINY.format(name=name, episodes=episodes))


def fake_job(spec, regime, seed, planners):  # type: ignore[no-untyped-def]
    """The real job (a few episodes on a 16x16 room: well under a second once compiled)."""
    return run_job(spec, regime, seed, planners)


def _table(folder: Path) -> list[dict[str, str]]:
    """results.csv without the timing column (wall time differs from run to run)."""
    with (folder / "results.csv").open() as fh:
        return [{k: v for k, v in r.items() if k != "seconds"} for r in csv.DictReader(fh)]


def test_a_folder_records_its_suite_and_another_suite_is_refused_without_force(tmp_path):
    first = tiny("first")
    run_suite(first, tmp_path, job=fake_job, backend="serial")
    assert json.loads((tmp_path / MANIFEST).read_text()) == suite_identity(first)
    table = (tmp_path / "results.csv").read_text()
    for other in (tiny("second"), tiny("first", episodes=51)):  # another name; the same name, edited
        with pytest.raises(ArgumentError) as err:
            run_suite(other, tmp_path, job=fake_job, backend="serial")
        line = str(err.value)
        assert "\n" not in line and "first" in line and other.name in line and "--force" in line
        assert suite_identity(first)["digest"] in line and suite_identity(other)["digest"] in line
        assert (tmp_path / "results.csv").read_text() == table  # nothing replaced
    forced = run_suite(tiny("second"), tmp_path, job=fake_job, backend="serial", force=True)
    assert len(forced.ran) == 0 and len(forced.skipped) == 2  # same job keys: the jobs are the same
    assert json.loads((tmp_path / MANIFEST).read_text())["name"] == "second"


def test_the_cli_refuses_another_suites_folder_in_one_line(tmp_path, capsys):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(TINY.format(name="a", episodes=50))
    b.write_text(TINY.format(name="b", episodes=60))
    out = tmp_path / "out"
    out.mkdir()
    (out / "jobs").mkdir()
    (out / MANIFEST).write_text(json.dumps(suite_identity(tiny("a"))))
    assert main(["bench", "suite", "--suite", str(b), "--out", str(out), "--backend", "serial"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "'a'" in err and "'b'" in err and "Traceback" not in err
    assert not list((out / "jobs").iterdir())  # refused before any job ran


def test_an_unrecorded_folder_holding_other_jobs_is_refused(tmp_path):
    (tmp_path / "jobs").mkdir()
    (tmp_path / "jobs" / "someone-else__x__s0-12345678.json").write_text('{"status": "done"}')
    with pytest.raises(ArgumentError, match="not of suite 'tiny'"):
        run_suite(tiny(), tmp_path, job=fake_job, backend="serial")


@pytest.mark.parametrize(
    "damage",
    [
        lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),  # truncated mid-line
        lambda p: p.write_bytes(p.read_bytes().split(b"\n")[0] + b"\n"),  # cut at a line: header only
        lambda p: p.write_bytes(b"\xff\xfe garbage"),
        lambda p: p.unlink(),
    ],
)
def test_a_damaged_job_csv_is_run_again_and_the_table_is_identical(tmp_path, damage):
    suite = tiny()
    first = run_suite(suite, tmp_path, job=fake_job, backend="serial")
    table = _table(tmp_path)
    victim = sorted((tmp_path / "jobs").glob("*.csv"))[0]
    damage(victim)
    again = run_suite(suite, tmp_path, job=fake_job, backend="serial")
    assert again.ran == [victim.stem] and len(again.skipped) == len(first.ran) - 1
    assert _table(tmp_path) == table


def test_a_truncated_job_record_is_run_again(tmp_path):
    suite = tiny()
    run_suite(suite, tmp_path, job=fake_job, backend="serial")
    victim = sorted((tmp_path / "jobs").glob("*.json"))[1]
    victim.write_text(victim.read_text()[:10])
    again = run_suite(suite, tmp_path, job=fake_job, backend="serial")
    assert again.ran == [victim.stem]


def test_a_second_run_into_a_held_folder_is_refused_at_once(tmp_path):
    with claim_folder(tmp_path, "--out"), pytest.raises(ArgumentError, match="another qnav process"):
        run_suite(tiny(), tmp_path, job=fake_job, backend="serial")
    run_suite(tiny(), tmp_path, job=fake_job, backend="serial")  # free again once released
    assert not list(tmp_path.glob(".*.lock"))


@pytest.mark.parametrize("where", ["under-a-file", "a-file"])
def test_bench_suite_out_under_or_at_a_file_is_one_line(tmp_path, capsys, where):
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = afile / "s" if where == "under-a-file" else afile
    assert main(["bench", "suite", "--suite", "smoke", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "afile" in err and "Traceback" not in err


def test_huge_pairs_and_counts_are_refused_at_parse():
    with pytest.raises(ArgumentError, match="at most"):
        parse_suite(TINY.format(name="t", episodes=5).replace("pairs = 2", "pairs = 10000000000"))
    with pytest.raises(ArgumentError, match="maximum"):
        parse_suite(TINY.format(name="t", episodes=100_000_000_000))


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid``, from /proc."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie waiting for its (dead) parent's reaper is gone too
        return (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]) != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
@pytest.mark.slow
def test_kill_9_of_a_suite_leaves_no_worker_or_resource_tracker(tmp_path):
    suite = tmp_path / "slow.toml"
    suite.write_text(
        TINY.format(name="slow", episodes=4000).replace("seeds = [0, 1]", "seeds = [0, 1, 2, 3]")
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "qnav", "bench", "suite", "--suite", str(suite), "--out", str(tmp_path / "o"),
         "--workers", "2", "--json"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        kids: set[int] = set()
        while time.monotonic() < deadline and len(kids) < 3:  # two workers and the resource tracker
            time.sleep(0.2)
            kids = _children(proc.pid)
        assert len(kids) >= 3, kids
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        # The resource tracker leaves when its pipe closes; on a loaded machine that took over 8 s.
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.2)
        assert not [k for k in kids if _alive(k)]
    finally:
        for k in _children(proc.pid) | {proc.pid}:
            with contextlib.suppress(ProcessLookupError):
                os.kill(k, signal.SIGKILL)

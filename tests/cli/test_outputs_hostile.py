"""Outputs checked before any work: under a file, a folder in the way, an existing file without
--force, a second writer (told at once, by a real second process), and counts and endpoints
that would train for nothing (refused before training)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qnav.errors import ArgumentError
from qnav.fileio.writing import check_output, claim_folder, claim_outputs, lock_path

ROOT = Path(__file__).resolve().parents[2]
SPLIT = "S..#...\n...#...\n...#..G\n"  # start and goal on two sides of a wall
ROOM = "builtin:empty-room"


def test_claim_outputs_refuses_each_kind_of_bad_output(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for path, word in (
        (afile / "m.npz", "is a file"),
        (afile / "deeper" / "m.npz", "is a file"),
        (tmp_path, "is a folder"),
        (afile, "exists"),
    ):
        with pytest.raises(ArgumentError, match=word) as err:
            claim_outputs([("--out", path)], force=False)
        assert "\n" not in str(err.value) and "--out" in str(err.value)
    claim_outputs([("--out", afile)], force=True).release()  # --force: an existing file may go


def test_an_unwritable_folder_is_refused(tmp_path, monkeypatch):
    locked = tmp_path / "ro"
    locked.mkdir(mode=0o500)
    if os.geteuid() == 0:  # root may write anywhere: the folder reads as unwritable to the check
        import qnav.fileio.writing

        real = os.access
        monkeypatch.setattr(
            qnav.fileio.writing.os, "access", lambda p, mode: False if Path(p) == locked else real(p, mode)
        )
    with pytest.raises(ArgumentError, match="not writable"):
        check_output(locked / "m.npz", False, "--out")


def test_a_second_claim_is_refused_at_once_and_the_lock_goes_with_the_first(tmp_path):
    out = tmp_path / "sub" / "m.npz"
    first = claim_outputs([("--out", out)], force=False)
    assert lock_path(out).is_file() and lock_path(out).read_text().strip() == str(os.getpid())
    with pytest.raises(ArgumentError, match=f"another qnav process \\(pid {os.getpid()}\\)"):
        claim_outputs([("--curves", tmp_path / "c.png"), ("--out", out)], force=False)
    assert not lock_path(tmp_path / "c.png").exists()  # the half-made claim was let go
    first.release()
    assert not lock_path(out).exists()
    with claim_outputs([("--out", out)], force=False):
        pass
    with claim_folder(tmp_path / "f", "--out"), pytest.raises(ArgumentError, match="another"):
        claim_folder(tmp_path / "f", "--out")


def test_train_out_under_a_file_is_refused_before_training(refused, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    start = time.monotonic()
    refused(["train", "--map", ROOM, "--out", afile / "m.npz"], "--out", "afile", "not a folder")
    refused(["train", "--map", ROOM, "--out", tmp_path / "m.npz", "--curves", afile / "c.png"], "--curves")
    assert time.monotonic() - start < 5
    assert not (tmp_path / "m.npz").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--episodes", "100000000000"], ("--episodes", "maximum")),
        (["--random-maps", "100000000000"], ("--random-maps", "maximum")),
        (["--hybrid", "--cycles", "100000000000"], ("--cycles", "maximum")),
    ],
)
def test_train_huge_counts_are_refused_against_a_stated_maximum(refused, tmp_path, argv, words):
    refused(["train", "--map", ROOM, "--out", tmp_path / "m.npz", *argv], *words)


def test_train_huge_episodes_from_a_config_file_are_refused(refused, tmp_path):
    config = tmp_path / "c.toml"
    config.write_text("[learning]\nepisodes = 100000000000\n")
    refused(["train", "--map", ROOM, "--config", config, "--out", tmp_path / "m.npz"], "maximum")


@pytest.mark.parametrize(
    "argv",
    [
        [],  # the map's own S and G
        ["--start-goal", "fixed"],
        ["--start", "0,0", "--goal", "6,2"],
        ["--start", "1,1", "--goal", "5,0", "--start-goal", "fixed"],
    ],
)
def test_train_refuses_a_fixed_start_and_goal_that_are_not_joined(refused, tmp_path, argv):
    split = tmp_path / "split.txt"
    split.write_text(SPLIT)
    line = refused(["train", "--map", split, "--out", tmp_path / "m.npz", "--quiet", *argv], "not joined")
    assert "split" in line
    assert not (tmp_path / "m.npz").exists()


def test_train_with_random_starts_on_a_split_map_still_trains(qnav, tmp_path):
    split = tmp_path / "split.txt"
    split.write_text(SPLIT)
    run = qnav("train", "--map", split, "--start-goal", "random", "--episodes", "20", "--quiet",
               "--out", tmp_path / "m.npz")  # fmt: skip
    assert run.code == 0 and (tmp_path / "m.npz").is_file()
    assert not list(tmp_path.glob(".*.lock"))  # the lock went with the run


@pytest.mark.slow
def test_the_loser_of_two_trainings_into_one_out_is_told_at_once(tmp_path):
    out = tmp_path / "m.npz"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, "-m", "qnav", "train", "--map", "builtin:maze512-32-9", "--start-goal", "random"]
    cmd += ["--quiet", "--out", str(out)]
    # The first trains for minutes: the |dQ| rule does not settle on maze512 with random endpoints
    # (the default `states` rule could end it before the second starts).
    first = subprocess.Popen([*cmd, "--episodes", "3000000", "--stop-rule", "dq"], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not lock_path(out).exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert lock_path(out).exists()
        start = time.monotonic()
        second = subprocess.run(
            [*cmd, "--episodes", "10"], env=env, capture_output=True, text=True, timeout=60
        )
        assert second.returncode == 2 and len(second.stderr.splitlines()) == 1, second.stderr
        assert "another qnav process" in second.stderr and str(first.pid) in second.stderr
        assert time.monotonic() - start < 15 and first.poll() is None
    finally:
        first.kill()
        first.wait()
    assert not out.exists()


def test_demo_refuses_bad_outputs_before_any_work(refused, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    refused(["demo", "--out", afile / "d"], "--out", "afile")
    blocked = tmp_path / "blocked"
    (blocked / "paths.png").mkdir(parents=True)
    refused(["demo", "--out", blocked, "--force"], "paths.png", "folder")
    held = tmp_path / "held"
    with claim_folder(held, "--out"):
        refused(["demo", "--out", held], "another qnav process")
    for option in ("--episodes", "--pairs", "--cycles"):
        refused(["demo", "--out", tmp_path / "n", option, "100000000000"], option, "maximum")
    assert not (tmp_path / "n").exists()


def test_bench_scaling_refuses_an_out_under_a_file(refused, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    refused(["bench", "scaling", "--out", afile / "s.png"], "--out", "afile")

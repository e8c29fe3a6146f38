"""Benchmark suites: parsing, a real run of the shipped smoke suite, resuming, failures, statistics."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from qnav.bench.stats import INTERVAL_MIN, bootstrap_interval, summarise
from qnav.bench.suite import ROW_FIELDS, job_key, load_suite, parse_suite, run_job, run_suite
from qnav.bench.suite.rows import DECISION_FIELDS
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.report.suite import draw_suite_figures


def _refuse(constant: str) -> None:
    raise AssertionError(f"{constant} in JSON: strict readers (jq) refuse it")

PNG = b"\x89PNG\r\n\x1a\n"
#: The columns the learned planners' rows add (no route follower in the smoke suite).
LEARNED_FIELDS = tuple(f for f in DECISION_FIELDS if f != "decided_route")


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("smoke")
    suite = load_suite("smoke")
    run = run_suite(suite, out)
    assert not list(out.glob("*.png"))  # bench writes tables; the figures are drawn above it
    figures = draw_suite_figures(run, out)
    assert [p.name for p in figures] == ["summary.png", "gallery.png", "curves.png"]
    return suite, out, run


def test_shipped_suites_parse():
    for name in ("smoke", "paper", "movingai"):
        suite = load_suite(name)
        assert suite.name == name and suite.jobs()
    paper = load_suite("paper")
    assert [m.map for m in paper.maps] == ["builtin:paper-20x20"]
    assert paper.regimes[0].start_goal == "fixed"
    movingai = load_suite("movingai")
    assert {r.kind for r in movingai.regimes} == {"self", "generated"}
    assert all(m.scen == "builtin" for m in movingai.maps if m.map and "turtlebot3" not in m.map)


@pytest.mark.slow
def test_smoke_suite_writes_a_tidy_table_summary_and_figures(smoke_run):
    suite, out, run = smoke_run
    assert not run.failed and len(run.ran) == len(suite.jobs()) == 8
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == ROW_FIELDS + LEARNED_FIELDS  # who decided the learned planners' steps
    pairs_per_job = {m.label: m.pairs for m in suite.maps}
    expected = sum(pairs_per_job[m.label] * len(suite.planners) for m, _, _ in suite.jobs())
    assert len(rows) == expected
    assert all(int(r["collisions"]) == 0 for r in rows)
    astar = [r for r in rows if r["planner"] == "astar"]
    assert all(r["success"] == "1" and float(r["length_ratio"]) == pytest.approx(1.0) for r in astar)
    for r in rows:  # no planner beats A*
        if r["success"] == "1":
            assert float(r["length"]) >= float(r["astar_length"]) - 1e-9
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_refuse)  # strict JSON
    assert {e["planner"] for e in summary["entries"]} == set(suite.planners)
    for e in summary["entries"]:
        assert 0 <= e["success_rate"] <= 1 and e["seeds"] == 2
        if e["length_ratio_mean"] is not None:
            lo, hi = e["length_ratio_ci"]
            if e["length_ratio_ci_n"] < INTERVAL_MIN:  # two seeds: too few, no interval is made
                assert lo is None and hi is None  # written as null, not NaN
            else:
                assert 0 <= lo <= e["length_ratio_mean"] <= hi
        if e["planner"] != "astar":
            assert e["training_episodes"] == 300
    assert {g["regime"] for g in summary["generalisation"]} == {"generated"}
    for name in ("summary.png", "gallery.png", "curves.png"):
        assert (out / name).read_bytes()[:8] == PNG


@pytest.mark.slow
def test_a_rerun_skips_every_finished_job(smoke_run):
    suite, out, _ = smoke_run
    calls = []

    def job(*args):  # type: ignore[no-untyped-def]
        calls.append(args)
        raise AssertionError("a finished job was run again")

    again = run_suite(suite, out, job=job, backend="serial")
    assert calls == [] and len(again.skipped) == len(suite.jobs()) and not again.ran


@pytest.mark.slow
def test_an_interrupted_run_resumes_only_the_missing_jobs(tmp_path):
    suite = load_suite("smoke")
    done = []

    def interrupted(spec, regime, seed, planners):  # type: ignore[no-untyped-def]
        if len(done) == 3:
            raise KeyboardInterrupt  # as if the run were killed here
        done.append(job_key(spec, regime, seed))
        return run_job(spec, regime, seed, planners)

    with pytest.raises(KeyboardInterrupt):
        run_suite(suite, tmp_path, job=interrupted, backend="serial")
    assert len(list((tmp_path / "jobs").glob("*.json"))) == 3
    resumed = []

    def counting(spec, regime, seed, planners):  # type: ignore[no-untyped-def]
        resumed.append(job_key(spec, regime, seed))
        return run_job(spec, regime, seed, planners)

    run = run_suite(suite, tmp_path, job=counting, backend="serial")
    assert set(run.skipped) == set(done) and not set(resumed) & set(done)
    assert len(resumed) == len(suite.jobs()) - 3


@pytest.mark.slow
def test_a_failing_job_is_recorded_and_the_others_go_on(tmp_path):
    suite = load_suite("smoke")
    bad = job_key(*suite.jobs()[1][:3])

    def job(spec, regime, seed, planners):  # type: ignore[no-untyped-def]
        if job_key(spec, regime, seed) == bad:
            raise RuntimeError("disk on fire")
        return run_job(spec, regime, seed, planners)

    run = run_suite(suite, tmp_path, job=job, backend="serial")
    assert list(run.failed) == [bad] and "disk on fire" in run.failed[bad]
    assert len(run.ran) == len(suite.jobs()) - 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["failed_jobs"]) == 1 and "disk on fire" in summary["failed_jobs"][0]["error"]
    # The failed job is tried again on the next run.
    rerun = run_suite(suite, tmp_path, backend="serial")
    assert rerun.ran == [bad] and not rerun.failed


@pytest.mark.slow
def test_the_cli_runs_a_suite_file_and_prints_its_table(tmp_path, capsys):
    suite_file = tmp_path / "tiny.toml"
    suite_file.write_text(
        'name = "tiny"\nseeds = [3]\nplanners = ["astar", "qlearning"]\n'
        '[[regimes]]\nname = "self"\nepisodes = 200\ncycles = 1\nepochs = 5\n'
        '[[maps]]\nmap = "builtin:room-32-32-4"\nscen = "builtin"\nlimit = 4\n'
    )
    code = main(["bench", "suite", "--suite", str(suite_file), "--out", str(tmp_path / "out"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["suite"] == "tiny" and len(out["ran"]) == 1
    entries = {e["planner"]: e for e in out["entries"]}
    assert entries["astar"]["success_rate"] == 1.0 and entries["astar"]["plans"] == 4


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("seeds = []\n[[maps]]\nmap = 'builtin:arena'", "seeds"),
        ("planners = ['dstar']\n[[maps]]\nmap = 'builtin:arena'", "planners"),
        ("[[maps]]\nmap = 'builtin:arena'\nrandom = { size = '8x8' }", "exactly one"),
        ("name = 'x'", "at least one"),
        ("[[regimes]]\nname = 'a'\nkind = 'other'\n[[maps]]\nmap = 'builtin:arena'", "kind"),
        ("[[regimes]]\nname = 'a'\nepisodes = 0\n[[maps]]\nmap = 'builtin:arena'", "episodes"),
        ("[[maps]]\nrandom = { size = '2x2' }", "at least 4x4"),
        ("colour = 'red'\n[[maps]]\nmap = 'builtin:arena'", "unknown key"),
        ("[[maps]]\nmap = 'builtin:arena'\npairs = 0", "pairs"),
        ("this is = not toml =", "not valid TOML"),
    ],
)
def test_bad_suite_files(text: str, fault: str):
    with pytest.raises(ArgumentError, match=fault):
        parse_suite(text, "bad.toml")


def test_unknown_suite_name_is_a_one_line_error(tmp_path, capsys):
    assert main(["bench", "suite", "--suite", "nosuch"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert main(["bench", "suite", "--suite", str(tmp_path / "missing.toml")]) == 2


def test_bootstrap_interval():
    assert bootstrap_interval([2.0]) == (2.0, 2.0)
    lo, hi = bootstrap_interval([1.0, 1.2, 0.9, 1.1, 1.05])
    assert 0.9 <= lo < 1.05 < hi <= 1.2
    assert bootstrap_interval([1.0, 2.0]) == bootstrap_interval([1.0, 2.0])  # seeded
    assert all(math.isnan(v) for v in bootstrap_interval([]))


def test_summary_counts_failures_and_gaps():
    suite = parse_suite("[[maps]]\nmap = 'builtin:arena'", "s.toml")
    rows = [
        {
            "regime": "self",
            "map": "m",
            "planner": "hybrid",
            "seed": 0,
            "success": 1,
            "length_ratio": 1.5,
            "turns": 2,
            "steps": 9,
            "collisions": 0,
            "seconds": 0.1,
        },
        {
            "regime": "self",
            "map": "m",
            "planner": "hybrid",
            "seed": 1,
            "success": 0,
            "length_ratio": None,
            "turns": 5,
            "steps": 50,
            "collisions": 0,
            "seconds": 0.2,
        },
        {
            "regime": "gen",
            "map": "m",
            "planner": "hybrid",
            "seed": 0,
            "success": 1,
            "length_ratio": 2.0,
            "turns": 2,
            "steps": 9,
            "collisions": 0,
            "seconds": 0.1,
        },
    ]
    summary = summarise(
        suite, rows, [{"status": "error", "map": "m", "regime": "gen", "seed": 1, "error": "x"}]
    )
    by = {(e["regime"], e["planner"]): e for e in summary["entries"]}
    assert (
        by[("self", "hybrid")]["success_rate"] == 0.5 and by[("self", "hybrid")]["length_ratio_mean"] == 1.5
    )
    gap = summary["generalisation"][0]
    assert gap["success_rate_change"] == pytest.approx(0.5) and gap["length_ratio_change"] == pytest.approx(
        0.5
    )
    assert summary["failed_jobs"] == [{"map": "m", "regime": "gen", "seed": 1, "error": "x"}]


def test_job_keys_are_file_safe_and_distinct():
    suite = load_suite("movingai")
    keys = [job_key(*j) for j in suite.jobs()]
    assert len(set(keys)) == len(keys)
    assert all(Path(k).name == k and "/" not in k for k in keys)


def test_editing_a_suite_never_reuses_results_made_under_the_old_settings():
    import dataclasses

    spec, regime, seed = load_suite("smoke").jobs()[0]
    assert job_key(spec, regime, seed) == job_key(spec, regime, seed)
    assert job_key(spec, dataclasses.replace(regime, episodes=regime.episodes + 1), seed) != job_key(
        spec, regime, seed
    )
    assert job_key(dataclasses.replace(spec, pairs=spec.pairs + 1), regime, seed) != job_key(
        spec, regime, seed
    )


@pytest.mark.slow
def test_files_of_jobs_the_suite_no_longer_has_are_left_out(smoke_run, tmp_path):
    import shutil

    suite, out, _ = smoke_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    stale = copy / "jobs" / "old-job-00000000"
    stale.with_suffix(".csv").write_text((copy / "results.csv").read_text())
    stale.with_suffix(".json").write_text(
        '{"status": "error", "map": "x", "regime": "y", "seed": 9, "error": "e"}'
    )
    again = run_suite(suite, copy, backend="serial")
    assert len(again.skipped) == len(suite.jobs())
    assert (copy / "results.csv").read_text() == (out / "results.csv").read_text()
    assert json.loads((copy / "summary.json").read_text())["failed_jobs"] == []


def _table(folder: Path) -> list[dict[str, str]]:
    """results.csv without the timing column (wall time differs from run to run)."""
    with (folder / "results.csv").open() as fh:
        return [{k: v for k, v in r.items() if k != "seconds"} for r in csv.DictReader(fh)]


@pytest.mark.slow
def test_the_process_pool_and_in_process_runs_give_the_same_table(smoke_run, tmp_path):
    suite, out, _ = smoke_run  # the fixture ran on the default backend: a local process pool
    serial = run_suite(suite, tmp_path / "serial", backend="serial")
    assert not serial.failed
    assert _table(tmp_path / "serial") == _table(out)


@pytest.mark.slow
def test_ray_runs_the_same_jobs_with_the_same_table(smoke_run, tmp_path):
    """A local Ray with 2 CPUs: the same keys and the same results as the local backend."""
    suite, out, _ = smoke_run
    run = run_suite(suite, tmp_path / "ray", backend="ray", workers=2)
    assert not run.failed and sorted(run.ran) == sorted(job_key(*j) for j in suite.jobs())
    assert _table(tmp_path / "ray") == _table(out)


def test_an_unknown_backend_is_refused(tmp_path):
    with pytest.raises(ArgumentError, match="backend"):
        run_suite(load_suite("smoke"), tmp_path, backend="slurm")


def test_a_jobs_seconds_leave_out_numbas_compilation(monkeypatch):
    """results.csv's ``seconds`` is the evaluation's timing of each plan, less the compiling done
    during it (a worker's first plan compiles), not the planner's own clock."""
    import qnav.evaluate.timing as timing

    suite = parse_suite(
        "name = 't'\nseeds = [0]\nplanners = ['astar', 'rule']\n"
        "[[regimes]]\nname = 'self'\nkind = 'self'\n[[maps]]\nmap = 'builtin:ten-by-ten'\npairs = 3\n"
    )
    clock = iter(range(0, 10**6, 3600))
    monkeypatch.setattr(timing, "compile_seconds", lambda: float(next(clock)))
    record = run_job(suite.maps[0], suite.regimes[0], 0, list(suite.planners))
    assert len(record["rows"]) == 6 and all(row["seconds"] == 0.0 for row in record["rows"])
    monkeypatch.setattr(timing, "compile_seconds", lambda: 0.0)
    record = run_job(suite.maps[0], suite.regimes[0], 0, list(suite.planners))
    assert all(row["seconds"] > 0.0 for row in record["rows"])


def test_a_job_made_by_other_code_is_not_finished(tmp_path, monkeypatch):
    """A record keeps the digest of the code that made it; after a change to qnav (a default, the
    shipped model) the job is made again instead of resumed from the old results."""
    from qnav.bench.suite import store

    jobs = tmp_path / "jobs"
    jobs.mkdir()
    row = {name: "" for name in ROW_FIELDS}
    store.save_job(jobs, "k", {"status": "done", "rows": [row]})
    assert store.is_finished(jobs, "k")
    record = json.loads((jobs / "k.json").read_text())
    assert record[store.CODE_DIGEST] == store.code_identity()
    monkeypatch.setattr(store, "code_identity", lambda: "another-qnav")
    assert not store.is_finished(jobs, "k")
    record.pop(store.CODE_DIGEST)  # a record from before the digest was kept
    (jobs / "k.json").write_text(json.dumps(record))
    monkeypatch.undo()
    assert not store.is_finished(jobs, "k")


def test_the_code_identity_sees_a_source_file_change(tmp_path, monkeypatch):
    import qnav
    from qnav.bench.suite import store

    fake = tmp_path / "qnav"
    fake.mkdir()
    (fake / "__init__.py").write_text("x = 1\n")
    monkeypatch.setattr(qnav, "__file__", str(fake / "__init__.py"))
    store.code_identity.cache_clear()
    try:
        before = store.code_identity()
        (fake / "__init__.py").write_text("x = 2\n")
        store.code_identity.cache_clear()
        assert store.code_identity() != before
    finally:
        monkeypatch.undo()
        store.code_identity.cache_clear()

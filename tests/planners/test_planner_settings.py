"""Every setting of global-local reachable from the registry: ``planner_settings`` reads and
checks them, ``make_planner`` hands them over, ``qnav plan`` / ``qnav evaluate`` take them as
``--planner-option NAME=VALUE`` and a suite as ``[settings.global-local]``; each fault is a
one-line error naming the setting."""

from __future__ import annotations

import copy
import dataclasses
import json

import pytest

from qnav.bench.suite import parse_suite
from qnav.bench.suite.backends import run_jobs
from qnav.bench.suite.manifest import suite_identity
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.learn.model import Model, save_model
from qnav.planners.global_local import GlobalLocalPlanner, GlobalLocalSettings, WaypointRule
from qnav.planners.registry import make_planner, planner_settings, setting_names
from qnav.world.load import load_map

MAZE = load_map("builtin:maze-32-32-2")
#: Every setting away from its default.
OTHERS = {
    "spacing": "3",
    "stall_budget": "none",
    "max_replans": "7",
    "steps_per_side": "5",
    "max_revisits": "2",
    "recover": "false",
    "waypoints": "fixed",
    "align": "false",
    "shortest": "false",
}


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    return copy.deepcopy(paper_model)


def test_every_setting_is_named_and_read_from_text():
    assert set(setting_names("global-local")) == set(OTHERS)
    assert setting_names("astar") == ()
    got = planner_settings("global-local", OTHERS)
    assert got == {
        "spacing": 3,
        "stall_budget": None,
        "max_replans": 7,
        "steps_per_side": 5,
        "max_revisits": 2,
        "recover": False,
        "waypoints": WaypointRule.FIXED,
        "align": False,
        "shortest": False,
    }
    defaults = GlobalLocalSettings()
    assert all(getattr(defaults, k) != v for k, v in got.items())  # each one moved off its default
    typed = {"spacing": 4, "recover": True}  # TOML values come typed
    assert planner_settings("global-local", typed) == typed


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"spacing": "0"}, "spacing must be an integer >= 1, got 0"),
        ({"stall_budget": "two"}, "stall_budget must be an integer >= 1, got 'two'"),
        ({"recover": "maybe"}, "recover must be true or false, got 'maybe'"),
        ({"waypoints": "zigzag"}, "waypoints must be one of sight, fixed, clearance"),
        ({"detour": "1"}, "planner global-local has no setting 'detour'"),
    ],
)
def test_bad_settings_are_one_line_errors_naming_them(options, words):
    with pytest.raises(ArgumentError) as exc:
        planner_settings("global-local", options, "here")
    assert str(exc.value).startswith("here: ") and words in str(exc.value) and "\n" not in str(exc.value)


def test_make_planner_hands_the_settings_over(model):
    planner = make_planner("global-local", model, settings=planner_settings("global-local", OTHERS))
    assert isinstance(planner, GlobalLocalPlanner)
    assert dataclasses.asdict(planner.settings) == planner_settings("global-local", OTHERS)
    assert planner.local.max_revisits == 2 and planner.local.steps_per_side == 5
    assert make_planner("global-local", model, spacing=5).spacing == 5
    with pytest.raises(ArgumentError, match="astar has no setting 'spacing'"):
        make_planner("astar", settings={"spacing": 3})


def test_plan_and_evaluate_take_planner_options(model, tmp_path, capsys):
    path = str(save_model(model, tmp_path / "m.npz"))
    query = ["--map", "builtin:maze-32-32-2", "--start", "1,1", "--goal", "31,31", "--heading", "2"]
    options = [a for k, v in OTHERS.items() if k != "recover" for a in ("--planner-option", f"{k}={v}")]
    code = main(["plan", "--model", path, "--planner", "global-local", *query, *options, "--json"])
    got = json.loads(capsys.readouterr().out)
    kwargs = {k: v for k, v in planner_settings("global-local", OTHERS).items() if k != "recover"}
    want = GlobalLocalPlanner(model, **kwargs).plan(MAZE, (1, 1), (31, 31), 2).to_dict()
    default = GlobalLocalPlanner(model).plan(MAZE, (1, 1), (31, 31), 2).to_dict()
    for d in (got, want, default):
        d.pop("seconds")
    assert code in (0, 1) and {k: got[k] for k in want if k in got} == want and want != default
    evaluate = ["evaluate", "--model", path, "--map", "builtin:maze-32-32-2", "--pairs", "3"]
    code = main([*evaluate, "--planners", "astar", "global-local", "--planner-option", "spacing=2", "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["planners"]["global-local"]["pairs"] == 3
    for argv, words in (
        ([*evaluate, "--planners", "astar", "--planner-option", "spacing=2"], "none of the planners astar"),
        ([*evaluate, "--planner-option", "spacing"], "'spacing' is not NAME=VALUE"),
        ([*evaluate, "--planner-option", "spacing=2", "--spacing", "3"], "spacing given twice"),
        ([*evaluate, "--planner-option", "max_replans=-1"], "max_replans must be an integer >= 0"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and words in err and "--planner-option" in err


SUITE = """
name = "s"
planners = ["global-local", "astar"]
[[maps]]
map = "builtin:small-maze"
pairs = 2
"""


def test_a_suite_sets_a_planners_settings():
    plain = parse_suite(SUITE, "s.toml")
    assert plain.settings == {}
    set_ = parse_suite(SUITE + '[settings.global-local]\nspacing = 3\nwaypoints = "fixed"\n', "s.toml")
    assert set_.settings == {"global-local": {"spacing": 3, "waypoints": WaypointRule.FIXED}}
    # Without settings the digest is the one qnav computed before suites had settings (7ee7417
    # gives 0cdda62d4698 for this suite), so result folders of such suites resume; with them it differs.
    assert suite_identity(plain)["digest"] == "0cdda62d4698"
    assert suite_identity(set_)["digest"] != suite_identity(plain)["digest"]
    # Every job of the suite is given them.
    seen = []

    def job(spec, regime, seed, planners, settings=None):  # type: ignore[no-untyped-def]
        seen.append(settings)
        return {"status": "done"}

    todo = [(f"k{i}", *jobs) for i, jobs in enumerate(set_.jobs())]
    list(run_jobs(todo, set_.planners, job, "serial", settings=set_.settings))
    assert seen == [set_.settings] * len(todo)
    list(run_jobs(todo, plain.planners, job, "serial"))
    assert seen[-1] is None
    for extra, words in (
        ("[settings.global-local]\nspacing = 0\n", "s.toml: settings.global-local: global-local: spacing"),
        ("[settings.hybrid]\nspacing = 3\n", "settings.hybrid: hybrid is not one of the suite's planners"),
        ("[settings.astar]\nspacing = 3\n", "planner astar has no setting 'spacing'"),
        ("[settings]\nspacing = 3\n", "settings must hold one table per planner"),
    ):
        with pytest.raises(ArgumentError, match=words):
            parse_suite(SUITE + extra, "s.toml")


def test_a_suite_with_moving_obstacles_takes_only_the_settings_read_there():
    moving = SUITE.replace('"astar"]', '"astar-replan"]')
    moving += '[[maps]]\nmap = "builtin:empty-16-16"\nlabel = "walk"\npairs = 2\n'
    moving += 'obstacles = { count = 3, period = 3, kind = "walk" }\n'
    ok = parse_suite(moving + "[settings.global-local]\nspacing = 3\nshortest = false\n", "s.toml")
    assert ok.settings == {"global-local": {"spacing": 3, "shortest": False}}
    with pytest.raises(ArgumentError, match=r"settings\.global-local: waypoints not read among moving"):
        parse_suite(moving + '[settings.global-local]\nwaypoints = "fixed"\n', "s.toml")
    # Without a moving map every setting is read.
    assert parse_suite(SUITE + '[settings.global-local]\nwaypoints = "fixed"\n', "s.toml").settings

"""Every command that writes a file says so: one ``qnav COMMAND: wrote FILE`` line on stderr per
file (stdout keeps the results, ``--json`` the JSON alone), none with ``-q``."""

from __future__ import annotations

import json

QUERY = ("--map", "builtin:arena", "--start", "2,2", "--goal", "20,20")


def _wrote(err: str, command: str) -> list[str]:
    return [line.removeprefix(f"qnav {command}: wrote ") for line in err.splitlines() if " wrote " in line]


def test_plan_names_its_plot_and_export(qnav, tmp_path):
    png, csv = tmp_path / "p.png", tmp_path / "p.csv"
    run = qnav("plan", *QUERY, "--plot", png, "--export", csv, "--json")
    assert run.code == 0, run.err
    assert _wrote(run.err, "plan") == [str(png), str(csv)]
    assert png.is_file() and csv.is_file() and json.loads(run.out)["success"]


def test_plan_says_an_export_of_a_failed_plan_was_not_written(qnav, tmp_path):
    csv = tmp_path / "p.csv"
    run = qnav(
        "plan",
        "--map",
        "builtin:arena",
        "--start",
        "2,2",
        "--goal",
        "20,20",
        "--planner",
        "rule",
        "--export",
        csv,
    )
    if run.code == 0:  # rule reached the goal: then it wrote the path
        assert _wrote(run.err, "plan") == [str(csv)]
    else:
        assert not csv.exists() and f"{csv}: not written: the plan failed" in run.err


def test_quiet_silences_the_lines_but_not_the_files(qnav, tmp_path):
    png = tmp_path / "p.png"
    run = qnav("-q", "plan", *QUERY, "--plot", png)
    assert run.code == 0 and run.err == "" and png.is_file()


def test_train_names_the_model_and_its_curves(qnav, tmp_path):
    model, curves = tmp_path / "m.npz", tmp_path / "c.png"
    run = qnav("train", "--map", "builtin:corridor", "--episodes", "60", "--out", model, "--curves", curves)
    assert run.code == 0, run.err
    assert _wrote(run.err, "train") == [str(model), str(curves)]
    assert model.is_file() and curves.is_file()


def test_show_and_generate_name_their_files(qnav, tmp_path):
    png, grid = tmp_path / "s.png", tmp_path / "g.map"
    shown = qnav("show", "builtin:corridor", "--out", png)
    made = qnav("generate", "maze", "--size", "9x9", "--out", grid)
    assert shown.code == 0 and made.code == 0, shown.err + made.err
    assert _wrote(shown.err, "show") == [str(png)] and _wrote(made.err, "generate") == [str(grid)]

"""``qnav train``: one map, random maps, a folder of maps, the curves, and its refusals."""

from __future__ import annotations

import json

import pytest

from qnav.learn.model import load_model
from qnav.world.builtin import load_builtin

from .cli_helpers import PNG_SIGNATURE, copy_data, write

SUMMARY_KEYS = {
    "converged",
    "stop_rule",
    "episodes",
    "states",
    "timeouts",
    "training_collisions",
    "preset",
    "seconds",
    "steps_per_second",
}


def _summary(run) -> dict:  # type: ignore[no-untyped-def]
    assert run.code == 0, run.err
    lines = run.out.splitlines()
    assert len(lines) == 1, run.out
    summary = json.loads(lines[0])
    assert run.err.splitlines() == [f"qnav train: wrote {summary['model']}"]  # that line alone
    return summary


def test_train_the_paper_map_json(tmp_path, qnav):
    out = tmp_path / "M.npz"
    summary = _summary(qnav("train", "--map", "builtin:paper-20x20", "--out", out, "--json"))
    assert set(summary) >= SUMMARY_KEYS
    assert summary["converged"] is True and summary["stop_rule"] == "states"
    assert summary["preset"] is None
    assert 30 <= summary["episodes"] < 5000
    assert 500 <= summary["states"] <= 5000
    assert summary["training_collisions"] == 0
    assert summary["seconds"] > 0 and summary["steps_per_second"] > 0
    assert summary["model"] == str(out) and summary["maps"] == 1
    model = load_model(out)
    assert len(model.table) == summary["states"]
    assert model.meta["maps"][0]["sha256"] == load_builtin("paper-20x20").digest()
    assert model.meta["seed"] == 0 and model.meta["training"]["episodes"] == summary["episodes"]


def test_train_prints_a_readable_summary_and_draws_curves(tmp_path, qnav):
    out, curves = tmp_path / "m.npz", tmp_path / "x.png"
    run = qnav(
        "train", "--map", "builtin:corridor", "--out", out, "--curves", curves, "--quiet", "--seed", "3"
    )
    assert run.code == 0, run.err
    first, second = run.out.splitlines()
    assert "episodes on 1 map(s)" in first and "0 collisions in training" in first
    assert "steps/s" in second and str(out) in second
    assert curves.read_bytes().startswith(PNG_SIGNATURE)
    assert load_model(out).meta["seed"] == 3


def test_train_on_random_maps(tmp_path, qnav):
    out = tmp_path / "r.npz"
    args = ["--random-maps", "3", "--size", "12x12", "--density", "0.2", "--episodes", "200"]
    summary = _summary(qnav("train", *args, "--out", out, "--json"))
    assert summary["maps"] == 3 and summary["episodes"] <= 200
    assert summary["training_collisions"] == 0
    maps = load_model(out).meta["maps"]
    assert [(m["width"], m["height"]) for m in maps] == [(12, 12)] * 3
    assert len({m["sha256"] for m in maps}) == 3
    assert load_model(out).config.learning.episodes == 200


def test_train_on_a_folder_of_maps(tmp_path, qnav):
    folder = tmp_path / "maps"
    folder.mkdir()
    copy_data("ascii/corridor.txt", folder)
    copy_data("movingai/empty-16-16.map", folder)
    write(folder, "notes.md", "not a map")
    out = tmp_path / "f.npz"
    summary = _summary(qnav("train", "--map", folder, "--episodes", "300", "--out", out, "--json"))
    assert summary["maps"] == 2
    names = [m["name"] for m in load_model(out).meta["maps"]]
    assert names == ["corridor", "empty-16-16"]


def test_bad_config_is_refused(tmp_path, refused):
    bad = write(tmp_path, "bad.toml", '[learning]\nepisodes = "many"\n')
    out = tmp_path / "m.npz"
    refused(["train", "--map", "builtin:corridor", "--config", bad, "--out", out], "bad.toml", "episodes")
    assert not out.exists()
    unknown = write(tmp_path, "unknown.toml", "[learning]\nepisode = 3\n")
    refused(["train", "--map", "builtin:corridor", "--config", unknown, "--out", out], "episode")


def test_existing_out_is_refused_without_force(tmp_path, qnav, refused):
    out = tmp_path / "existing.npz"
    out.write_bytes(b"keep me")
    refused(["train", "--map", "builtin:corridor", "--out", out], "existing.npz", "--force")
    assert out.read_bytes() == b"keep me"
    run = qnav("train", "--map", "builtin:corridor", "--episodes", "50", "--out", out, "--force", "--json")
    assert run.code == 0, run.err
    assert load_model(out).config.learning.episodes == 50


def test_other_refusals(tmp_path, refused):
    out = tmp_path / "m.npz"
    refused(["train", "--out", out], "--map")
    refused(["train", "--random-maps", "2", "--size", "12by12", "--out", out], "--size")
    refused(["train", "--map", "builtin:corridor", "--episodes", "0", "--out", out], "--episodes")
    refused(["train", "--map", "builtin:corridor", "--out", tmp_path / "m.pkl"], ".npz")
    empty = tmp_path / "empty"
    empty.mkdir()
    refused(["train", "--map", empty, "--out", out], "no map files")
    assert not out.exists()


def test_the_paper_preset_and_its_json(tmp_path, qnav):
    out = tmp_path / "p.npz"
    args = ["train", "--map", "builtin:paper-20x20", "--preset", "paper", "--seed", "1", "--json"]
    summary = _summary(qnav(*args, "--out", out))
    assert set(summary) >= SUMMARY_KEYS
    assert summary["preset"] == "paper" and summary["stop_rule"] == "states"
    assert summary["converged"] is True and summary["timeouts"] == 0
    learning = load_model(out).config.learning
    assert (learning.epsilon, learning.stop_rule, learning.stop_patience, learning.steps_per_side) == (
        1.0,
        "states",
        3,
        50,
    )
    # A flag after the preset wins over it.
    summary = _summary(qnav(*args, "--stop-rule", "dq", "--out", out, "--force"))
    assert summary["preset"] == "paper" and summary["stop_rule"] in ("dq", "episodes")
    assert load_model(out).config.learning.epsilon == 1.0


@pytest.mark.slow
def test_the_paper_preset_with_the_pipeline_reports_the_papers_figures(tmp_path, qnav):
    """The paper's 83 episodes and 1021 states, and the network measured as the paper did: on the
    states it was fitted on, beside always answering the commonest action and the share of the
    table's actions that are exactly optimal (value iteration)."""
    out = tmp_path / "p.npz"
    args = ["train", "--map", "builtin:paper-20x20", "--preset", "paper", "--hybrid", "--seed", "0", "--json"]
    summary = _summary(qnav(*args, "--out", out))
    assert summary["converged"] is True and summary["stop_rule"] == "states"
    assert 50 <= summary["episodes"] <= 150 and abs(summary["states"] - 1021) <= 0.15 * 1021
    assert set(summary["agreement"]) == set(summary["agreement_held_out"]) == {"paper", "backprop"}
    # The network learns: well above the commonest-action baseline (it sat on it before).
    assert summary["agreement"]["paper"] >= summary["agreement_majority"] + 0.2
    assert 0.3 <= summary["label_optimality"] <= 0.8  # the table's labels are noisy: about half optimal
    assert summary["network"] == "paper"
    # Beyond the paper: the wide net reproduces the table on the states it was fitted on.
    wide = _summary(qnav(*args, "--network", "wide", "--out", tmp_path / "w.npz"))
    assert wide["agreement"]["backprop"] >= 0.95 and wide["agreement_held_out"]["backprop"] is not None
    assert load_model(tmp_path / "w.npz").network.w1.shape[0] == 64


def test_the_default_rule_ends_training_on_a_32x32_map_with_random_endpoints(tmp_path, qnav):
    out = tmp_path / "room.npz"
    args = ["train", "--map", "builtin:room-32-32-4", "--start-goal", "random", "--json", "--out", out]
    summary = _summary(qnav(*args))
    assert summary["converged"] is True and summary["stop_rule"] == "states"
    assert summary["episodes"] < 5000 and summary["timeouts"] <= summary["episodes"]


def test_a_config_file_naming_a_rule_keeps_it(tmp_path, qnav):
    toml = write(tmp_path, "c.toml", '[learning]\nstop_rule = "dq"\nepisodes = 20\n')
    out = tmp_path / "c.npz"
    args = ["train", "--map", "builtin:corridor", "--config", toml, "--json", "--out", out]
    summary = _summary(qnav(*args))
    assert load_model(out).config.learning.stop_rule == "dq" and summary["stop_rule"] in ("dq", "episodes")
    other = write(tmp_path, "r.toml", "[reward]\nturn_cost = 0.5\n")
    _summary(qnav(*args[:4], other, "--json", "--out", out, "--force"))
    assert load_model(out).config.learning.stop_rule == "states"


def test_stop_rule_and_patience_flags(tmp_path, qnav, refused):
    out = tmp_path / "d.npz"
    base = ["train", "--map", "builtin:corridor", "--json", "--out", out, "--force"]
    summary = _summary(qnav(*base, "--stop-rule", "dq", "--patience", "4", "--episodes", "3"))
    assert summary["stop_rule"] == "episodes" and summary["converged"] is False
    learning = load_model(out).config.learning
    assert (learning.stop_rule, learning.patience) == ("dq", 4)
    other = tmp_path / "e.npz"
    refused(["train", "--map", "builtin:corridor", "--patience", "0", "--out", other], "--patience")
    refused(["train", "--map", "builtin:corridor", "--preset", "nope", "--out", other], "preset")
    assert not other.exists()


def test_known_sensed_takes_the_general_potential_over_the_sensed_map(tmp_path, qnav, refused):
    out = tmp_path / "s.npz"
    args = ["train", "--map", "builtin:u-trap", "--preset", "general", "--episodes", "300", "--cycles", "1"]
    summary = _summary(qnav(*args, "--known", "sensed", "--json", "--out", out))
    assert summary["episodes"] == 300
    model = load_model(out)
    assert model.config.learning.known == "sensed" and model.config.reward.w_geodesic == 1.0
    other = tmp_path / "t.npz"
    # without the path-distance potential there is nothing for it to change
    refused(["train", "--map", "builtin:corridor", "--known", "sensed", "--out", other], "--known")
    refused(["train", "--map", "builtin:corridor", "--known", "partly", "--out", other], "--known")
    config = write(tmp_path, "c.toml", '[learning]\nknown = "sensed"\n')
    refused(
        ["train", "--map", "builtin:corridor", "--config", config, "--out", other], "c.toml: [learning] known"
    )
    assert not other.exists()

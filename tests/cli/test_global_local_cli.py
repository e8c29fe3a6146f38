"""``qnav plan`` and ``qnav evaluate`` with ``--spacing`` and the global-local planner: a spacing
below 1 is refused for every planner, a model without the hybrid's network is refused naming
the planner and the file, and the text line reports replans and recoveries, failed or not."""

from __future__ import annotations

import json

import pytest

from qnav.learn.model import save_model
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.pipeline import HybridConfig, run_pipeline
from qnav.world.load import load_map

QUERY = ["--map", "builtin:paper-20x20", "--start", "1,18", "--goal", "18,1"]


@pytest.fixture(scope="module")
def small_model(tmp_path_factory):
    """A quickly trained model with the hybrid's network (how well it drives does not matter)."""
    config = TrainConfig(learning=QLearningConfig(episodes=300, start_goal="random"))
    hybrid = HybridConfig(max_cycles=1, network=NetworkConfig(epochs=10), ann_samples=500)
    model = run_pipeline(load_map("builtin:paper-20x20"), config, hybrid, seed=0).model
    return save_model(model, tmp_path_factory.mktemp("model") / "small.npz")


@pytest.mark.parametrize("value", ["0", "-2"])
@pytest.mark.parametrize("planner", ["astar", "dijkstra", "hybrid", "global-local"])
def test_plan_refuses_a_spacing_below_one_for_every_planner(refused, small_model, planner, value):
    line = refused(
        ["plan", "--planner", planner, "--model", small_model, *QUERY, "--spacing", value],
        f"--spacing: {value} must be at least 1",
    )
    assert "global-local:" not in line  # the option is named, not the planner's parameter


@pytest.mark.parametrize("planners", [["astar"], ["hybrid", "global-local"]])
def test_evaluate_refuses_a_spacing_below_one(refused, small_model, planners):
    argv = ["evaluate", "--model", small_model, "--map", "builtin:paper-20x20", "--pairs", "2"]
    refused([*argv, "--planners", *planners, "--spacing", "0"], "--spacing: 0 must be at least 1")


def test_a_spacing_of_one_or_more_is_accepted_by_astar(qnav):
    run = qnav("plan", "--planner", "astar", *QUERY, "--spacing", "1", "--json")
    assert run.code == 0 and json.loads(run.out)["success"] is True


@pytest.mark.parametrize("planner", ["global-local", "hybrid"])
def test_a_model_without_the_network_is_refused_naming_planner_and_file(refused, table_only_file, planner):
    refused(
        ["plan", "--model", table_only_file, "--planner", planner, *QUERY],
        f"planner {planner}:",
        "table-only.npz",
        "no network trained on its Q-table",
    )
    refused(
        [
            "evaluate",
            "--model",
            table_only_file,
            "--map",
            "builtin:paper-20x20",
            "--pairs",
            "2",
            "--planners",
            "astar",
            planner,
        ],
        f"planner {planner}:",
        "table-only.npz",
        "network",
    )


def test_a_failed_global_local_plan_reports_its_replans(qnav, small_model, tmp_path):
    split = tmp_path / "split.txt"
    split.write_text("..#..\n..#..\n..#..\n")
    argv = ["plan", "--model", small_model, "--planner", "global-local", "--map", split]
    run = qnav(*argv, "--start", "0,0", "--goal", "4,2")
    assert run.code == 1 and run.err == ""
    assert "FAILED: not connected" in run.out and "; 0 replans, 0 recoveries (0 steps)" in run.out
    result = json.loads(qnav(*argv, "--start", "0,0", "--goal", "4,2", "--json").out)
    assert result["success"] is False and result["replans"] == 0 and result["recoveries"] == 0


def test_a_global_local_plan_reports_replans_and_recoveries(qnav, small_model):
    argv = ["plan", "--model", small_model, "--planner", "global-local", *QUERY, "--spacing", "2"]
    result = json.loads(qnav(*argv, "--json").out)
    run = qnav(*argv)
    assert run.code == (0 if result["success"] else 1) and run.err == ""
    counts = (
        f"; {result['replans']} replans, {result['recoveries']} recoveries ({result['recovery_steps']} steps)"
    )
    shares = (
        f"; policy {100 * result['policy_share']:.1f}% of steps, recovery "
        f"{100 * result['recovery_share']:.1f}%, alignment {100 * result['align_share']:.1f}%"
    )
    assert run.out.rstrip("\n").endswith(counts + shares) and len(run.out.splitlines()) == 1
    parts = (result["policy_share"], result["recovery_share"], result["align_share"])
    assert sum(parts) == pytest.approx(1.0) and result["policy_share"] > 0
    steps = result["decision_steps"]
    assert steps["route"] == result["recovery_steps"] + round(result["align_share"] * result["steps"])

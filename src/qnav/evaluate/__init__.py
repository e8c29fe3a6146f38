"""Evaluation: run planners on start/goal pairs and compare them with known optima."""

from __future__ import annotations

from qnav.evaluate.scenarios import BucketStats, ScenarioReport, run_scenarios

__all__ = ["BucketStats", "ScenarioReport", "run_scenarios"]

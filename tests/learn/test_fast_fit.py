"""The fast fitting (:data:`qnav.learn.network.FAST_FIT`, the default): BLAS held to the threads
asked for while fitting, the same weights from the same seed, and on a real table of the paper map no
worse agreement than the full-batch fit, in fewer gradient evaluations of the whole set."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.learn import netfit, network
from qnav.learn.network import FAST_FIT, RULES, NetworkConfig, agreement, fit, split

FAST = NetworkConfig(**FAST_FIT)
FULL_BATCH = NetworkConfig(**network.FULL_BATCH)  # the fitting before issue 20


def test_blas_is_held_to_the_threads_asked_for_while_fitting(monkeypatch, paper_table_data):
    from threadpoolctl import threadpool_info

    x, y, tr, _ = paper_table_data
    seen: list[list[int]] = []
    real = netfit.train

    def spy(*args, **kwargs):
        seen.append([p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"])
        return real(*args, **kwargs)

    monkeypatch.setattr(netfit, "train", spy)
    fit(x[tr][:200], y[tr][:200], dataclasses.replace(FAST, epochs=2), seed=0)
    fit(x[tr][:200], y[tr][:200], dataclasses.replace(FULL_BATCH, epochs=2), seed=0)
    assert seen[0] and all(n == 1 for n in seen[0])
    outside = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    assert seen[1] == outside  # None leaves BLAS as it is


@pytest.mark.slow
@pytest.mark.parametrize("rule", RULES)
def test_the_fast_fit_is_deterministic_and_agrees_at_least_as_well(rule, paper_table_data):
    x, y, tr, ho = paper_table_data
    fast = dataclasses.replace(FAST, rule=rule)
    logs: list[netfit.FitLog] = []
    a = fit(x[tr], y[tr], fast, seed=3, log=logs)
    b = fit(x[tr], y[tr], fast, seed=3)
    for k in ("w1", "b1", "w2", "b2"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    old = fit(x[tr], y[tr], dataclasses.replace(FULL_BATCH, rule=rule), seed=3, log=logs)
    new_ag, old_ag = agreement(a, x, y, tr, ho), agreement(old, x, y, tr, ho)
    # A point of slack: the claim is "no worse", not a fixed figure.
    assert new_ag.train >= old_ag.train - 0.01 and new_ag.held_out >= old_ag.held_out - 0.01
    assert logs[0].epochs < logs[1].epochs  # it stops in fewer passes over the states


def test_blas_threads_below_one_are_refused():
    with pytest.raises(ArgumentError, match="blas_threads"):
        NetworkConfig(blas_threads=0)


@pytest.mark.parametrize(("patience_steps", "rule"), [(0, "paper"), (200, "paper"), (200, "backprop")])
def test_the_patience_is_at_least_patience_steps_in_whole_epochs(patience_steps, rule, paper_table_data):
    x, y, tr, _ = paper_table_data
    cfg = dataclasses.replace(FAST, rule=rule, tolerance=0.0, patience_steps=patience_steps)
    logs: list[netfit.FitLog] = []
    fit(x[tr], y[tr], cfg, seed=1, log=logs)
    _, val = split(len(tr), cfg.validation, 2)
    per_epoch = -(-(len(tr) - len(val)) // cfg.batch_size)
    patience = max(cfg.patience, -(-patience_steps // per_epoch))
    assert per_epoch < 10 and (patience > cfg.patience) == (patience_steps > 0)
    (run,) = logs
    assert run.epochs < cfg.epochs and run.epochs - run.best_epoch == patience  # stopped by it

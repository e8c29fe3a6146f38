"""Training the network to convergence: it beats the majority baseline on a real table of the
paper map, early stopping keeps the best validation weights, and the same seed gives the same
weights."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from qnav.learn import netfit
from qnav.learn.agreement import (
    agreement_report,
    fitted_agreement,
    held_out_agreement,
    majority_action,
    majority_agreement,
)
from qnav.learn.network import RULES, WIDE, Network, NetworkConfig, fit
from qnav.learn.state import N_FEATURES


@pytest.mark.parametrize("rule", RULES)
def test_fit_beats_the_commonest_action_on_a_real_table(rule, paper_table_data):
    x, y, train_idx, held_idx = paper_table_data
    assert len(y) > 1000  # the paper's ~1021 states
    net = fit(x[train_idx], y[train_idx], NetworkConfig(rule=rule), seed=0)
    report = agreement_report(net, x, y, train_idx, held_idx)
    majority = report["agreement_majority"]
    assert 0.3 < majority < 0.45
    # No plateau at the commonest action: clearly above it, and not all one action.
    assert report["agreement"] >= majority + 0.04, report
    assert len(set(net.act(x[train_idx]).tolist())) >= 3
    assert report["agreement_held_out"] is not None and report["agreement_held_out"] > 0.3


def test_a_wide_net_without_validation_fits_the_table_states(paper_table_data):
    x, y, train_idx, _ = paper_table_data
    few = train_idx[:300]  # a subset keeps the test quick
    cfg = dataclasses.replace(WIDE, epochs=800)
    net = fit(x[few], y[few], cfg, seed=0)
    assert fitted_agreement(net, x, y, few) >= 0.95


def _noisy_task(n: int = 400, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.integers(0, 2, (n, N_FEATURES)).astype(np.float64)
    y = rng.integers(0, 6, n)  # labels unrelated to the inputs: the validation loss must turn up
    return x, y


@pytest.mark.parametrize("rule", RULES)
def test_early_stopping_restores_the_best_validation_weights(rule):
    x, y = _noisy_task()
    net = Network.initial(32, rule, 0)
    names = ("w1", "b1", "w2") if rule == "paper" else ("w1", "b1", "w2", "b2")
    weights = {k: getattr(net, k) for k in names}
    grads = netfit.paper_gradients_all if rule == "paper" else netfit.backprop_gradients
    val = np.arange(300, 400)
    schedule = netfit.Schedule(rate=0.05, max_epochs=3000, patience=40)
    best, log = netfit.train(weights, grads, x, y, val, schedule)
    assert log.epochs < schedule.max_epochs  # it stopped early ...
    assert log.epochs == log.best_epoch + schedule.patience  # ... patience epochs after the best
    assert np.nanargmin(log.val_loss) + 1 == log.best_epoch
    t = np.eye(7)[y]
    kept = grads(best, x[val], t[val])[0]
    assert kept == pytest.approx(log.val_loss[log.best_epoch - 1], rel=1e-12)
    assert kept < log.val_loss[-1]  # the last epoch was worse: the best weights were restored
    # The starting weights are not modified.
    assert all(np.array_equal(weights[k], getattr(Network.initial(32, rule, 0), k)) for k in names)


@pytest.mark.parametrize("rule", RULES)
def test_fit_keeps_the_best_epoch_and_logs_it(rule):
    x, y = _noisy_task(300, seed=1)
    log: list[netfit.FitLog] = []
    fit(
        x,
        y,
        NetworkConfig(rule=rule, hidden=32, learning_rate=0.05, patience=30, tolerance=0.0, patience_steps=0),
        seed=3,
        log=log,
    )
    assert len(log) == 1 and log[0].epochs == log[0].best_epoch + 30


@pytest.mark.parametrize(
    "cfg",
    [
        NetworkConfig(),
        NetworkConfig(rule="backprop"),
        NetworkConfig(wta=True),
        NetworkConfig(rule="backprop", batch_size=64, epochs=50),
    ],
)
def test_same_data_and_seed_give_the_same_weights(cfg):
    x, y = _noisy_task(200, seed=2)
    cfg = NetworkConfig(**{**cfg.__dict__, "epochs": min(cfg.epochs, 300)})
    a, b, c = fit(x, y, cfg, seed=4), fit(x, y, cfg, seed=4), fit(x, y, cfg, seed=5)
    for name in ("w1", "b1", "w2", "b2"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
    assert any(getattr(a, n).tobytes() != getattr(c, n).tobytes() for n in ("w1", "w2"))


def test_the_agreement_figures_by_hand():
    x, y = _noisy_task(50, seed=3)
    y[:30] = 2  # the commonest action
    net = Network.initial(10, "backprop", 0)
    net.b2[:] = -1e3
    net.b2[2] = 1e3  # always right45
    fitted, held = np.arange(40), np.arange(40, 50)
    assert majority_action(y, fitted) == 2
    assert fitted_agreement(net, x, y, fitted) == pytest.approx(np.mean(y[:40] == 2))
    assert held_out_agreement(net, x, y, held) == pytest.approx(np.mean(y[40:] == 2))
    assert held_out_agreement(net, x, y, held[:0]) is None
    assert majority_agreement(y, fitted) == fitted_agreement(net, x, y, fitted)
    report = agreement_report(net, x, y, fitted, held)
    assert report["agreement_majority_held_out"] == pytest.approx(np.mean(y[40:] == 2))


@pytest.mark.parametrize("batch_size", [None, 128])
@pytest.mark.parametrize("rule", RULES)
def test_a_large_tolerance_stops_sooner_and_keeps_the_best_weights(rule, batch_size):
    x, y = _noisy_task(300, seed=1)
    runs = []
    for tolerance in (0.0, 0.5):
        log: list[netfit.FitLog] = []
        cfg = NetworkConfig(
            rule=rule, validation=0.0, epochs=400, patience=20, tolerance=tolerance, batch_size=batch_size
        )
        fit(x, y, cfg, seed=3, log=log)
        runs.append(log[0])
    assert runs[1].epochs < runs[0].epochs
    # Without validation the training loss judges; the kept epoch is its minimum. At full batch an
    # epoch's loss is that of the weights it starts from (the previous epoch's); with mini-batches
    # it is measured along the epoch, and the weights kept are those the epoch ends with.
    offset = 0 if batch_size is None else 1
    assert runs[1].best_epoch == int(np.nanargmin(runs[1].train_loss)) + offset


@pytest.mark.parametrize("which", ["paper", "paper_all", "backprop"])
def test_gradients_match_finite_differences(which):
    rng = np.random.default_rng(0)
    x = rng.integers(0, 2, (40, N_FEATURES)).astype(np.float64)
    x[:, 26:] = rng.integers(0, 6, (40, 2))
    t = np.eye(7)[rng.integers(0, 6, 40)]
    net = Network.initial(6, "backprop" if which == "backprop" else "paper", 1)
    w = {"w1": net.w1, "b1": rng.normal(0, 0.3, 6), "w2": net.w2, "b2": rng.normal(0, 0.3, 7)}
    grads = {
        "paper": netfit.paper_gradients,
        "paper_all": netfit.paper_gradients_all,
        "backprop": netfit.backprop_gradients,
    }[which]
    _, g = grads(w, x, t)
    expected = {"paper": {"w1", "b1"}, "paper_all": {"w1", "b1", "w2"}}.get(which, {"w1", "b1", "w2", "b2"})
    assert set(g) == expected
    for name in g:
        numeric = np.zeros_like(w[name])
        for i in np.ndindex(w[name].shape):
            up = {k: v.copy() for k, v in w.items()}
            down = {k: v.copy() for k, v in w.items()}
            up[name][i] += 1e-6
            down[name][i] -= 1e-6
            numeric[i] = (grads(up, x, t)[0] - grads(down, x, t)[0]) / 2e-6
        assert np.allclose(g[name], numeric, rtol=1e-4, atol=1e-9), name

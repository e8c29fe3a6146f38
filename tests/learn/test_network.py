"""The 28-H-7 network: shapes, seeding, both training rules on a separable labelling, agreement,
the train/held-out split, the compiled forward pass against the numpy one, and bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.network import (
    FAST_FIT,
    RULES,
    Agreement,
    Network,
    NetworkConfig,
    agreement,
    fit,
    scores_of_key,
    split,
)
from qnav.learn.state import N_FEATURES, features, features_batch
from qnav.robot.actions import N_ACTIONS, Action

STOP = int(Action.STOP)
#: The labelling: one action per rotation code (2 * bit0 + bit1): 180 -> reverse, right 90 ->
#: right90, left 90 -> left90, none -> forward. A function of inputs 0 and 1 only.
ROTATION_LABEL = np.array([Action.REVERSE, Action.RIGHT90, Action.LEFT90, Action.FORWARD], dtype=np.int64)


def random_keys(n: int, seed: int, levels: bool = True) -> np.ndarray:
    """``n`` random paper keys: random window and rotation; random distance/angle levels (0-5)
    unless ``levels`` is False (then both are 0)."""
    rng = np.random.default_rng(seed)
    keys = rng.integers(0, 1 << 24, n) | (rng.integers(0, 4, n) << 24)
    if levels:
        keys |= (rng.integers(0, 6, n) << 26) | (rng.integers(0, 6, n) << 29)
    return keys.astype(np.int64)


def rotation_task(n: int = 600, seed: int = 0, levels: bool = False) -> tuple[np.ndarray, np.ndarray]:
    x = features_batch(random_keys(n, seed, levels)).astype(np.float64)
    return x, ROTATION_LABEL[(2 * x[:, 0] + x[:, 1]).astype(np.int64)]


def same_weights(a: Network, b: Network) -> bool:
    return all(
        getattr(a, n).tobytes() == getattr(b, n).tobytes() and getattr(a, n).shape == getattr(b, n).shape
        for n in ("w1", "b1", "w2", "b2")
    ) and (a.rule == b.rule)


# -- shapes and seeding --------------------------------------------------------------------------


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("hidden", [1, 4, 10])
def test_shapes_of_weights_hidden_layer_scores_and_actions(rule, hidden):
    net = Network.initial(hidden, rule, seed=3)
    assert net.hidden == hidden and net.rule == rule
    assert net.w1.shape == (hidden, N_FEATURES) and net.b1.shape == (hidden,)
    assert net.w2.shape == (N_ACTIONS, hidden) and net.b2.shape == (N_ACTIONS,)
    assert not net.b1.any() and not net.b2.any()
    x = features_batch(random_keys(13, 1)).astype(np.float64)
    p = net.hidden_layer(x)
    assert p.shape == (13, hidden) and np.all((p > 0) & (p < 1))
    assert net.scores(x).shape == (13, N_ACTIONS)
    assert net.scores(x[0]).shape == (1, N_ACTIONS)  # one row is promoted to a batch of one
    acts = net.act(x)
    assert acts.shape == (13,) and acts.dtype.kind == "i"
    if rule == "paper":
        # Prototypes start in the unit cube (the range of the sigmoid) and scores are -distances.
        assert np.all((net.w2 >= 0) & (net.w2 <= 1))
        assert np.all(net.scores(x) <= 0)


@pytest.mark.parametrize("rule", RULES)
def test_same_seed_same_weights_other_seed_others(rule):
    assert same_weights(Network.initial(10, rule, 5), Network.initial(10, rule, 5))
    assert not same_weights(Network.initial(10, rule, 5), Network.initial(10, rule, 6))
    x, y = rotation_task(200, seed=2)
    cfg = NetworkConfig(rule=rule, epochs=15)
    a, b, c = fit(x, y, cfg, seed=7), fit(x, y, cfg, seed=7), fit(x, y, cfg, seed=8)
    assert same_weights(a, b)
    assert not same_weights(a, c)
    # Training moved the weights away from the seeded start.
    assert not same_weights(a, Network.initial(cfg.hidden, rule, 7))
    # Continuing from given weights trains those weights in place and returns them.
    start = Network.initial(cfg.hidden, rule, 7)
    again = fit(x, y, cfg, seed=7, net=start)
    assert again is start and same_weights(again, a)


# -- act -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("rule", RULES)
def test_act_never_stops_and_respects_a_mask(rule):
    net = Network.initial(10, rule, 0)
    # Make stop the best-scoring output everywhere: act must still never pick it.
    if rule == "paper":
        # Hidden patterns lie in (0, 1)^h: a stop prototype inside the cube is nearer to every
        # one of them than prototypes moved out to [2, 3]^h.
        net.w2[:STOP] += 2.0
        net.w2[STOP] = 0.5
    else:
        net.b2[STOP] = 1e6
    x = features_batch(random_keys(300, 4)).astype(np.float64)
    assert np.all(np.argmax(net.scores(x), axis=1) == STOP)
    free = net.act(x)
    assert np.all(free != STOP) and np.all((free >= 0) & (free < STOP))
    # Without stop, act is the argmax of the six moving actions' scores.
    assert np.array_equal(free, np.argmax(net.scores(x)[:, :STOP], axis=1))

    rng = np.random.default_rng(9)
    masks = rng.integers(0, 2, (300, N_ACTIONS)).astype(bool)
    masks[np.arange(300), rng.integers(0, STOP, 300)] = True  # at least one moving action allowed
    masks[:, STOP] = True  # allowing stop changes nothing: it is never chosen
    chosen = net.act(x, masks)
    assert np.all(masks[np.arange(300), chosen]) and np.all(chosen != STOP)
    scores = net.scores(x)
    best = np.where(masks[:, :STOP], scores[:, :STOP], -np.inf).max(axis=1)
    assert np.array_equal(scores[np.arange(300), chosen], best)
    # A single (7,) mask applies to every row.
    only = np.zeros(N_ACTIONS, dtype=bool)
    only[[Action.LEFT90, Action.REVERSE]] = True
    picked = net.act(x, only)
    assert set(picked.tolist()) <= {int(Action.LEFT90), int(Action.REVERSE)}
    one = np.zeros(N_ACTIONS, dtype=np.int8)
    one[Action.RIGHT45] = 1
    assert np.all(net.act(x, one) == Action.RIGHT45)


# -- learning ------------------------------------------------------------------------------------


def test_backprop_learns_a_separable_labelling_and_generalises():
    x, y = rotation_task(600, seed=0, levels=True)
    train_idx, held_idx = split(len(y), 0.25, seed=0)
    net = fit(x[train_idx], y[train_idx], NetworkConfig(rule="backprop", epochs=100), seed=0)
    a = agreement(net, x, y, train_idx, held_idx)
    majority = np.bincount(y).max() / len(y)
    assert majority < 0.35
    assert a.train >= 0.9
    assert a.held_out is not None and a.held_out >= 0.9
    # An untrained net of the same seed is nowhere near.
    assert agreement(Network.initial(10, "backprop", 0), x, y, train_idx, held_idx).all < 0.6


def test_paper_rule_learns_a_separable_labelling_clearly_above_the_majority_class():
    x, y = rotation_task(600, seed=0, levels=False)
    train_idx, held_idx = split(len(y), 0.25, seed=0)
    net = fit(x[train_idx], y[train_idx], NetworkConfig(rule="paper", epochs=100), seed=0)
    a = agreement(net, x, y, train_idx, held_idx)
    majority = np.bincount(y[train_idx]).max() / len(train_idx)
    assert a.train >= majority + 0.15, (a.train, majority)
    assert a.held_out is not None and a.held_out >= majority + 0.1
    # With eq. 10 (wta=True) the Kohonen rule moves every labelled prototype and leaves the
    # never-labelled ones (left45, right45, stop) where they started.
    wta = fit(x[train_idx], y[train_idx], NetworkConfig(rule="paper", epochs=100, wta=True), seed=0)
    start = Network.initial(10, "paper", 0)
    for action in range(N_ACTIONS):
        moved = not np.array_equal(wta.w2[action], start.w2[action])
        assert moved == (action in set(y[train_idx].tolist())), Action(action).name
    assert not net.b2.any()  # b2 is unused under the paper rule


# -- agreement and split -------------------------------------------------------------------------


def test_agreement_fields_are_consistent_with_the_predictions():
    x, y = rotation_task(250, seed=3, levels=True)
    net = fit(x[:150], y[:150], NetworkConfig(rule="backprop", epochs=5), seed=1)
    train_idx, held_idx = np.arange(150), np.arange(150, 250)
    a = agreement(net, x, y, train_idx, held_idx)
    pred = net.act(x)
    hit = pred == y
    assert isinstance(a, Agreement)
    assert a.states == 250 and a.matches == int(hit.sum())
    assert a.train == pytest.approx(hit[:150].mean()) and a.held_out == pytest.approx(hit[150:].mean())
    assert a.all == pytest.approx(a.matches / a.states)
    assert min(a.train, a.held_out, a.all) >= 0 and max(a.train, a.held_out, a.all) <= 1
    assert a.confusion.shape == (N_ACTIONS, N_ACTIONS) and a.confusion.sum() == 250
    assert int(np.trace(a.confusion)) == a.matches
    assert np.array_equal(a.confusion.sum(axis=1), np.bincount(y, minlength=N_ACTIONS))
    assert np.array_equal(a.confusion.sum(axis=0), np.bincount(pred, minlength=N_ACTIONS))
    assert not a.confusion[:, STOP].any()
    # per_action: one entry per label present, named in lower case, the hit rate of that label.
    assert set(a.per_action) == {Action(int(v)).name.lower() for v in np.unique(y)}
    for name, rate in a.per_action.items():
        label = Action[name.upper()]
        assert rate == pytest.approx(hit[y == label].mean())
    d = a.to_dict()
    assert d["confusion"] == a.confusion.tolist() and d["matches"] == a.matches
    # No held-out states: held_out is None, train equals all.
    b = agreement(net, x, y, np.arange(250), np.arange(0))
    assert b.held_out is None and b.train == pytest.approx(b.all)


@pytest.mark.parametrize(("n", "holdout"), [(1, 0.0), (10, 0.2), (101, 0.3), (1000, 0.0), (57, 0.99)])
def test_split_is_a_seeded_partition(n, holdout):
    train_idx, held_idx = split(n, holdout, seed=4)
    assert len(held_idx) == round(holdout * n) and len(train_idx) == n - len(held_idx)
    assert np.array_equal(np.sort(np.concatenate([train_idx, held_idx])), np.arange(n))
    assert np.all(np.diff(train_idx) > 0) and np.all(np.diff(held_idx) > 0)  # sorted, no repeats
    again = split(n, holdout, seed=4)
    assert np.array_equal(again[0], train_idx) and np.array_equal(again[1], held_idx)


def test_split_depends_on_the_seed():
    a = split(200, 0.2, seed=0)
    b = split(200, 0.2, seed=1)
    assert len(a[1]) == len(b[1]) == 40
    assert not np.array_equal(a[1], b[1])


# -- the compiled forward pass ---------------------------------------------------------------------


@st.composite
def networks(draw: st.DrawFn) -> Network:
    """Random networks of either rule, with non-zero biases and weights of various sizes."""
    rule = draw(st.sampled_from(RULES))
    hidden = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    scale = draw(st.sampled_from([0.1, 1.0, 5.0]))
    net = Network.initial(hidden, rule, seed)
    rng = np.random.default_rng(seed)
    net.w1 = net.w1 * scale
    net.b1 = rng.normal(0.0, scale, hidden)
    net.w2 = net.w2 + rng.normal(0.0, 0.3, net.w2.shape)
    net.b2 = rng.normal(0.0, 1.0, N_ACTIONS) if rule == "backprop" else net.b2
    return net


@given(net=networks(), key=st.integers(0, 2**35 - 1))
def test_compiled_scores_of_a_key_equal_the_numpy_forward_pass(net, key):
    """``scores_of_key`` (the training loop's) and ``Network.scores(features(key))`` (the
    planners') are one function; heading bits above bit 31 are ignored by both."""
    compiled = scores_of_key(np.int64(key), net.w1, net.b1, net.w2, net.b2, net.rule == "paper")
    numpy = net.scores(features(key).astype(np.float64))[0]
    assert compiled.shape == (N_ACTIONS,)
    np.testing.assert_allclose(compiled, numpy, rtol=1e-12, atol=1e-12)
    # The argmax over moving actions (what decides) is the same too, up to exact ties.
    order = np.argsort(-numpy[:STOP], kind="stable")
    if numpy[order[0]] - numpy[order[1]] > 1e-9:
        assert int(np.argmax(compiled[:STOP])) == int(net.act(features(key).astype(np.float64))[0])


def test_compiled_scores_on_trained_networks_of_both_rules():
    x, y = rotation_task(300, seed=5, levels=True)
    keys = random_keys(300, 5, levels=True)
    assert np.array_equal(features_batch(keys), x.astype(np.int8))
    for rule in RULES:
        net = fit(x, y, NetworkConfig(rule=rule, epochs=20), seed=2)
        numpy = net.scores(x)
        compiled = np.array(
            [scores_of_key(np.int64(k), net.w1, net.b1, net.w2, net.b2, rule == "paper") for k in keys]
        )
        np.testing.assert_allclose(compiled, numpy, rtol=1e-12, atol=1e-12)


# -- bad input -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("x_shape", "labels", "words"),
    [
        ((5, 27), [0, 1, 2, 3, 4], "inputs"),
        ((5,), [0, 1, 2, 3, 4], "inputs"),
        ((5, 28), [0, 1, 2, 3], "inputs"),
        ((0, 28), [], "inputs"),
        ((3, 28), [0, 1, 6], "stop"),
        ((3, 28), [0, -1, 2], "labels"),
        ((3, 28), [0, 1, 7], "labels"),
    ],
)
def test_fit_refuses_bad_inputs(x_shape, labels, words):
    with pytest.raises(ArgumentError, match=words):
        fit(np.zeros(x_shape), np.array(labels, dtype=np.int64), NetworkConfig(epochs=1))


def test_fit_refuses_bad_inputs_for_both_rules():
    for rule in RULES:
        with pytest.raises(ArgumentError):
            fit(np.zeros((4, N_FEATURES)), np.array([0, 1, 2, 6]), NetworkConfig(rule=rule, epochs=1))


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"rule": "hebbian"}, "rule"),
        ({"rule": "Paper"}, "rule"),
        ({"hidden": 0}, "hidden"),
        ({"learning_rate": 0.0}, "learning_rate"),
        ({"learning_rate": -0.1}, "learning_rate"),
        ({"learning_rate": math.nan}, "learning_rate"),
        ({"learning_rate": math.inf}, "learning_rate"),
        ({"kohonen_rate": 0.0}, "kohonen_rate"),
        ({"kohonen_rate": 1.5}, "kohonen_rate"),
        ({"kohonen_rate": math.nan}, "kohonen_rate"),
        ({"epochs": 0}, "epochs"),
        ({"batch_size": 0}, "batch_size"),
        ({"holdout": 1.0}, "holdout"),
        ({"holdout": -0.1}, "holdout"),
        ({"holdout": math.nan}, "holdout"),
        ({"validation": 1.0}, "validation"),
        ({"validation": -0.1}, "validation"),
        ({"patience": 0}, "patience"),
        ({"rule": "backprop", "wta": True}, "wta"),
    ],
)
def test_network_config_validation(changes, words):
    with pytest.raises(ArgumentError, match=words):
        NetworkConfig(**changes)
    with pytest.raises(ArgumentError, match="network config"):
        dataclasses.replace(NetworkConfig(), **changes)


def test_network_config_defaults_and_rates():
    cfg = NetworkConfig()
    assert (cfg.rule, cfg.hidden, cfg.epochs, cfg.batch_size, cfg.wta) == ("paper", 10, 5000, 256, False)
    assert (cfg.validation, cfg.patience, cfg.patience_steps, cfg.blas_threads) == (0.15, 40, 200, 1)
    assert {k: getattr(cfg, k) for k in FAST_FIT} == FAST_FIT  # the fast fit is the default
    assert cfg.rate == 0.01  # eq. 9's value, Adam's step
    assert NetworkConfig(rule="backprop").rate == 0.01
    assert NetworkConfig(rule="backprop", learning_rate=0.2).rate == 0.2
    assert NetworkConfig(kohonen_rate=1.0, holdout=0.0, hidden=1, epochs=1, batch_size=1).kohonen_rate == 1.0


def test_weights_round_trip_through_named_arrays_and_bad_shapes_are_refused():
    net = fit(*rotation_task(100, seed=1), NetworkConfig(rule="backprop", epochs=3), seed=0)
    arrays = net.arrays("net_")
    assert sorted(arrays) == ["net_b1", "net_b2", "net_w1", "net_w2"]
    back = Network.from_arrays(arrays, "net_", "backprop")
    assert same_weights(back, net)
    with pytest.raises(ValueError, match="inconsistent"):
        Network.from_arrays({**arrays, "net_b1": np.zeros(net.hidden + 1)}, "net_", "backprop")
    with pytest.raises(ValueError, match="inconsistent"):
        Network.from_arrays({**arrays, "net_w2": np.zeros((6, net.hidden))}, "net_", "backprop")
    with pytest.raises(KeyError):
        Network.from_arrays({k: v for k, v in arrays.items() if k != "net_b2"}, "net_", "backprop")

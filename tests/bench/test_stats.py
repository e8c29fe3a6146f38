"""The interval chooser of qnav.bench.stats: Student's t for a few seeds, scipy's bootstrap for many."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from qnav.bench.stats import (
    BOOTSTRAP_MIN,
    Interval,
    bootstrap_interval,
    compare_intervals,
    format_summary,
    mean_interval,
    summarise,
)
from qnav.bench.suite import parse_suite


def test_three_seeds_give_the_t_interval_of_a_hand_computation():
    x = [1.61, 1.70, 1.52]
    iv = mean_interval(x)
    mean, s = np.mean(x), np.std(x, ddof=1)
    half = sps.t.ppf(0.975, 2) * s / math.sqrt(3)
    assert iv.method == "t" and iv.n == 3
    assert iv.mean == pytest.approx(mean)
    assert (iv.lo, iv.hi) == pytest.approx((mean - half, mean + half), rel=1e-12)
    # wider than the normal approximation: t with 2 degrees of freedom is 4.30, not 1.96
    assert iv.hi - iv.lo > 2 * 1.96 * s / math.sqrt(3) * 2


def test_fifty_samples_give_a_seeded_bootstrap_interval_around_the_mean():
    x = np.random.default_rng(3).exponential(2.0, size=50)
    iv = mean_interval(x, seed=7)
    assert iv.method == "bootstrap-bca" and iv.n == 50
    assert iv.lo < x.mean() < iv.hi
    assert iv == mean_interval(x, seed=7)  # seeded: the same interval again
    assert iv.hi - iv.lo < 2 * t_half(x)  # a bootstrap, not a t-interval twice as wide


def t_half(x: np.ndarray) -> float:
    return float(sps.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / math.sqrt(len(x)))


def test_the_chooser_switches_at_bootstrap_min_and_handles_edges():
    rng = np.random.default_rng(0)
    assert mean_interval(rng.normal(size=BOOTSTRAP_MIN - 1)).method == "t"
    assert mean_interval(rng.normal(size=BOOTSTRAP_MIN)).method.startswith("bootstrap")
    single = mean_interval([2.5, None, math.nan])
    assert single.method == "single" and (single.lo, single.hi, single.n) == (2.5, 2.5, 1)
    assert not single.known
    empty = mean_interval([])
    assert empty.n == 0 and math.isnan(empty.lo) and empty.text(".1f") == "-"
    clipped = mean_interval([0.9, 1.0, 1.0], bounds=(0.0, 1.0))
    assert clipped.hi == 1.0 and clipped.lo < 0.9
    flat = mean_interval([3.0, 3.0, 3.0])
    assert (flat.lo, flat.hi) == (3.0, 3.0) and flat.known
    two = mean_interval([1.0, 2.0])
    assert two.method == "too few" and not two.known and two.mean == 1.5
    assert two.text(".2f") == "1.50 (n=2, too few for an interval)"
    three = mean_interval([1.0, 2.0, 3.0]).text(".2f")
    assert "t-interval" in three and "n=3" in three


def test_bootstrap_interval_is_scipy_bootstrap():
    x = [1.0, 1.2, 0.9, 1.1, 1.05, 1.3, 0.95]
    res = sps.bootstrap(
        (np.asarray(x),), np.mean, n_resamples=2000, method="BCa", rng=np.random.default_rng(0)
    )
    assert bootstrap_interval(x) == pytest.approx((res.confidence_interval.low, res.confidence_interval.high))


def test_overlapping_intervals_are_not_separated_and_separated_ones_are():
    a = Interval(1.6, 1.55, 1.72, 5, "t")
    b = Interval(1.7, 1.56, 1.92, 5, "t")
    c = Interval(2.0, 1.9, 2.1, 5, "t")
    assert compare_intervals(a, b) == 0 == compare_intervals(b, a)
    assert compare_intervals(c, a) == 1 and compare_intervals(a, c) == -1
    touching = Interval(1.8, 1.72, 1.9, 5, "t")
    assert compare_intervals(touching, a) == 0
    one = Interval(5.0, 5.0, 5.0, 1, "single")
    assert compare_intervals(one, a) == 0  # one seed measures no spread


def test_summary_entries_carry_the_interval_n_and_method_and_the_table_prints_n():
    suite = parse_suite("[[maps]]\nmap = 'builtin:arena'", "s.toml")
    rows = [
        {
            "regime": "self",
            "map": "m",
            "planner": "hybrid",
            "seed": seed,
            "success": int(ratio is not None),
            "length_ratio": ratio,
            "turns": 2,
            "steps": 9,
            "collisions": 0,
            "seconds": 0.1,
        }
        for seed, ratio in enumerate([1.5, 1.7, None, 1.6])
    ]
    entry = summarise(suite, rows, [])["entries"][0]
    assert entry["seeds"] == 4 and entry["length_ratio_ci_n"] == 3 and entry["ci_method"] == "t"
    want = mean_interval([1.5, 1.7, 1.6])
    assert entry["length_ratio_ci"] == pytest.approx((want.lo, want.hi))
    assert entry["success_ci"][1] <= 1.0  # clipped to a rate's range
    text = format_summary(summarise(suite, rows, []))
    head, line = text.splitlines()[1:3]
    assert head.split()[8] == "n" and line.split()[8] == "3"
    assert "Student's t" in text

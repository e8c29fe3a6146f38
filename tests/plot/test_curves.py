"""The learning-curve figure: its |dQ| panel shows a rolling maximum over the raw values."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.plot.curves import dq_window, moving_average, plot_curves, rolling_max


def _naive_max(values: np.ndarray, window: int) -> np.ndarray:
    return np.array([values[max(0, i - window + 1) : i + 1].max() for i in range(len(values))])


@given(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=200),
    st.integers(1, 250),
)
def test_rolling_max_is_the_trailing_window_maximum(values, window):
    v = np.asarray(values)
    assert np.array_equal(rolling_max(v, window), _naive_max(v, window))


def test_rolling_max_edges():
    assert rolling_max(np.array([]), 5).size == 0
    v = np.array([3.0, 1.0, 2.0])
    assert np.array_equal(rolling_max(v, 1), v) and rolling_max(v, 1) is not v
    assert np.array_equal(rolling_max(v, 2), [3.0, 3.0, 2.0])
    assert np.array_equal(moving_average(v, 2), [3.0, 2.0, 1.5])


@pytest.mark.parametrize(
    ("episodes", "window"), [(1, 10), (999, 10), (1000, 10), (1500, 15), (100_000, 1000)]
)
def test_the_dq_window_is_one_percent_and_at_least_ten(episodes, window):
    assert dq_window(episodes) == window


def _stats(dq: np.ndarray) -> dict[str, np.ndarray]:
    n = len(dq)
    rng = np.random.default_rng(1)
    return {
        "steps": rng.integers(1, 30, n),
        "return": rng.normal(size=n),
        "success": rng.random(n) < 0.5,
        "max_dq": dq,
        "new_states": rng.integers(0, 3, n),
    }


def test_the_dq_panel_draws_one_line_the_rolling_max():
    n = 3000
    dq = np.abs(np.random.default_rng(2).normal(size=n)) / np.arange(1, n + 1)
    dq[::7] = 0.0  # episodes that changed nothing
    dq[2000:2100] = 0.0  # and a stretch longer than the window: a gap in the line
    stats = _stats(dq)
    fig = plot_curves(stats, title="t")
    ax = fig.axes[3]  # the bottom-right panel (the twin axis of states seen comes after it)
    assert ax.get_yscale() == "log"
    (line,) = ax.get_lines()  # no per-episode values under it
    rolled = _naive_max(dq, 30)
    shown = line.get_ydata()
    assert np.array_equal(shown[rolled > 0], rolled[rolled > 0])
    assert np.isnan(shown[0]) and np.isnan(shown[2029:2101]).all()  # dq[0], dq[2100] are 0 too
    assert not np.isnan(shown[1:2029]).any() and not np.isnan(shown[2101:]).any()
    assert "30-episode max" in ax.get_ylabel()
    # the log scale spans the values drawn, not a floor under the zeros
    low, high = ax.get_ylim()
    assert low > rolled[rolled > 0].min() / 10 and high < rolled.max() * 10
    # the states-seen curve on the twin axis is unchanged: the cumulative count
    twin = fig.axes[4]
    assert np.array_equal(twin.get_lines()[0].get_ydata(), np.cumsum(stats["new_states"]))


def test_a_run_that_never_changed_q_draws_a_linear_panel_without_warnings():
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fig = plot_curves(_stats(np.zeros(50)), title="t")
        fig.canvas.draw()
    assert fig.axes[3].get_yscale() == "linear"
    assert [str(w.message) for w in caught] == []

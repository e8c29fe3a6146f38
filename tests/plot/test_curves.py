"""The learning-curve figure: its |dQ| panel shows a rolling maximum over the raw values."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.plot.curves import DQ_FLOOR, dq_window, moving_average, plot_curves, rolling_max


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


def test_the_dq_panel_draws_the_rolling_max_over_faint_raw_values():
    n = 3000
    rng = np.random.default_rng(1)
    dq = np.abs(rng.normal(size=n)) / np.arange(1, n + 1)
    dq[::7] = 0.0  # episodes that changed nothing sit on the floor of the log scale
    stats = {
        "steps": rng.integers(1, 30, n),
        "return": rng.normal(size=n),
        "success": rng.random(n) < 0.5,
        "max_dq": dq,
        "new_states": rng.integers(0, 3, n),
    }
    fig = plot_curves(stats, title="t")
    ax = fig.axes[3]  # the bottom-right panel (the twin axis of states seen comes after it)
    assert ax.get_yscale() == "log"
    raw, rolled = ax.get_lines()
    floored = np.maximum(dq, DQ_FLOOR)
    assert np.array_equal(raw.get_ydata(), floored)
    assert np.array_equal(rolled.get_ydata(), _naive_max(floored, 30))
    assert raw.get_alpha() < 0.5 and rolled.get_alpha() in (None, 1.0)
    assert raw.get_color() == rolled.get_color()
    assert "30-episode max" in ax.get_ylabel()
    # the states-seen curve on the twin axis is unchanged: the cumulative count
    twin = fig.axes[4]
    assert np.array_equal(twin.get_lines()[0].get_ydata(), np.cumsum(stats["new_states"]))

"""The Q-table: an open-addressing hash of state keys to 7 action values."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from qnav.learn.table import EMPTY, QTable, find, find_or_insert

BIG = 2**63 - 1


def insert(table: QTable, key: int) -> int:
    """Insert ``key`` the way the training loop does: make room first, then find or insert."""
    table.reserve(1)
    return int(find_or_insert(table.keys, table.size, np.int64(key)))


def fill(keys: list[int]) -> QTable:
    table = QTable(16, q_init=-2.5)
    for k in keys:
        r = insert(table, k)
        table.q[r] = [(k % 1000) + a / 8 for a in range(7)]
        table.visits[r] = [(k + a) % 3 for a in range(7)]
    return table


def test_insert_and_find():
    table = QTable(16)
    assert table.capacity == 16 and len(table) == 0
    keys = [0, 1, 5, 2**24 + 7, 2**40, 2**62 + 3, BIG]
    rows = [insert(table, k) for k in keys]
    assert len(set(rows)) == len(keys) and len(table) == len(keys)
    assert [table.row(k) for k in keys] == rows
    assert [insert(table, k) for k in keys] == rows  # found again, not inserted twice
    assert len(table) == len(keys)
    assert table.row(2) == -1 and table.values(2) is None
    assert table.values(5).tolist() == [0.0] * 7  # q_init
    table.q[table.row(5), 3] = 4.5
    values = table.values(5)
    values[3] = 99.0  # a copy
    assert table.q[table.row(5), 3] == 4.5


def test_capacity_is_a_power_of_two_and_load_stays_at_most_half():
    assert QTable(1000).capacity == 1024
    assert QTable(1).capacity == 16
    table = QTable(16)
    for k in range(5000):
        insert(table, k * 7919)
        assert 2 * len(table) <= table.capacity
    assert table.capacity == 16384


@given(
    st.sets(
        st.one_of(st.integers(0, 200), st.integers(0, 2**40), st.integers(2**62, BIG)),
        min_size=1,
        max_size=400,
    ),
    st.lists(st.integers(0, BIG), max_size=20),
)
def test_growth_keeps_every_entry(keys: set[int], probes: list[int]):
    order = sorted(keys, key=lambda k: (k * 2654435761) % 1000003)  # not sorted by key
    table = fill(order)
    assert len(table) == len(keys)
    assert table.capacity >= 2 * len(keys)
    for k in keys:
        r = table.row(k)
        assert r >= 0 and table.keys[r] == k
        assert table.q[r].tolist() == [(k % 1000) + a / 8 for a in range(7)]
        assert table.visits[r].tolist() == [(k + a) % 3 for a in range(7)]
    for k in probes:
        assert (table.row(k) >= 0) == (k in keys)
        assert (int(find(table.keys, np.int64(k))) >= 0) == (k in keys)
    # Unused rows hold q_init and no visits.
    unused = table.keys == EMPTY
    assert np.all(table.q[unused] == -2.5) and np.all(table.visits[unused] == 0)


@given(st.sets(st.integers(0, BIG), max_size=300))
def test_export_is_sorted_and_from_arrays_round_trips(keys: set[int]):
    table = fill(list(keys))
    k, q, n = table.export()
    assert k.tolist() == sorted(keys)
    assert q.shape == (len(keys), 7) and n.shape == (len(keys), 7)
    again = QTable.from_arrays(k, q, n, q_init=table.q_init)
    k2, q2, n2 = again.export()
    assert k2.tobytes() == k.tobytes() and q2.tobytes() == q.tobytes() and n2.tobytes() == n.tobytes()
    assert again.q_init == -2.5 and len(again) == len(keys)
    for key in keys:
        assert np.array_equal(again.values(key), table.values(key))


def test_greedy_ignores_untried_actions_and_stop():
    table = QTable(16)
    for key, q, visits in [
        # The untried action 1 and the tried stop have the best values: neither may win.
        (10, [5, 9, 1, 0, 0, 0, 100], [1, 0, 1, 0, 0, 0, 4]),
        (20, [0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0]),  # nothing tried
        (30, [-3, -2, -9, -1.5, -4, -8, 0], [2, 2, 2, 2, 2, 2, 0]),  # untried stop at 0 ignored
        (40, [0, 0, 0, 0, 0, 0, 7], [0, 0, 0, 0, 0, 0, 9]),  # only stop tried
        (50, [-1, 3, 3, 0, 0, 0, 0], [5, 1, 1, 0, 0, 0, 0]),  # tie: the lower index
    ]:
        r = insert(table, key)
        table.q[r], table.visits[r] = q, visits
    keys, best = table.greedy()
    assert keys.tolist() == [10, 20, 30, 40, 50]
    assert best.tolist() == [0, -1, 3, -1, 1]


def test_deepcopy_is_independent_and_keeps_everything():
    import copy

    table = fill([3, 17, 2**40])
    twin = copy.deepcopy(table)
    assert len(twin) == 3 and twin.capacity == table.capacity and twin.q_init == table.q_init
    for key in (3, 17, 2**40):
        assert np.array_equal(twin.values(key), table.values(key))
    twin.q[twin.row(17), 0] = 123.0
    insert(twin, 99)
    assert table.q[table.row(17), 0] != 123.0 and table.row(99) == -1 and len(table) == 3


def test_pickling_keeps_every_state_and_the_record_layout():
    import pickle

    table = fill([5, 2**33, 7, 123456789])
    again = pickle.loads(pickle.dumps(table))
    k, q, n = table.export()
    k2, q2, n2 = again.export()
    assert k2.tobytes() == k.tobytes() and q2.tobytes() == q.tobytes() and n2.tobytes() == n.tobytes()
    assert again.q_init == table.q_init and again.capacity >= table.capacity
    # The compiled loop is compiled for the record layout: a round trip must not change it.
    assert again.q.strides == table.q.strides and again.visits.strides == table.visits.strides

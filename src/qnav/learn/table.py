"""The Q-table: an open-addressing hash from an integer state key to a row of 7 action values.

Numpy arrays, so the compiled training loop can read and grow-check it without Python:
``keys[cap]`` (``EMPTY`` where unused), ``q[cap, 7]`` and ``visits[cap, 7]`` (the paper's n,
the number of updates of each state-action pair), views into one buffer of 128-byte records per
slot; the hash is :mod:`qnav.robot.hashing` (the capacity a power of two, the load kept at or below
one half).
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.robot.actions import N_ACTIONS
from qnav.robot.hashing import EMPTY, probe

__all__ = ["EMPTY", "QTable", "find", "find_or_insert"]


@numba.njit(cache=True, nogil=True)
def find(keys: np.ndarray, key: np.int64) -> np.int64:
    """Row of ``key`` in ``keys``, or -1 if absent."""
    i = probe(keys, key)
    return i if keys[i] == key else np.int64(-1)


@numba.njit(cache=True, nogil=True)
def find_or_insert(keys: np.ndarray, size: np.ndarray, key: np.int64) -> np.int64:
    """Row of ``key``, inserting it (``size[0] += 1``) if absent. The caller keeps load <= 1/2."""
    i = probe(keys, key)
    if keys[i] == EMPTY:
        keys[i] = key
        size[0] += 1
    return i


@numba.njit(cache=True, nogil=True)
def _rehash(old_keys, old_q, old_n, keys, q, n):  # type: ignore[no-untyped-def]
    size = np.zeros(1, dtype=np.int64)
    for i in range(old_keys.size):
        if old_keys[i] != EMPTY:
            j = find_or_insert(keys, size, old_keys[i])
            q[j] = old_q[i]
            n[j] = old_n[i]


#: Bytes of one state's record: its key, its 7 values and its 7 visit counts.
_RECORD = 128


def _records(cap: int, q_init: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(keys, q, visits)`` for ``cap`` slots: views (int64 ``(cap,)``, float64 and int64
    ``(cap, 7)``) into one buffer of 128-byte records aligned to 128 bytes. A slot's key and
    values share a cache line and its counts the next, which the processor fetches with it:
    the training loop is bound by these fetches, and separate arrays cost two more per step."""
    raw = np.empty(cap * _RECORD + _RECORD, dtype=np.uint8)
    skip = -raw.ctypes.data % _RECORD
    store = raw[skip : skip + cap * _RECORD].view(np.int64).reshape(cap, _RECORD // 8)
    keys = store[:, 0]
    q = store[:, 1 : 1 + N_ACTIONS].view(np.float64)
    visits = store[:, 8 : 8 + N_ACTIONS]
    keys[:] = EMPTY
    q[:] = q_init
    visits[:] = 0
    return keys, q, visits


class QTable:
    """Action values per state key. ``q_init`` fills the rows of states seen for the first time.

    ``keys`` (int64 ``(capacity,)``, ``EMPTY`` where unused), ``q`` (float64) and ``visits``
    (int64, both ``(capacity, 7)``) are views into one buffer of per-slot records (see
    :func:`_records`); a key's row is its slot.
    """

    def __init__(self, capacity: int = 1 << 12, q_init: float = 0.0) -> None:
        cap = 1 << max(4, int(capacity - 1).bit_length())
        self.q_init = float(q_init)
        self.keys, self.q, self.visits = _records(cap, self.q_init)
        self.size = np.zeros(1, dtype=np.int64)

    def __len__(self) -> int:
        return int(self.size[0])

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        # Pickle (multiprocessing, Ray) the seen states only, and rebuild the record layout.
        return _restore, (*self.export(), self.q_init, self.capacity)

    def __deepcopy__(self, memo: dict[int, object]) -> QTable:
        # Keep the record layout (a plain copy of the views would not, and the compiled loop
        # would be compiled again for the other layout).
        twin = QTable(self.capacity, self.q_init)
        twin.keys[:], twin.q[:], twin.visits[:], twin.size[:] = self.keys, self.q, self.visits, self.size
        return twin

    @property
    def capacity(self) -> int:
        return int(self.keys.size)

    def reserve(self, extra: int) -> None:
        """Grow (doubling) until ``extra`` more states fit at load <= 1/2."""
        need = 2 * (len(self) + int(extra))
        cap = self.capacity
        if need <= cap:
            return
        while cap < need:
            cap *= 2
        keys, q, n = _records(cap, self.q_init)
        _rehash(self.keys, self.q, self.visits, keys, q, n)
        self.keys, self.q, self.visits = keys, q, n

    def row(self, key: int) -> int:
        """Row of ``key`` or -1."""
        return int(find(self.keys, np.int64(key)))

    def values(self, key: int) -> np.ndarray | None:
        """The 7 action values of ``key`` (a copy), or ``None`` if the state was never seen."""
        r = self.row(key)
        return None if r < 0 else self.q[r].copy()

    # -- compact, ordered form: what model files store and tests compare ---------------------
    def export(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(keys, q, visits)`` of the seen states only, sorted by key (deterministic)."""
        used = self.keys != EMPTY
        keys = self.keys[used]
        order = np.argsort(keys, kind="stable")
        return keys[order], self.q[used][order], self.visits[used][order]

    @classmethod
    def from_arrays(cls, keys: np.ndarray, q: np.ndarray, visits: np.ndarray, q_init: float = 0.0) -> QTable:
        """Rebuild a table from :meth:`export`'s arrays."""
        table = cls(2 * len(keys) + 16, q_init)
        size = table.size
        for k, qv, nv in zip(keys, q, visits, strict=True):
            r = find_or_insert(table.keys, size, np.int64(k))
            table.q[r] = qv
            table.visits[r] = nv
        return table

    def greedy(self) -> tuple[np.ndarray, np.ndarray]:
        """The optimal state-action table: ``(keys, a*)`` with a* = argmax over tried actions.

        ``stop`` is never learned (it is the rule "stop at the goal"), so it is excluded; a state
        whose only tried action is none gets -1.
        """
        keys, q, visits = self.export()
        masked = np.where(visits[:, :-1] > 0, q[:, :-1], -np.inf)
        best = np.argmax(masked, axis=1)
        best[~np.isfinite(masked.max(axis=1))] = -1
        return keys, best


def _restore(keys: np.ndarray, q: np.ndarray, visits: np.ndarray, q_init: float, capacity: int) -> QTable:
    """The inverse of :meth:`QTable.__reduce__`."""
    table = QTable.from_arrays(keys, q, visits, q_init)
    table.reserve(capacity // 2 - len(table))
    return table

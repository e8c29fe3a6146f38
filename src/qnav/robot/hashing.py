"""The one open-addressing hash of int64 keys, compiled: the Q-table's states
(:mod:`qnav.learn.table`) and a drive's entered poses (:mod:`qnav.planners.entered`).

A table is an int64 array of a power-of-two size, :data:`EMPTY` where unused; a key's home slot
is its Fibonacci hash (the key times 2^64 over the golden ratio, the high bits), and a key that
finds its home taken goes to the next free slot (linear probing). The caller keeps the load at
or below one half, so a probe ends soon.
"""

from __future__ import annotations

import numba
import numpy as np

#: An unused slot (no key is negative).
EMPTY = np.int64(-1)
#: 2^64 divided by the golden ratio, odd: the Fibonacci hash's multiplier (and the seed mixer's
#: increment, :mod:`qnav.learn.rng`).
GOLDEN = np.uint64(0x9E3779B97F4A7C15)


@numba.njit(cache=True, nogil=True, inline="always")
def probe(keys: np.ndarray, key: np.int64) -> np.int64:
    """The slot of ``key`` in ``keys``, else the empty slot where it would go."""
    mask = np.int64(keys.size - 1)
    i = np.int64((np.uint64(key) * GOLDEN) >> np.uint64(20)) & mask
    while keys[i] != key and keys[i] != EMPTY:
        i = (i + 1) & mask
    return i

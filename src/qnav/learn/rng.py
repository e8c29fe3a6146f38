"""A small seeded random generator the compiled loops carry as explicit state.

xorshift64* (Vigna 2016) seeded through splitmix64: fast, good enough for exploration, and
its whole state is one ``uint64``, kept between compiled calls in an array of length 1, so a
run is reproducible from its seed and can be paused and resumed without touching any global
generator.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.robot.hashing import GOLDEN

_MUL = np.uint64(2685821657736338717)


def make_state(seed: int) -> np.ndarray:
    """A generator state for ``seed`` (any Python int), as a ``uint64`` array of length 1."""
    z = (int(seed) + int(GOLDEN)) & 0xFFFFFFFFFFFFFFFF  # splitmix64's increment
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    z ^= z >> 31
    return np.array([z or 1], dtype=np.uint64)


@numba.njit(cache=True, nogil=True, inline="always")
def next_u64(state: np.uint64) -> tuple[np.uint64, np.uint64]:
    """``(next state, 64 random bits)``. The state is a plain integer, so a compiled loop keeps it
    in a register and stores it back once."""
    x = state
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    return x, x * _MUL


@numba.njit(cache=True, nogil=True, inline="always")
def rand_below(state: np.uint64, n: int) -> tuple[np.uint64, np.int64]:
    """``(next state, a uniform integer in [0, n))`` for 1 <= n < 2**32, by Lemire's
    multiply-shift (no division; bias below n / 2**32)."""
    state, bits = next_u64(state)
    return state, np.int64(((bits >> np.uint64(32)) * np.uint64(n)) >> np.uint64(32))


@numba.njit(cache=True, nogil=True, inline="always")
def rand_unit(state: np.uint64) -> tuple[np.uint64, float]:
    """``(next state, a uniform float in [0, 1))``."""
    state, bits = next_u64(state)
    return state, float(bits >> np.uint64(11)) * (1.0 / 9007199254740992.0)

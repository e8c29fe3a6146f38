"""A binary min-heap of cells on arrays, keyed by pairs compared lexicographically, with
decrease-key (and increase-key) and removal of any cell: D* Lite's priority queue.

``hkey`` (``float64 (n, 2)``) and ``hnode`` (``int64 (n,)``) hold the queued keys and cells,
``pos`` (``int64``, one per cell) each cell's slot or -1 when not queued, and ``st[0]`` the size.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, inline="always")
def key_less(a1: float, a2: float, b1: float, b2: float) -> bool:
    """Key ``(a1, a2)`` before key ``(b1, b2)``, lexicographically."""
    return a1 < b1 or (a1 == b1 and a2 < b2)


@numba.njit(cache=True, nogil=True)
def _sift_up(hkey: np.ndarray, hnode: np.ndarray, pos: np.ndarray, i: int) -> None:
    k1 = hkey[i, 0]
    k2 = hkey[i, 1]
    u = hnode[i]
    while i > 0:
        p = (i - 1) >> 1
        if not key_less(k1, k2, hkey[p, 0], hkey[p, 1]):
            break
        hkey[i, 0] = hkey[p, 0]
        hkey[i, 1] = hkey[p, 1]
        hnode[i] = hnode[p]
        pos[hnode[i]] = i
        i = p
    hkey[i, 0] = k1
    hkey[i, 1] = k2
    hnode[i] = u
    pos[u] = i


@numba.njit(cache=True, nogil=True)
def _sift_down(hkey: np.ndarray, hnode: np.ndarray, pos: np.ndarray, i: int, size: int) -> None:
    k1 = hkey[i, 0]
    k2 = hkey[i, 1]
    u = hnode[i]
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and key_less(hkey[c + 1, 0], hkey[c + 1, 1], hkey[c, 0], hkey[c, 1]):
            c += 1
        if not key_less(hkey[c, 0], hkey[c, 1], k1, k2):
            break
        hkey[i, 0] = hkey[c, 0]
        hkey[i, 1] = hkey[c, 1]
        hnode[i] = hnode[c]
        pos[hnode[i]] = i
        i = c
    hkey[i, 0] = k1
    hkey[i, 1] = k2
    hnode[i] = u
    pos[u] = i


@numba.njit(cache=True, nogil=True)
def heap_set(
    hkey: np.ndarray, hnode: np.ndarray, pos: np.ndarray, st: np.ndarray, u: int, k1: float, k2: float
) -> None:
    """Insert ``u`` with key ``(k1, k2)``, or move it there if it is queued."""
    i = pos[u]
    if i < 0:
        i = st[0]
        st[0] = i + 1
        hkey[i, 0] = k1
        hkey[i, 1] = k2
        hnode[i] = u
        _sift_up(hkey, hnode, pos, i)
        return
    earlier = key_less(k1, k2, hkey[i, 0], hkey[i, 1])
    hkey[i, 0] = k1
    hkey[i, 1] = k2
    if earlier:
        _sift_up(hkey, hnode, pos, i)
    else:
        _sift_down(hkey, hnode, pos, i, st[0])


@numba.njit(cache=True, nogil=True)
def heap_remove(hkey: np.ndarray, hnode: np.ndarray, pos: np.ndarray, st: np.ndarray, u: int) -> None:
    i = pos[u]
    pos[u] = -1
    size = st[0] - 1
    st[0] = size
    if i == size:
        return
    hkey[i, 0] = hkey[size, 0]
    hkey[i, 1] = hkey[size, 1]
    hnode[i] = hnode[size]
    pos[hnode[i]] = i
    if i > 0 and key_less(hkey[i, 0], hkey[i, 1], hkey[(i - 1) >> 1, 0], hkey[(i - 1) >> 1, 1]):
        _sift_up(hkey, hnode, pos, i)
    else:
        _sift_down(hkey, hnode, pos, i, size)

"""Cell-linked neighbour list in 1D (counting sort of particles into cells of width ``cw``).

Neighbours of a particle at x with search radius R lie in cells ``c - k .. c + k`` with
``k = ceil(R / cw)``; variable smoothing lengths are handled by that k, not by resizing cells.
"""
import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def build_cells(x, n, x_lo, cw, cell_of, cell_start, cell_count, order):
    """Sort particles ``0..n-1`` into cells; fills ``cell_start``/``cell_count``/``order``.

    ``cell_start`` and ``cell_count`` have length ``ncell``; particles outside the range
    are clamped into the first or last cell (their distances are still exact).
    """
    ncell = cell_count.shape[0]
    for c in range(ncell):
        cell_count[c] = 0
    for i in range(n):
        c = int(math.floor((x[i] - x_lo) / cw))
        if c < 0:
            c = 0
        elif c >= ncell:
            c = ncell - 1
        cell_of[i] = c
        cell_count[c] += 1
    s = 0
    for c in range(ncell):
        cell_start[c] = s
        s += cell_count[c]
        cell_count[c] = 0
    for i in range(n):
        c = cell_of[i]
        order[cell_start[c] + cell_count[c]] = i
        cell_count[c] += 1


def allocate_cells(capacity, ncell):
    """Arrays for ``build_cells``: (cell_of, cell_start, cell_count, order, cell_hmax)."""
    return (np.zeros(capacity, np.int64), np.zeros(ncell, np.int64),
            np.zeros(ncell, np.int64), np.zeros(capacity, np.int64), np.zeros(ncell))


@njit(cache=True, nogil=True)
def cell_max_h(n, h, cell_of, cell_hmax):
    """Largest smoothing length in each cell (lets pair loops skip cells out of reach)."""
    for c in range(cell_hmax.shape[0]):
        cell_hmax[c] = 0.0
    for i in range(n):
        c = cell_of[i]
        if h[i] > cell_hmax[c]:
            cell_hmax[c] = h[i]

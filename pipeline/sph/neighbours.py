"""Cell-linked neighbour list in 1D (counting sort of particles into cells of width ``cw``).

Neighbours of a particle at x with search radius R lie in the cells that overlap
[x - R, x + R] (``cell_range``); variable smoothing lengths are handled by R, not by resizing
cells, and pair loops skip a cell whose nearest edge is out of reach of both the particle's
h and the cell's largest h (``cell_gap``, ``cell_max_h``).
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


@njit(cache=True, nogil=True, inline="always")
def cell_range(xi, radius, x_lo, cw, ncell):
    """First and last cell overlapping [xi - radius, xi + radius] (clamped to the grid)."""
    c0 = int(math.floor((xi - radius - x_lo) / cw))
    c1 = int(math.floor((xi + radius - x_lo) / cw))
    if c0 < 0:
        c0 = 0
    if c1 > ncell - 1:
        c1 = ncell - 1
    return c0, c1


@njit(cache=True, nogil=True, inline="always")
def cell_gap(xi, c, x_lo, cw, ncell):
    """Distance from xi to the nearest edge of cell c (0 inside it, and for the two end
    cells, which also hold any particle clamped into them)."""
    if c == 0 or c == ncell - 1:
        return 0.0
    left = x_lo + c * cw
    if xi < left:
        return left - xi
    right = left + cw
    if xi > right:
        return xi - right
    return 0.0


@njit(cache=True, nogil=True)
def gather_sorted(n_all, order, src, dst):
    """dst[idx] = src[order[idx]]: a field in cell order, for sequential pair loops."""
    for idx in range(n_all):
        dst[idx] = src[order[idx]]

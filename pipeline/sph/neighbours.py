"""Cell-linked neighbour list (counting sort of particles into square cells of width
``cw``), on a line or in a plane (``geometry``).

Neighbours of a particle at p with search radius R lie in the rows of cells that overlap
the box [p - R, p + R] (``geometry.row_range``) and, in each row, in a range of consecutive
cells (``geometry.row_cells``) whose particles are consecutive in ``order``. Variable
smoothing lengths are handled by R, not by resizing cells; pair loops skip a cell whose
nearest point is out of reach of both the particle's h and the cell's largest h
(``geometry.cell_gap``, ``cell_max_h``).

Bundles (named tuples, which numba passes and caches as one argument):

``CellGrid(lo, cw, shape)``
    lower corner (tuple of d_m floats), cell width, cells per axis (tuple of d_m ints);
    tuples, not arrays, so the pair loops keep them in registers.
``Cells(grid, cell_of, start, count, order, hmax, reach, spread, lane, blocks)``
    the grid and the list: each particle's cell, each cell's first slot and count in
    ``order`` (particle indices in cell order), its largest smoothing length and the
    largest smoothing length of any particle that can reach it (``cell_max_h``; ``spread``
    is that pass's working row in a plane, and with ``lane`` its queue on a line);
    ``blocks``: the bounds of the pair-force loop's blocks of slots (``momentum.pair_blocks``),
    one block per thread of numba's pool.
"""
from collections import namedtuple

import numpy as np
from numba import njit, prange

from .geometry import cell_index, dilate_max, point
from .state import threads

CellGrid = namedtuple("CellGrid", "lo cw shape")
Cells = namedtuple("Cells", "grid cell_of start count order hmax reach spread lane blocks")


def make_cells(lo, cw, shape, capacity):
    """A ``Cells`` bundle for ``capacity`` particles on the grid (lo, cw, shape)."""
    lo = tuple(float(v) for v in np.ravel(lo))
    shape = tuple(int(v) for v in np.ravel(shape))
    ncell = int(np.prod(shape))
    grid = CellGrid(lo, float(cw), shape)
    return Cells(grid, np.zeros(capacity, np.int64), np.zeros(ncell, np.int64),
                 np.zeros(ncell, np.int64), np.zeros(capacity, np.int64), np.zeros(ncell),
                 np.zeros(ncell), np.zeros(ncell), np.zeros(ncell, np.int64),
                 np.zeros(threads() + 1, np.int64))


def resize_cells(cells, capacity):
    """The same grid with per-particle arrays for ``capacity`` particles."""
    return cells._replace(cell_of=np.zeros(capacity, np.int64), order=np.zeros(capacity, np.int64))


@njit(cache=True, nogil=True, error_model="numpy")
def build_cells(x, n, cells):
    """Sort particles ``0..n-1`` into cells; fills ``cells.cell_of/start/count/order``."""
    count = cells.count
    start = cells.start
    ncell = count.shape[0]
    for c in range(ncell):
        count[c] = 0
    for i in range(n):
        c = cell_index(cells.grid, point(x, i))
        cells.cell_of[i] = c
        count[c] += 1
    s = 0
    for c in range(ncell):
        start[c] = s
        s += count[c]
        count[c] = 0
    for i in range(n):
        c = cells.cell_of[i]
        cells.order[start[c] + count[c]] = i
        count[c] += 1


@njit(cache=True, nogil=True, error_model="numpy")
def cell_max_h(n, h, cells):
    """Largest smoothing length in each cell, and of any particle that can reach each cell
    (``geometry.dilate_max``): pair loops search 2 max(h_i, reach) and skip cells out of
    reach of both h_i and the cell's largest h."""
    hmax = cells.hmax
    for c in range(hmax.shape[0]):
        hmax[c] = 0.0
    for i in range(n):
        c = cells.cell_of[i]
        if h[i] > hmax[c]:
            hmax[c] = h[i]
    dilate_max(cells.grid, hmax, cells.reach, cells.spread, cells.lane)


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def gather_sorted(n_all, order, src, dst):
    """dst[idx] = src[order[idx]]: a field in cell order, for sequential pair loops
    (a vector field's rows move together)."""
    for idx in prange(n_all):
        dst[idx] = src[order[idx]]

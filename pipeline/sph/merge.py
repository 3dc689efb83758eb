"""Coalescing of a light particle overrun by much heavier water (thin water under a bore),
on a line or in a plane: the counterpart of splitting (Vacondio, Rogers, Stansby, Mignosa
and Feldman 2013, "Variable resolution for SPH: a dynamic particle coalescing and
splitting scheme", Comput. Methods Appl. Mech. Engrg. 256, 132).

A fluid particle i is overrun when the particles at least ``ratio`` times heavier than it
hold more than half of its depth sum, with the pair kernel of the momentum equation
(the mean of both smoothing lengths' kernels, so a heavy particle counts as soon as its
own support reaches i, however small h_i has become):

    s_i = sum_j m_j Wbar_ij,   Wbar_ij = (W(r_ij, h_i) + W(r_ij, h_j)) / 2   (j = i included)
    overrun:  sum_{j heavy} m_j Wbar_ij > s_i / 2,   heavy: fluid, m_j >= ratio m_i

Then the water i carries is no longer its own: the heavier neighbours' kernels already put
more water at its position than it has. Left alone, it reads the heavy neighbour as a
point mass in its own small kernel, takes its pressure, and is thrown off the bore faster
than any wave of the flow (the 1e-6 m film under a dam break: 7.5 m/s where Ritter bounds
every speed by 2 sqrt(g h_l) = 6.26 m/s). It is merged into the heavy neighbour j of the
largest m_j Wbar_ij:

    m_j' = m_j + m_i,   m_j' v_j' = m_j v_j + m_i v_i,   m_j' C_j' = m_j C_j + m_i C_i

so water, momentum and solute are kept exactly and C stays within the bounds of the two
(a convex mean). j stays where it is (its mass centre moves by m_i / m_j' of the
separation, less than 1 / ratio of it), and its reference smoothing length follows its mass
(h0, h, cap, floor and reach times (m_j' / m_j)^(1 / d_m)), so its support keeps the same
number of neighbours. The energy of the relative motion is lost, as in the inelastic
collision of a bore with the water it overruns.

A ``ratio`` of 100 is far above what neighbours differ by in a resolved flow (a split
daughter is 1/7 of its parent; a Stoker bore over h_r / h_l = 0.05 has a ratio of 20 across
it and resolves it: the extremes matrix's rows).
"""
import math

from numba import njit

from .geometry import axpy, dim, dot, point, row_cells, row_range, separation, store, zero
from .kernels import w_shape
from .neighbours import CellGrid
from .state import FLUID, INACTIVE


@njit(cache=True, nogil=True, error_model="numpy")
def merge_candidates(n, kind, m, ratio, out):
    """Fluid particles of ``0..n-1`` at least ``ratio`` times lighter than the heaviest
    fluid particle, into ``out`` (as many as fit); returns how many there are."""
    m_max = 0.0
    for i in range(n):
        if kind[i] == FLUID and m[i] > m_max:
            m_max = m[i]
    k = 0
    for i in range(n):
        if kind[i] == FLUID and 0.0 < m[i] and m[i] * ratio <= m_max:
            if k < out.size:
                out[k] = i
            k += 1
    return k


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _pair_kernel(x, r, hi, hj):
    """2 Wbar_ij up to the kernel's constant: W(r, h_i) + W(r, h_j) with the normalisation
    1 / h^d_m (the constant cancels in the share)."""
    dm = dim(x)
    return (w_shape(r / hi) / hi ** dm + w_shape(r / hj) / hj ** dm)


@njit(cache=True, nogil=True, error_model="numpy")
def overrun_by(i, n, p, cells, ratio):
    """The fluid particle that particle ``i`` is overrun by (the heavy neighbour of the
    largest m_j Wbar_ij), or -1 if the heavy neighbours hold half its depth sum or less.
    Uses the cell list of the particles' current positions (wall ghosts, slots ``n`` on,
    count in the sum but are never merged into)."""
    x = p.x
    m = p.m
    h = p.h
    kind = p.kind
    grid = CellGrid(cells.grid.lo, cells.grid.cw, cells.grid.shape)
    pi = point(x, i)
    hi = h[i]
    c_i = cells.cell_of[i]
    radius = 2.0 * max(hi, cells.reach[c_i])
    heavy_min = ratio * m[i]
    total = 0.0
    heavy = 0.0
    best = -1
    best_w = 0.0
    r0, r1 = row_range(grid, pi, radius)
    for row in range(r0, r1 + 1):
        c0, c1 = row_cells(grid, pi, radius, row)
        for idx in range(cells.start[c0], cells.start[c1] + cells.count[c1]):
            j = cells.order[idx]
            if j < n and kind[j] == INACTIVE:
                continue
            d = separation(pi, point(x, j))
            r = math.sqrt(dot(d, d))
            hj = h[j]
            if r >= 2.0 * max(hi, hj):
                continue
            w = m[j] * _pair_kernel(x, r, hi, hj)
            total += w
            if m[j] >= heavy_min:
                heavy += w
                if j < n and kind[j] == FLUID and w > best_w:
                    best_w = w
                    best = j
    if heavy > 0.5 * total:
        return best
    return -1


@njit(cache=True, nogil=True, error_model="numpy")
def merge_into(i, j, p):
    """Merge particle ``i`` into particle ``j`` (mass, momentum and solute kept; j's
    smoothing lengths follow its mass) and deactivate i (mass 0, kind -1)."""
    mi = p.m[i]
    mj = p.m[j]
    mt = mi + mj
    dm = dim(p.x)
    vj = point(p.v, j)
    store(p.v, j, axpy(vj, mi / mt, separation(point(p.v, i), vj)))
    for t in range(p.conc.shape[0]):
        p.conc[t, j] = (mj * p.conc[t, j] + mi * p.conc[t, i]) / mt
    f = (mt / mj) ** (1.0 / dm)
    p.h0[j] *= f
    p.h[j] *= f
    p.h_cap[j] *= f
    p.h_floor[j] *= f
    p.reach[j] *= f
    p.m[j] = mt
    p.kind[i] = INACTIVE
    p.m[i] = 0.0
    p.rho[i] = 1.0
    store(p.v, i, zero(p.x))


@njit(cache=True, nogil=True, error_model="numpy")
def merge_overrun(n, p, cells, ratio, candidates, count):
    """Merge each overrun particle among ``candidates[:count]`` into the particle it is
    overrun by, in turn (one already merged this pass is skipped, and so is one whose
    dominant neighbour was: the next step looks again). Returns the number merged."""
    merged = 0
    for k in range(count):
        i = candidates[k]
        if p.kind[i] != FLUID:
            continue
        j = overrun_by(i, n, p, cells, ratio)
        if j < 0 or p.kind[j] != FLUID:
            continue
        merge_into(i, j, p)
        merged += 1
    return merged

"""Depth by density summation with variable smoothing length (paper eqs. 22-23, 13).

    rho_i = sum_j m_j W(x_i - x_j, h_i),     h_i = h0_i (rho0_i / rho_i)^(1/d_m)   (geometry.smoothing_length)

solved per particle by Newton-Raphson on f(rho) = rho - s(rho), with the exact
derivative f'(rho) = 1 - s/rho + beta_i, each update clamped to [rho/2, 2 rho]
(MODEL.md section 2). The correction factor

    beta_i = -(1 / (d_m rho_i)) sum_j m_j r_ij dW(r_ij, h_i)/dr

is 1 on a uniform lattice. Both sums are divided by ``lattice_sum`` (S of
``kernels.lattice_sum``: 1.00347 for h = 1.3 dx), so the depth of uniform water on the initial
lattice is exact instead of 0.35 % high (going past the paper: it removed the 0.34 % error of
the Stoker middle depth). Where h would exceed ``h_cap_i`` (a drying front, MODEL.md
section 8), or fall below ``h_floor_i`` (a thin film overrun by deep water: in 1D
h = h0 rho0 / rho would shrink 1000-fold under a bore over a 1 mm film, and the time step
with it), h is held at that bound, rho is the plain sum at that h and beta = 1 (h no
longer depends on rho, so the grad-h correction vanishes).

A light particle beside a much heavier one (a film overrun by a bore: mass ratio 1e6 for
h_r / h_l = 1e-6) sums the heavy neighbour j with the kernel at ``HEAVY_H_RATIO`` h_j
wherever that is wider than its own h_i (and the pressure pair of ``momentum`` uses the same
kernel for that side of the pair). With h_i alone (held at its floor, 0.026 m against h_j =
3.25 m at the front of the extremes matrix's dam break) the heavy particle is a point mass
in i's kernel: at closest approach the film particle's depth read 0.56 m beside a deep
particle of 0.027 m; the viscosity (approaching pairs only) stops the approach, and the
potential energy g d_i / 2 it cannot take is given back on separation, a rebound to 7.3 m/s
off a front moving at 4.97 (exact bound 2 sqrt(g h_l) = 6.26). Summed at the heavy
particle's resolution, i reads the depth the heavy particle carries there. That sum is
held fixed in h_i: it leaves beta's sum and enters the grad-h factor as its share of the
density, Omega_i = held_i / rho_i + beta_i (1 - dh/drho d rho/dh at the root), so the pair
force stays the gradient of the summed density. h_j is the previous step's (the pair loop
uses the new one). Pairs of comparable h, and every pair of a scene without a 10-fold jump
of h between heavier and lighter neighbours, are summed as before.
"""
from numba import njit, prange

from .geometry import dim, distance, dot, kernel_norm, point, row_cells, row_range, separation
from .geometry import smoothing_length
from .kernels import FAST, dw_shape, w_shape
from .neighbours import CellGrid

#: a heavier neighbour j (m_j > m_i) is summed in i's density, and enters the pressure pair
#: on i's side, with the kernel at this fraction of h_j where that exceeds h_i. 0.1 leaves
#: the contacts of case 5b and of the Stoker scenes (h ratio 0.2 and 0.1 across them)
#: alone and keeps the dam breaks h_r / h_l = 1e-3 and 0.05 within 0.001 of their depth
#: errors; 0.2 put h_r / h_l = 1e-3 to 0.023 (bound 0.02), 1 (the heavier particle's h)
#: put 1e-3, 0.05 and 0.99 over their bounds
HEAVY_H_RATIO = 0.1


@njit(cache=True, nogil=True, inline="always")
def _sums(xs, ms, ihs, grid, start, count, pi, hi, mi, radius):
    """(sum_j m_j w(q), sum_j m_j r dw(q), held) over the neighbours within ``radius`` of p:
    the first two over the neighbours within 2 h of p summed at h (kernel shapes in
    q = r / h; the normalisation is applied by the caller), ``held`` the sum of m_j W over
    the heavier neighbours (m_j > mi) summed at HEAVY_H_RATIO h_j > h (normalised, without
    the lattice sum). ``ihs``: 1 / h in cell order."""
    inv_h = 1.0 / hi
    s = 0.0
    sr = 0.0
    held = 0.0
    r_max2 = 4.0 * hi * hi
    r0, r1 = row_range(grid, pi, radius)
    for row in range(r0, r1 + 1):
        c0, c1 = row_cells(grid, pi, radius, row)
        # the cells of a row are consecutive in cell order: one flat loop over them
        for idx in range(start[c0], start[c1] + count[c1]):
            d = separation(pi, point(xs, idx))
            r2 = dot(d, d)
            mw = ms[idx]
            if mw > mi and HEAVY_H_RATIO > hi * ihs[idx]:     # held at HEAVY_H_RATIO h_j
                hh = HEAVY_H_RATIO / ihs[idx]
                if r2 < 4.0 * hh * hh:
                    held += mw * kernel_norm(xs, hh) * w_shape(distance(d) / hh)
                continue
            if r2 >= r_max2:         # out of the support: no square root, no shapes
                continue
            r = distance(d)
            q = r * inv_h
            s += mw * w_shape(q)
            sr += mw * r * dw_shape(q)
    return s, sr, held


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def summation_density(n, p, sc, cells, tol, max_iter, lattice_sum):
    """Solve density, smoothing length and beta of particles ``0..n-1`` of the state
    ``p`` in place (``sc.xs``, ``sc.ms``: positions and masses in cell order).

    ``p.rho`` holds the initial guess on entry. Neighbours include ghosts (all particles
    in the cell list). Buffer particles keep the rho and h their boundary imposes; their
    beta is still the sum at that h, so the pressure pairs across the section match the
    fluid's. Returns the largest number of Newton iterations used.

    ``sc.ihs`` is filled with 1 / h of the state on entry in cell order (the heavier
    neighbours' h_j, ``HEAVY_H_RATIO``; the pair loop refills it after). The search
    reaches 2 HEAVY_H_RATIO ``cells.reach`` of the particle's cell, the previous step's
    reach: it covers every j with r < 2 h_j then, and j has moved far less than
    2 (1 - HEAVY_H_RATIO) h_j since.
    """
    # one field per statement: a parallel loop loses its writes to arrays taken from a
    # named tuple in one tuple assignment (numba 0.68)
    kind = p.kind
    x = p.x
    rho = p.rho
    h = p.h
    beta = p.beta
    capped = p.capped
    h0_ = p.h0
    rho0_ = p.rho0
    h_cap_ = p.h_cap
    h_floor_ = p.h_floor
    xs = sc.xs
    ms = sc.ms
    start = cells.start
    count = cells.count
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    m = p.m
    ihs = sc.ihs
    order = cells.order
    reach = cells.reach
    cell_of = cells.cell_of
    n_all = start[start.shape[0] - 1] + count[count.shape[0] - 1]
    for idx in prange(n_all):
        ihs[idx] = 1.0 / h[order[idx]]
    dm = dim(x)
    worst = 0
    for i in prange(n):
        k = kind[i]
        if k < 0:
            continue
        grid = CellGrid(lo, cw, shape)
        pi = point(x, i)
        mi = m[i]
        reach_h = HEAVY_H_RATIO * reach[cell_of[i]]
        if k > 0:
            hb = h[i]
            s, sr, held = _sums(xs, ms, ihs, grid, start, count, pi, hb, mi,
                                2.0 * max(hb, reach_h))
            beta[i] = (held - sr * kernel_norm(x, hb) / (hb * dm)) / (lattice_sum * rho[i])
            continue
        r_i = rho[i]
        h0 = h0_[i]
        rho0 = rho0_[i]
        h_cap = h_cap_[i]
        h_floor = h_floor_[i]
        it_used = 0
        hi = smoothing_length(x, h0, rho0, r_i)
        cap = False
        b_i = 1.0
        for it in range(max_iter):
            it_used = it + 1
            hi = smoothing_length(x, h0, rho0, r_i)
            cap = hi > h_cap or hi < h_floor          # held at its cap or its floor
            if hi > h_cap:
                hi = h_cap
            elif hi < h_floor:
                hi = h_floor
            s, sr, held = _sums(xs, ms, ihs, grid, start, count, pi, hi, mi,
                                2.0 * max(hi, reach_h))
            a = kernel_norm(x, hi) / lattice_sum     # W = a w(q), dW/dr = a / h dw(q)
            s *= a
            sr *= a / hi
            held *= 1.0 / lattice_sum               # held in h_i: no share in f'(rho)
            if cap:
                r_new = s + held
                b_i = 1.0
            else:
                b_i = -sr / (dm * r_i)
                fp = 1.0 - s / r_i + b_i
                f = r_i - s - held
                b_i += held / r_i                   # Omega_i at the root (0 without held pairs)
                if fp > 0.0:
                    r_new = r_i - f / fp
                else:
                    r_new = s + held
                if r_new < 0.5 * r_i:
                    r_new = 0.5 * r_i
                elif r_new > 2.0 * r_i:
                    r_new = 2.0 * r_i
            # Newton converges quadratically: after a relative step d the error of r_new is
            # O(d^2), so d^2 <= tol / 100 already meets tol (beta then lags r_new by O(d),
            # at most 1e-4 relative for tol = 1e-6: 5a/5b errors unchanged to 3 digits,
            # one pass saved per step for most particles)
            d = abs(r_new - r_i)
            done = d <= tol * r_i or d * d <= 0.01 * tol * r_i * r_i
            r_i = r_new
            if done:
                break
        rho[i] = r_i
        if cap:
            h[i] = hi
        else:
            hh = smoothing_length(x, h0, rho0, r_i)
            h[i] = min(max(hh, h_floor), h_cap)
        beta[i] = b_i
        capped[i] = cap
        worst = max(worst, it_used)
    return worst

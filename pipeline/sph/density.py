"""Depth by density summation with variable smoothing length (paper eqs. 22-23, 13).

    rho_i = sum_j m_j W(x_i - x_j, h_i),     h_i = h0_i (rho0_i / rho_i)^(1/d_m)   (geometry.smoothing_length)

solved per particle by Newton-Raphson on f(rho) = rho - s(rho), with the exact
derivative f'(rho) = 1 - s/rho + beta_i, each update clamped to [rho/2, 2 rho]
(MODEL.md section 2). The correction factor

    beta_i = -(1 / (d_m rho_i)) sum_j m_j r_ij dW(r_ij, h_i)/dr

is 1 on a uniform lattice. Both sums are divided by ``lattice_sum`` (S of
``kernels.lattice_sum``: 1.00347 for h = 1.3 dx), so the depth of uniform water on the initial
lattice is exact instead of 0.35 % high (going past the paper: it removed the 0.34 % error of
the Stoker middle depth). The pair pressure is divided by S as well
(``momentum.gather_pair_fields``), so the force stays the gradient of this depth's energy.
Where h would exceed ``h_cap_i`` (a drying front, MODEL.md section 8), or fall below
``h_floor_i`` (a thin film overrun by deep water: in 1D h = h0 rho0 / rho would shrink
1000-fold under a bore over a 1 mm film, and the time step with it), h is held at that
bound, rho is the plain sum at that h and beta = 1 (h no longer depends on rho, so the
grad-h correction vanishes).
"""
from numba import njit, prange

from .geometry import dim, distance, dot, kernel_norm, point, row_cells, row_range, separation
from .geometry import smoothing_length
from .kernels import FAST, dw_shape, w_shape
from .neighbours import CellGrid


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _sums(xs, ms, grid, start, count, pi, hi):
    """(sum_j m_j w(q), sum_j m_j r dw(q)) over the neighbours within 2 h of p (kernel
    shapes in q = r / h; the normalisation is applied by the caller)."""
    inv_h = 1.0 / hi
    s = 0.0
    sr = 0.0
    radius = 2.0 * hi
    r_max2 = radius * radius
    r0, r1 = row_range(grid, pi, radius)
    for row in range(r0, r1 + 1):
        c0, c1 = row_cells(grid, pi, radius, row)
        # the cells of a row are consecutive in cell order: one flat loop over them
        for idx in range(start[c0], start[c1] + count[c1]):
            d = separation(pi, point(xs, idx))
            r2 = dot(d, d)
            if r2 >= r_max2:         # out of the support: no square root, no shapes
                continue
            r = distance(d)
            q = r * inv_h
            mw = ms[idx]
            s += mw * w_shape(q)
            sr += mw * r * dw_shape(q)
    return s, sr


@njit(cache=True, nogil=True, error_model="numpy", parallel=True, fastmath=FAST)
def summation_density(n, n_all, p, sc, cells, tol, max_iter, lattice_sum):
    """Solve density, smoothing length and beta of particles ``0..n-1`` of the state
    ``p`` in place (``sc.xs``, ``sc.ms``: positions and masses in cell order, ``n_all``
    slots, ghosts included).

    ``p.rho`` holds the initial guess on entry. Neighbours include ghosts (all particles
    in the cell list). Buffer particles keep the rho and h their boundary imposes; their
    beta is still the sum at that h, so the pressure pairs across the section match the
    fluid's. Returns the largest number of Newton iterations used.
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
    order = cells.order
    dm = dim(x)
    worst = 0
    # in cell order: a particle's neighbours are near its own slot in xs, ms
    for ii in prange(n_all):
        i = order[ii]
        if i >= n:
            continue                                  # a wall ghost
        k = kind[i]
        if k < 0:
            continue
        grid = CellGrid(lo, cw, shape)
        pi = point(xs, ii)
        if k > 0:
            hb = h[i]
            s, sr = _sums(xs, ms, grid, start, count, pi, hb)
            beta[i] = -sr * kernel_norm(x, hb) / (hb * lattice_sum) / (dm * rho[i])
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
            s, sr = _sums(xs, ms, grid, start, count, pi, hi)
            a = kernel_norm(x, hi) / lattice_sum     # W = a w(q), dW/dr = a / h dw(q)
            s *= a
            sr *= a / hi
            if cap:
                r_new = s
                b_i = 1.0
            else:
                b_i = -sr / (dm * r_i)
                fp = 1.0 - s / r_i + b_i
                f = r_i - s
                if fp > 0.0:
                    r_new = r_i - f / fp
                else:
                    r_new = s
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

"""Depth by density summation with variable smoothing length (paper eqs. 22-23, 13).

    rho_i = sum_j m_j W(x_i - x_j, h_i),     h_i = h0_i (rho0_i / rho_i)^(1/d_m)

solved per particle by Newton-Raphson on f(rho) = rho - s(rho), with the exact
derivative f'(rho) = 1 - s/rho + beta_i, each update clamped to [rho/2, 2 rho]
(MODEL.md section 2). The correction factor

    beta_i = -(1 / (d_m rho_i)) sum_j m_j r_ij dW(r_ij, h_i)/dr

is 1 on a uniform lattice. Both sums are divided by ``lattice_sum`` (S of
``kernels.lattice_sum``: 1.00347 for h = 1.3 dx), so the depth of uniform water on the initial
lattice is exact instead of 0.35 % high (going past the paper: it removed the 0.34 % error of
the Stoker middle depth). Where h would exceed ``h_cap_i`` (a drying front, MODEL.md
section 8) h is held at the cap, rho is the plain sum at that h and beta = 1 (h no
longer depends on rho, so the grad-h correction vanishes).
"""
import math

from numba import njit, prange

from .kernels import FAST, dw_shape, w_shape
from .neighbours import cell_range


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def summation_density(n, kind, x, xs, ms, rho, h, beta, h0, rho0, h_cap, capped,
                      cell_of, cell_start, cell_count, order, cell_hmax, x_lo, cw, tol, max_iter,
                      lattice_sum):
    """Solve density, smoothing length and beta of fluid particles ``0..n-1`` in place.

    ``rho`` holds the initial guess on entry. Neighbours include ghosts (all particles in
    the cell list). Returns the largest number of Newton iterations used.
    """
    ncell = cell_count.shape[0]
    worst = 0
    for i in prange(n):
        if kind[i] < 0:
            continue
        if kind[i] > 0:
            # buffer particle: rho and h are imposed by its boundary; beta is still the
            # sum at that h, so the pressure pairs across the section match the fluid's
            hb = h[i]
            c0, c1 = cell_range(x[i], 2.0 * hb, x_lo, cw, ncell)
            sr = 0.0
            for idx in range(cell_start[c0], cell_start[c1] + cell_count[c1]):
                r = abs(x[i] - xs[idx])
                sr += ms[idx] * r * dw_shape(r / hb)
            beta[i] = -sr / (hb * hb * lattice_sum) / rho[i]
            continue
        r_i = rho[i]
        xi = x[i]
        it_used = 0
        hi = h0[i] * rho0[i] / r_i
        cap = False
        b_i = 1.0
        for it in range(max_iter):
            it_used = it + 1
            hi = h0[i] * rho0[i] / r_i
            cap = hi > h_cap[i]
            if cap:
                hi = h_cap[i]
            c0, c1 = cell_range(xi, 2.0 * hi, x_lo, cw, ncell)
            inv_h = 1.0 / hi
            s = 0.0
            sr = 0.0
            # cells are consecutive in ``order``: one flat loop over cells c0..c1
            # (xs, ms: positions and masses in cell order, so the loop is sequential)
            for idx in range(cell_start[c0], cell_start[c1] + cell_count[c1]):
                r = abs(xi - xs[idx])
                q = r * inv_h        # shapes vanish for q >= 2: no branch
                mw = ms[idx]
                s += mw * w_shape(q)
                sr += mw * r * dw_shape(q)
            s *= inv_h / lattice_sum            # 1D: W = w_shape / h, dW/dr = dw_shape / h^2
            sr *= inv_h * inv_h / lattice_sum
            if cap:
                r_new = s
                b_i = 1.0
            else:
                b_i = -sr / r_i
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
            h[i] = h_cap[i]
        else:
            hh = h0[i] * rho0[i] / r_i
            h[i] = hh if hh < h_cap[i] else h_cap[i]
        beta[i] = b_i
        capped[i] = cap
        worst = max(worst, it_used)
    return worst

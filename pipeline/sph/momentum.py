"""Internal force of the variational SWE-SPH momentum equation (paper eqs. 11-15,
MODEL.md section 3) with the Ata-Soulaimani artificial viscosity.

With p = rho_w g d^2 / 2 the pressure term collapses to

    dv_i/dt = - sum_j m_j [ g/(2 rho_w) (grad_i W(x_ij, h_i)/beta_i + grad_i W(x_ij, h_j)/beta_j)
                            + Pi_ij grad_i Wbar_ij ]

    Pi_ij = - c_ij (v_ij . x_ij) / (rho_ij sqrt(|x_ij|^2 + eta^2))   if v_ij . x_ij < 0, else 0
    c_ij = (sqrt(g d_i) + sqrt(g d_j))/2,  rho_ij = (rho_i + rho_j)/2,  eta = 0.01 dx0

Wbar_ij is the mean of the kernels at h_i and h_j. Bed slope and friction are separate terms.
"""
import math

from numba import njit, prange

from .kernels import FAST, dw_shape
from .neighbours import cell_gap, cell_range


@njit(cache=True, nogil=True, parallel=True)
def pair_coefficients(n_all, rho, h, beta, g, rho_w, inv_h, pc, csnd):
    """Per-particle factors of the pair loop (ghosts included): 1/h, g/(2 rho_w beta) and
    the wave speed sqrt(g d), so the loop does no division or square root per particle."""
    gp = g / (2.0 * rho_w)
    for i in prange(n_all):
        inv_h[i] = 1.0 / h[i]
        pc[i] = gp / beta[i]
        csnd[i] = math.sqrt(g * rho[i] / rho_w)


@njit(cache=True, nogil=True)
def gather_pair_fields(n_all, order, v, rho, inv_h, pc, csnd, vs, rhos, ihs, pcs, css):
    """The j-side fields of the pair loop in cell order (x and m are gathered already)."""
    for idx in range(n_all):
        j = order[idx]
        vs[idx] = v[j]
        rhos[idx] = rho[j]
        ihs[idx] = inv_h[j]
        pcs[idx] = pc[j]
        css[idx] = csnd[j]


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def internal_acceleration(n, kind, x, v, rho, h, inv_h, pc, csnd, xs, vs, ms, rhos, ihs, pcs, css,
                          g, rho_w, eta, viscosity, cell_start, cell_count, cell_hmax, x_lo, cw, h_max,
                          acc, drho):
    """Write the pressure (+ viscosity) acceleration of fluid particles 0..n-1 into ``acc``.

    The j side is read in cell order (``xs, vs, ms, ...``: sequential memory access).
    The same loop gives the grad-h continuity equation
    D rho_i / Dt = (1 / beta_i) sum_j m_j v_ij . grad_i W(x_ij, h_i) into ``drho``: it only
    predicts the density of the next step, the Newton-Raphson starting guess.
    """
    ncell = cell_count.shape[0]
    av = 1.0 if viscosity else 0.0
    inv_gp = 2.0 * rho_w / g           # pc = g / (2 rho_w beta): drho needs 1 / beta
    eta2 = eta * eta
    for i in prange(n):
        if kind[i] != 0:
            acc[i] = 0.0
            drho[i] = 0.0
            continue
        xi = x[i]
        hi = h[i]
        inv_hi = inv_h[i]
        pci = pc[i]
        vi = v[i]
        rhoi = rho[i]
        csi = csnd[i]
        a = 0.0
        dr = 0.0
        c0, c1 = cell_range(xi, 2.0 * max(hi, h_max), x_lo, cw, ncell)
        for c in range(c0, c1 + 1):
            if cell_gap(xi, c, x_lo, cw, ncell) >= 2.0 * max(hi, cell_hmax[c]):
                continue
            for idx in range(cell_start[c], cell_start[c] + cell_count[c]):
                dx_ = xi - xs[idx]
                r = abs(dx_)
                ihj = ihs[idx]
                if r * min(inv_hi, ihj) >= 2.0 or r == 0.0:
                    continue
                e = 1.0 if dx_ > 0.0 else -1.0
                dwi = dw_shape(r * inv_hi) * inv_hi * inv_hi     # 1D: dW/dr = dw_shape / h^2
                dwj = dw_shape(r * ihj) * ihj * ihj
                vij = vi - vs[idx]
                f = dwi * pci + dwj * pcs[idx]
                vdotx = vij * dx_
                if vdotx < 0.0:
                    pi_ij = -av * (csi + css[idx]) * vdotx / (
                        (rhoi + rhos[idx]) * math.sqrt(r * r + eta2))
                    f += pi_ij * 0.5 * (dwi + dwj)
                mj = ms[idx] * e
                a -= mj * f
                dr += mj * vij * dwi
        acc[i] = a
        drho[i] = dr * pci * inv_gp

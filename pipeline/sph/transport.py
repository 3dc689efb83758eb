"""Solute diffusion (paper eqs. 24-28, MODEL.md section 5).

    DC_i/Dt = sum_j (m_j / (rho_i rho_j)) (4 K_i K_j / (K_i + K_j)) (C_i - C_j) F_ij
    F_ij    = (x_i - x_j) . grad_i W(x_ij, h_ij) / (|x_ij|^2 + eta^2),  eta = 0.01 h_ij
    K_i     = rho_i Du,  h_ij = (h_i + h_j)/2

The pair terms are antisymmetric, so the solute mass sum_i m_i C_i is conserved to
round-off (mirror ghosts included: the pair (i, ghost of j) cancels (j, ghost of i)).
Advection is the particles' own motion: with Du = 0 nothing here is evaluated.
"""
import math

from numba import njit, prange

from .kernels import dwdr


@njit(cache=True, nogil=True, parallel=True)
def diffusion_rate(n, x, m, rho, h, conc, du, cell_of, cell_start, cell_count, order,
                   cell_hmax, cw, h_max, dcdt):
    """Write DC/Dt of one tracer (concentration ``conc``, uniform ``du``) into ``dcdt``."""
    ncell = cell_count.shape[0]
    k = int(math.ceil(2.0 * h_max / cw))
    for i in prange(n):
        xi = x[i]
        ci = cell_of[i]
        ki = rho[i] * du
        s = 0.0
        for c in range(max(0, ci - k), min(ncell - 1, ci + k) + 1):
            gap = (abs(c - ci) - 1) * cw
            if gap > 0.0 and gap >= 2.0 * max(h[i], cell_hmax[c]):
                continue
            for idx in range(cell_start[c], cell_start[c] + cell_count[c]):
                j = order[idx]
                if j == i:
                    continue
                dx_ = xi - x[j]
                r = abs(dx_)
                hij = 0.5 * (h[i] + h[j])
                if r >= 2.0 * hij:
                    continue
                kj = rho[j] * du
                eta = 0.01 * hij
                f = r * dwdr(r, hij, 1) / (r * r + eta * eta)
                s += m[j] / (rho[i] * rho[j]) * (4.0 * ki * kj / (ki + kj)) * (conc[i] - conc[j]) * f
        dcdt[i] = s

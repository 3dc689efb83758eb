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

from .kernels import dw_shape


@njit(cache=True, nogil=True, parallel=True)
def internal_acceleration(n, x, v, m, rho, h, beta, g, rho_w, eta, viscosity,
                          cell_of, cell_start, cell_count, order, cell_hmax, cw, h_max, acc, drho):
    """Write the pressure (+ viscosity) acceleration of fluid particles 0..n-1 into ``acc``.

    The same pair loop gives the grad-h continuity equation
    D rho_i / Dt = (1 / beta_i) sum_j m_j v_ij . grad_i W(x_ij, h_i) into ``drho``: it only
    predicts the density of the next step, the Newton-Raphson starting guess.
    """
    ncell = cell_count.shape[0]
    gp = g / (2.0 * rho_w)
    k = int(math.ceil(2.0 * h_max / cw))
    for i in prange(n):
        xi = x[i]
        hi = h[i]
        inv_hi = 1.0 / hi
        inv_bi = 1.0 / beta[i]
        ci_snd = math.sqrt(g * rho[i] / rho_w)
        ci = cell_of[i]
        a = 0.0
        dr = 0.0
        for c in range(max(0, ci - k), min(ncell - 1, ci + k) + 1):
            gap = (abs(c - ci) - 1) * cw
            if gap > 0.0 and gap >= 2.0 * max(hi, cell_hmax[c]):
                continue
            for idx in range(cell_start[c], cell_start[c] + cell_count[c]):
                j = order[idx]
                if j == i:
                    continue
                dx_ = xi - x[j]
                r = abs(dx_)
                hj = h[j]
                if r >= 2.0 * max(hi, hj) or r == 0.0:
                    continue
                e = 1.0 if dx_ > 0.0 else -1.0
                inv_hj = 1.0 / hj
                dwi = dw_shape(r * inv_hi) * inv_hi * inv_hi     # 1D: dW/dr = dw_shape / h^2
                dwj = dw_shape(r * inv_hj) * inv_hj * inv_hj
                f = gp * (dwi * inv_bi + dwj / beta[j])
                if viscosity:
                    vdotx = (v[i] - v[j]) * dx_
                    if vdotx < 0.0:
                        cj_snd = math.sqrt(g * rho[j] / rho_w)
                        pi_ij = -0.5 * (ci_snd + cj_snd) * vdotx / (
                            0.5 * (rho[i] + rho[j]) * math.sqrt(r * r + eta * eta))
                        f += pi_ij * 0.5 * (dwi + dwj)
                a -= m[j] * f * e
                dr += m[j] * (v[i] - v[j]) * dwi * e
        acc[i] = a
        drho[i] = dr * inv_bi

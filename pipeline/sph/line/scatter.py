"""Particle fields to a regular grid on a line (scatter form; particles carry their own h).

Shepard-normalised interpolation

    f(x_g) = sum_j V_j f_j W(x_g - x_j, h_j) / sum_j V_j W(x_g - x_j, h_j),   V_j = m_j / rho_j

and the SPH summation of the depth itself, d(x_g) = sum_j m_j W(x_g - x_j, h_j) / rho_w,
which integrates to the water volume exactly and tapers over the kernel support beyond the
last particle of a front instead of ending in a step. A grid point no kernel reaches is dry.
"""
import math

from numba import njit

from ..kernels import w_shape


@njit(cache=True, nogil=True, error_model="numpy")
def scatter_sums(n_all, x, m, rho, h, fields, xg0, dxg, ngrid, sum_vw, sum_mw, sum_vwf):
    """Accumulate sum V W, sum m W and sum V W f_k on the grid x_g = xg0 + k dxg.

    ``fields`` is (nfield, n_all); all particles (ghosts too) contribute.
    """
    nf = fields.shape[0]
    for k in range(ngrid):
        sum_vw[k] = 0.0
        sum_mw[k] = 0.0
        for f in range(nf):
            sum_vwf[f, k] = 0.0
    for j in range(n_all):
        hj = h[j]
        k0 = max(0, int(math.ceil((x[j] - 2.0 * hj - xg0) / dxg)))
        k1 = min(ngrid - 1, int(math.floor((x[j] + 2.0 * hj - xg0) / dxg)))
        vj = m[j] / rho[j]
        for k in range(k0, k1 + 1):
            wk = w_shape(abs(xg0 + k * dxg - x[j]) / hj) / hj      # 1D: W = w_shape / h
            sum_vw[k] += vj * wk
            sum_mw[k] += m[j] * wk
            for f in range(nf):
                sum_vwf[f, k] += vj * wk * fields[f, j]

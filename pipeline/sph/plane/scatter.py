"""Particle fields to a regular grid in a plane (scatter form; particles carry their own h):
the sums of ``line.scatter`` on the grid (xg0 + kx dxg, yg0 + ky dxg), arrays (ny, nx)."""
import math

from numba import njit

from ..kernels import w_shape

_A2D = 15.0 / (7.0 * math.pi)


@njit(cache=True, nogil=True, error_model="numpy")
def scatter_sums(n_all, x, m, rho, h, fields, xg0, yg0, dxg, nx, ny, sum_vw, sum_mw, sum_vwf):
    """Accumulate sum V W, sum m W and sum V W f_k on the grid; ``x`` is (n, 2), ``fields``
    (nfield, n_all), the sums (ny, nx) and (nfield, ny, nx)."""
    nf = fields.shape[0]
    sum_vw[:] = 0.0
    sum_mw[:] = 0.0
    sum_vwf[:] = 0.0
    for j in range(n_all):
        hj = h[j]
        xj = x[j, 0]
        yj = x[j, 1]
        kx0 = max(0, int(math.ceil((xj - 2.0 * hj - xg0) / dxg)))
        kx1 = min(nx - 1, int(math.floor((xj + 2.0 * hj - xg0) / dxg)))
        ky0 = max(0, int(math.ceil((yj - 2.0 * hj - yg0) / dxg)))
        ky1 = min(ny - 1, int(math.floor((yj + 2.0 * hj - yg0) / dxg)))
        vj = m[j] / rho[j]
        a = _A2D / (hj * hj)
        for ky in range(ky0, ky1 + 1):
            dy = yg0 + ky * dxg - yj
            for kx in range(kx0, kx1 + 1):
                dx = xg0 + kx * dxg - xj
                wk = a * w_shape(math.sqrt(dx * dx + dy * dy) / hj)
                if wk == 0.0:
                    continue
                sum_vw[ky, kx] += vj * wk
                sum_mw[ky, kx] += m[j] * wk
                for f in range(nf):
                    sum_vwf[f, ky, kx] += vj * wk * fields[f, j]

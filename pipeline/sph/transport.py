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

from .geometry import cell_gap, distance, gradient_norm, point, row_cells, row_range, separation
from .kernels import dw_shape
from .neighbours import CellGrid


@njit(cache=True, nogil=True, parallel=True)
def diffusion_rate(n, p, cells, conc, du, h_max, dcdt):
    """Write DC/Dt of one tracer (concentration ``conc``, uniform ``du``) into ``dcdt``.

    x_ij . grad_i W = r dW/dr in any dimension, so F_ij is a scalar of r alone."""
    # one field per statement: a parallel loop loses its writes to arrays taken from a
    # named tuple in one tuple assignment (numba 0.68)
    kind = p.kind
    x = p.x
    m = p.m
    rho = p.rho
    h = p.h
    start = cells.start
    count = cells.count
    order = cells.order
    hmax = cells.hmax
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    for i in prange(n):
        if kind[i] != 0:          # buffers keep their imposed concentration
            dcdt[i] = 0.0
            continue
        grid = CellGrid(lo, cw, shape)
        pi = point(x, i)
        hi = h[i]
        rhoi = rho[i]
        ki = rhoi * du
        ci = conc[i]
        s = 0.0
        radius = 2.0 * max(hi, h_max)
        r0, r1 = row_range(grid, pi, radius)
        for row in range(r0, r1 + 1):
            c0, c1 = row_cells(grid, pi, radius, row)
            for c in range(c0, c1 + 1):
                if cell_gap(grid, pi, c) >= 2.0 * max(hi, hmax[c]):
                    continue
                for idx in range(start[c], start[c] + count[c]):
                    j = order[idx]
                    if j == i:
                        continue
                    r = distance(separation(pi, point(x, j)))
                    hij = 0.5 * (hi + h[j])
                    if r >= 2.0 * hij:
                        continue
                    kj = rho[j] * du
                    eta = 0.01 * hij
                    inv_hij = 1.0 / hij
                    f = r * dw_shape(r * inv_hij) * gradient_norm(x, inv_hij) / (r * r + eta * eta)
                    s += m[j] / (rhoi * rho[j]) * (4.0 * ki * kj / (ki + kj)) * (ci - conc[j]) * f
        dcdt[i] = s


def rkl2_stages(dt, dt_explicit):
    """Number of RKL2 stages s so that dt <= dt_explicit (s^2 + s - 2) / 4 (s >= 2)."""
    ratio = dt / dt_explicit
    s = int(math.ceil(0.5 * (math.sqrt(9.0 + 16.0 * ratio) - 1.0)))
    return max(s, 2)


def rkl2_coefficients(s):
    """Stage coefficients (mu, nu, mu_t, gamma_t) of RKL2, Meyer, Balsara and Aslam (2014),
    J. Comput. Phys. 257, 594: b_0 = b_1 = b_2 = 1/3, b_j = (j^2 + j - 2) / (2 j (j + 1)),
    a_j = 1 - b_j, w1 = 4 / (s^2 + s - 2); stage j >= 2:
    mu_j = (2j - 1)/j b_j/b_(j-1), nu_j = -(j - 1)/j b_j/b_(j-2), mu_t_j = mu_j w1,
    gamma_t_j = -a_(j-1) mu_t_j; stage 1: mu_t_1 = b_1 w1."""
    b = [1.0 / 3.0] * 3 + [(j * j + j - 2.0) / (2.0 * j * (j + 1.0)) for j in range(3, s + 1)]
    w1 = 4.0 / (s * s + s - 2.0)
    coef = [(0.0, 0.0, b[1] * w1, 0.0)]
    for j in range(2, s + 1):
        mu = (2.0 * j - 1.0) / j * b[j] / b[j - 1]
        nu = -(j - 1.0) / j * b[j] / b[j - 2]
        coef.append((mu, nu, mu * w1, -(1.0 - b[j - 1]) * mu * w1))
    return coef


@njit(cache=True, nogil=True, parallel=True)
def rkl2_stage(n, y_new, y1, y2, y0, ly1, ly0, mu, nu, mu_t, gamma_t, tau):
    """Y_j = mu Y_(j-1) + nu Y_(j-2) + (1 - mu - nu) Y_0 + mu_t tau L(Y_(j-1)) + gamma_t tau L(Y_0).

    Each L conserves sum m C exactly and the weights of the Y's sum to 1, so every stage
    conserves the solute mass to round-off."""
    for i in prange(n):
        y_new[i] = (mu * y1[i] + nu * y2[i] + (1.0 - mu - nu) * y0[i]
                    + mu_t * tau * ly1[i] + gamma_t * tau * ly0[i])

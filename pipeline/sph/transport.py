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


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _pair_sums(i, x, m, rho, h, start, count, order, hmax, grid, conc, du, h_reach,
               mode, n, src, cols, vals, k0, cap):
    """(sum_j a_ij (C_j - C_i), sum_j a_ij, pairs) over the neighbours of fluid particle i,
    with a_ij = -(m_j / (rho_i rho_j)) (4 K_i K_j / (K_i + K_j)) F_ij >= 0 (dW/dr <= 0): the
    rate and the diagonal of the operator. x_ij . grad_i W = r dW/dr in any dimension, so
    F_ij is a scalar of r alone.

    ``mode`` 0 or 1: the sums only (``n .. cap`` unread); 2: also count the pairs whose
    column, a ghost j >= n folded onto the particle it mirrors (``src[j]``), is not i
    itself (a ghost of i adds a_ij (C_i - C_i) = 0), and write the first ``cap`` of those
    columns and a_ij into ``cols`` and ``vals`` from index ``k0`` on (one row of the
    operator as a sparse matrix)."""
    pi = point(x, i)
    hi = h[i]
    rhoi = rho[i]
    ki = rhoi * du
    ci = conc[i]
    s = 0.0
    d = 0.0
    pairs = 0
    radius = 2.0 * max(hi, h_reach)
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
                w = m[j] / (rhoi * rho[j]) * (4.0 * ki * kj / (ki + kj))
                s += w * (ci - conc[j]) * f
                d -= w * f
                if mode == 2:
                    col = src[j] if j >= n else j
                    if col != i:
                        if pairs < cap:
                            cols[k0 + pairs] = col
                            vals[k0 + pairs] = -w * f
                        pairs += 1
    return s, d, pairs


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _operator_pass(n, p, cells, conc, du, out, mode, src, row, cols, vals, cap):
    """One pass over the fluid particles' neighbours (``_pair_sums``): ``mode`` 0, the
    rate into ``out``; 1, the diagonal sums d_i into ``out``; 2, d_i into ``out``, the
    pairs of row i into ``cols``, ``vals`` from i cap on (the first ``cap``) and their
    count into ``row[i + 1]``. Arrays a mode does not use are not read."""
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
    reach = cells.reach
    cell_of = cells.cell_of
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    for i in prange(n):
        if kind[i] != 0:          # buffers keep their imposed concentration (empty rows)
            out[i] = 0.0
            if mode == 2:
                row[i + 1] = 0
            continue
        grid = CellGrid(lo, cw, shape)
        s, d, pairs = _pair_sums(i, x, m, rho, h, start, count, order, hmax, grid, conc, du,
                                 reach[cell_of[i]], mode, n, src, cols, vals, i * cap, cap)
        out[i] = s if mode == 0 else d
        if mode == 2:
            row[i + 1] = pairs


@njit(cache=True, nogil=True, error_model="numpy")
def diffusion_rate(n, p, cells, conc, du, dcdt, diagonal=False):
    """Write DC/Dt of one tracer (concentration ``conc``, uniform ``du``) into ``dcdt``;
    with ``diagonal``, write d_i = sum_j a_ij instead (the rate is sum_j a_ij (C_j - C_i)).

    By Gershgorin every eigenvalue of the operator lies in [-2 max_i d_i, 0] (they are
    real: m_i a_ij is symmetric), so 2 dt max_i d_i bounds the stiffness of a step of
    length dt, and forward Euler is stable for dt <= 1 / max_i d_i."""
    order = cells.order           # stands in for the sparse-matrix arrays, unread here
    _operator_pass(n, p, cells, conc, du, dcdt, 1 if diagonal else 0, order, order, order,
                   cells.hmax, 0)


@njit(cache=True, nogil=True, error_model="numpy")
def diffusion_pairs(n, p, cells, src, du, cap, row, cols, vals, d):
    """The operator of one tracer (uniform ``du``) at the current positions as a sparse
    matrix over the active particles, (L C)_i = sum_k vals[k] (C[cols[k]] - C_i), row i
    in k = i cap ... i cap + row[i + 1] - 1 (at most ``cap`` written; fluid rows; a
    ghost's column is the particle it mirrors, ``src``; buffers keep their columns:
    fixed values), and d_i = sum_j a_ij into ``d`` (as ``diffusion_rate(...,
    diagonal=True)``). Where a row has more than ``cap`` pairs, call again with a larger
    one; ``implicit.csr_compact`` then closes the gaps. The terms are those of
    ``diffusion_rate`` in its order, so the matrix gives its rate to round-off without
    the neighbour search. Returns the largest row length."""
    # the rate's sum is not used: rho stands in for a concentration (a field over the
    # particles and their ghosts)
    _operator_pass(n, p, cells, p.rho, du, d, 2, src, row, cols, vals, cap)
    longest = 0
    for i in range(n):
        longest = max(longest, row[i + 1])
    return longest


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


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def rkl2_stage(n, y_new, y1, y2, y0, ly1, ly0, mu, nu, mu_t, gamma_t, tau):
    """Y_j = mu Y_(j-1) + nu Y_(j-2) + (1 - mu - nu) Y_0 + mu_t tau L(Y_(j-1)) + gamma_t tau L(Y_0).

    Each L conserves sum m C exactly and the weights of the Y's sum to 1, so every stage
    conserves the solute mass to round-off."""
    for i in prange(n):
        y_new[i] = (mu * y1[i] + nu * y2[i] + (1.0 - mu - nu) * y0[i]
                    + mu_t * tau * ly1[i] + gamma_t * tau * ly0[i])


def rkl2_stability(s, z):
    """R_j(z), j = 0..s: the amplification of every RKL2 stage for dy/dt = (z / tau) y,
    by the stage recurrence itself (numpy, for checking the coefficients). Meyer et al.
    (2014): |R_j(z)| <= 1 on -4 / w1 <= ... , i.e. for z in [-(s^2 + s - 2) / 2, 0]."""
    import numpy as np

    z = np.asarray(z, float)
    coef = rkl2_coefficients(s)
    y0 = np.ones_like(z)
    out = [y0, y0 + coef[0][2] * z]
    for j in range(2, s + 1):
        mu, nu, mu_t, gamma_t = coef[j - 1]
        out.append(mu * out[-1] + nu * out[-2] + (1.0 - mu - nu) * y0
                   + mu_t * z * out[-1] + gamma_t * z * y0)
    return np.array(out)


def chebyshev_coefficients(beta, tol=1e-12):
    """Coefficients of exp(z) on [-beta, 0] in Chebyshev polynomials of y = 1 + 2 z / beta:

        exp(z) = sum_k c_k T_k(y),  c_0 = e^(-beta/2) I_0(beta/2),  c_k = 2 e^(-beta/2) I_k(beta/2)

    (the generating function of the modified Bessel functions; Tal-Ezer and Kosloff 1984),
    truncated after the first K + 1 terms whose neglected tail sums to at most ``tol``
    (|T_k| <= 1 there, so that bounds the error everywhere on the interval). They fall off
    as exp(-k^2 / beta) once k > sqrt(beta): K is about sqrt(beta ln(1/tol)). The
    coefficients are divided by their sum (the truncated series at z = 0), so the
    polynomial is exactly 1 there: a uniform field, and the solute mass, are kept."""
    import numpy as np
    from scipy.special import ive

    a = 0.5 * max(float(beta), 1e-300)
    k_max = int(math.sqrt(2.0 * a * (math.log(1.0 / tol) + 10.0))) + 30
    while True:
        c = 2.0 * ive(np.arange(k_max + 1), a)
        c[0] *= 0.5
        tail = np.cumsum(c[::-1])[::-1]          # tail[k] = sum of c_j for j >= k
        ok = np.nonzero(tail < tol)[0]
        if ok.size:
            c = c[:max(int(ok[0]), 2)]
            return c / c.sum()
        k_max *= 2


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def chebyshev_stage(n, t_new, t1, t0, l1, p, q, a, c, acc):
    """T_new = p (T_1 + a L(T_1)) - q T_0 (p, q = 1, 0 for T_1 = Y T_0, then 2, 1: the
    three-term recurrence T_(k+1) = 2 Y T_k - T_(k-1) with Y = I + a L), and acc += c T_new."""
    for i in prange(n):
        t = p * (t1[i] + a * l1[i]) - q * t0[i]
        t_new[i] = t
        acc[i] += c * t

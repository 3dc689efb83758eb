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

from .geometry import axpy, cell_gap, distance, dot, gradient_norm, point, row_cells, row_range
from .geometry import separation, store, unit, zero
from .kernels import FAST, dw_shape
from .neighbours import CellGrid

# Parallel kernels take their bundles' arrays one field per statement before the loop: a
# parallel loop loses its writes to arrays taken from a named tuple in one tuple
# assignment (numba 0.68).


@njit(cache=True, nogil=True, parallel=True)
def pair_coefficients(n_all, p, sc, g, rho_w):
    """Per-particle factors of the pair loop (ghosts included): 1/h, g/(2 rho_w beta) and
    the wave speed sqrt(g d), so the loop does no division or square root per particle."""
    gp = g / (2.0 * rho_w)
    h = p.h
    beta = p.beta
    rho = p.rho
    inv_h = sc.inv_h
    pc = sc.pc
    csnd = sc.csnd
    for i in prange(n_all):
        inv_h[i] = 1.0 / h[i]
        pc[i] = gp / beta[i]
        csnd[i] = math.sqrt(g * rho[i] / rho_w)


@njit(cache=True, nogil=True)
def gather_pair_fields(n_all, order, p, sc):
    """The j-side fields of the pair loop in cell order (x and m are gathered already)."""
    for idx in range(n_all):
        j = order[idx]
        sc.vs[idx] = p.v[j]
        sc.rhos[idx] = p.rho[j]
        sc.ihs[idx] = sc.inv_h[j]
        sc.pcs[idx] = sc.pc[j]
        sc.css[idx] = sc.csnd[j]


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def internal_acceleration(n, p, sc, cells, g, rho_w, eta, viscosity):
    """Write the pressure (+ viscosity) acceleration of fluid particles 0..n-1 into
    ``sc.acc``.

    The j side is read in cell order (``sc.xs, sc.vs, sc.ms, ...``: sequential memory
    access). The same loop gives the grad-h continuity equation
    D rho_i / Dt = (1 / beta_i) sum_j m_j v_ij . grad_i W(x_ij, h_i) into ``sc.drho``: it
    only predicts the density of the next step, the Newton-Raphson starting guess.
    """
    av = 1.0 if viscosity else 0.0
    inv_gp = 2.0 * rho_w / g           # pc = g / (2 rho_w beta): drho needs 1 / beta
    eta2 = eta * eta
    kind = p.kind
    x = p.x
    v = p.v
    h = p.h
    rho = p.rho
    acc = sc.acc
    drho = sc.drho
    inv_h = sc.inv_h
    pc = sc.pc
    csnd = sc.csnd
    xs = sc.xs
    vs = sc.vs
    ms = sc.ms
    ihs = sc.ihs
    pcs = sc.pcs
    css = sc.css
    rhos = sc.rhos
    start = cells.start
    count = cells.count
    hmax = cells.hmax
    reach = cells.reach
    cell_of = cells.cell_of
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    for i in prange(n):
        if kind[i] != 0:
            store(acc, i, zero(x))
            drho[i] = 0.0
            continue
        grid = CellGrid(lo, cw, shape)
        pi = point(x, i)
        hi = h[i]
        inv_hi = inv_h[i]
        ai = gradient_norm(x, inv_hi)           # dW/dr(r, h) = a_d(h) / h dw_shape(r / h)
        pci = pc[i]
        vi = point(v, i)
        rhoi = rho[i]
        csi = csnd[i]
        a = zero(x)
        dr = 0.0
        radius = 2.0 * max(hi, reach[cell_of[i]])
        r0, r1 = row_range(grid, pi, radius)
        for row in range(r0, r1 + 1):
            c0, c1 = row_cells(grid, pi, radius, row)
            for c in range(c0, c1 + 1):
                if cell_gap(grid, pi, c) >= 2.0 * max(hi, hmax[c]):
                    continue
                for idx in range(start[c], start[c] + count[c]):
                    d = separation(pi, point(xs, idx))
                    r = distance(d)
                    ihj = ihs[idx]
                    if r * min(inv_hi, ihj) >= 2.0 or r == 0.0:
                        continue
                    e = unit(d, r)
                    dwi = dw_shape(r * inv_hi) * ai
                    dwj = dw_shape(r * ihj) * gradient_norm(x, ihj)
                    vij = separation(vi, point(vs, idx))
                    f = dwi * pci + dwj * pcs[idx]
                    vdotx = dot(vij, d)
                    if vdotx < 0.0:
                        pi_ij = -av * (csi + css[idx]) * vdotx / (
                            (rhoi + rhos[idx]) * math.sqrt(r * r + eta2))
                        f += pi_ij * 0.5 * (dwi + dwj)
                    mj = ms[idx]
                    a = axpy(a, -mj * f, e)
                    dr += mj * dot(vij, e) * dwi
        store(acc, i, a)
        drho[i] = dr * pci * inv_gp

"""Bed-slope source term of the momentum equation (paper eq. 11, MODEL.md section 3), in one
of two forms (``numerics.well_balanced``).

``"point"`` (the paper's): the bed gradient at the particle, from the bottom particles
(``line.bottom``, ``plane.bottom``),

    dv_i/dt += -g grad(b)_i.

``"surface"``: the bed in the pressure's own pair operator, so that the sum of the two is a
difference of the free surface eta = d + b between neighbours. With
K_ij = (grad_i W(x_ij, h_i) / beta_i + grad_i W(x_ij, h_j) / beta_j) / 2, the variational
pressure term (``momentum``) is, exactly, with V_j = m_j / rho_j and d = rho / rho_w,

    -g sum_j m_j K_ij / rho_w = -g sum_j V_j (d_j - d_i) K_ij - g d_i sum_j V_j K_ij,

and the bed term of this form is

    dv_i/dt += -g sum_j V_j (b_j - b_i - d_i) K_ij,

so that pressure + bed = -g sum_j V_j (eta_j - eta_i) K_ij: zero in any state with a level
surface, wherever the particles are and whatever the bed (a step, a slope, a dry crest),
with b_i the bed the particles see (``bed_at_particles``). It is the surface-gradient
method of finite volumes (Zhou et al. 2001, J. Comput. Phys. 168: the pressure gradient
taken on eta, not on d) in an SPH pair sum, the idea of Vacondio, Rogers, Stansby &
Mignosa (2013, Int. J. Numer. Meth. Fluids 71, 850-872) that the bed must be seen through
the same kernel sums as the depth for a discontinuous bed to balance (their text was not
available here; this is not their formula). Where the bed is flat over a neighbourhood the
pair sum is the pressure's own sum of depth differences: it drops the pressure's term
-g d_i sum_j V_j K_ij (the gradient of the particles' volume, zero on a regular lattice),
which over a step in the bed is what holds the particles off a level surface: the masses
carry the declared depth's step, the summation depth and the bed are smoothed over 2h, so
V_j = m_j / rho_j jumps there and that term pushes the water out of level (measured in
``tests/test_wellbalanced.py``).

Costs one more pass over the neighbours (each particle sums its own, no pair symmetry:
the bed part is not antisymmetric). Wall ghosts take the bed of the particle they mirror.

Not the default (measured with it as the default, ``NUMBA_NUM_THREADS=1 pytest
tests/test_extremes_matrix.py``): it passes the 2D lake at rest with a dry mound crest
(5.0e-4 m/s at 20 s, the point form 1.9e-2) but fails rows the point form passes: Manning
n = 0.1 and 1.0 on a slope, the 1e-5 m film down a 1 % slope, Thacker's basin in 1D and
2D. The pair sum of b_j - b_i is not first-order corrected (the point gradient is, by
L_i): where a neighbourhood is cut, at a film's ends and a moving shoreline, it sees less
than the full slope (the likely cause; not measured).
"""
from numba import njit, prange

from .geometry import add_to, axpy, distance, dot, gradient_norm, point, row_cells
from .geometry import row_range, separation, unit, zero
from .kernels import FAST, dw_shape
from .neighbours import CellGrid

#: ``numerics.well_balanced``
BED_POINT = 0
BED_SURFACE = 1
BED_FORMS = {"point": BED_POINT, "surface": BED_SURFACE}


@njit(cache=True, nogil=True, parallel=True)
def add_bed_slope(n, p, acc, g):
    """a_i -= g grad(b)_i for particles 0..n-1."""
    grad_b = p.grad_b
    for i in prange(n):
        add_to(acc, i, -g, point(grad_b, i))


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def add_bed_surface(n, ng, p, sc, cells, rho_w):
    """a_i -= g sum_j V_j (b_j - b_i - d_i) K_ij (module docstring) for the fluid particles,
    after ``rates.pair_pass`` (it reads the cell-order fields of that step: positions,
    masses, densities, 1/h and pc = g / (2 rho_w beta), so g K_ij . e = dw_i pc_i + dw_j pc_j)
    and ``bed_at_particles`` (b_i). Ghosts ``n..n+ng-1`` take their sources' bed first."""
    b = p.b
    src = sc.src
    for k in range(n, n + ng):
        b[k] = b[src[k]]
    x = p.x
    acc = sc.acc
    xs = sc.xs
    ms = sc.ms
    ihs = sc.ihs
    pcs = sc.pcs
    rhos = sc.rhos
    fluid_s = sc.fluid_s
    order = cells.order
    start = cells.start
    count = cells.count
    reach = cells.reach
    cell_of = cells.cell_of
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    inv_rw = 1.0 / rho_w
    for ii in prange(n + ng):
        if not fluid_s[ii]:
            continue
        i = order[ii]
        grid = CellGrid(lo, cw, shape)
        pi = point(xs, ii)
        inv_hi = ihs[ii]
        ai = gradient_norm(x, inv_hi)
        pci = pcs[ii]
        ci = b[i] + rhos[ii] * inv_rw            # b_i + d_i
        a = zero(x)
        radius = 2.0 * max(1.0 / inv_hi, reach[cell_of[i]])
        r0, r1 = row_range(grid, pi, radius)
        for row in range(r0, r1 + 1):
            c0, c1 = row_cells(grid, pi, radius, row)
            for jj in range(start[c0], start[c1] + count[c1]):
                mj = ms[jj]
                if jj == ii or mj == 0.0:
                    continue
                d = separation(pi, point(xs, jj))
                ihj = ihs[jj]
                r2 = dot(d, d)
                ih_min = min(inv_hi, ihj)
                if r2 * ih_min * ih_min >= 4.0 or r2 == 0.0:
                    continue
                r = distance(d)
                f = dw_shape(r * inv_hi) * ai * pci + dw_shape(r * ihj) * gradient_norm(x, ihj) * pcs[jj]
                a = axpy(a, -mj * rho_w / rhos[jj] * (b[order[jj]] - ci) * f, unit(d, r))
        add_to(acc, i, 1.0, a)

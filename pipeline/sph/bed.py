"""Bed-slope source term of the momentum equation (paper eq. 11, MODEL.md section 3), in one
of three forms (``numerics.well_balanced``).

``"point"`` (the paper's): the bed gradient at the particle, from the bottom particles
(``line.bottom``, ``plane.bottom``),

    dv_i/dt += -g grad(b)_i.

``"surface"``: the bed in the pressure's own pair operator, so that the sum of the two is a
difference of the free surface eta = d + b between neighbours. With
K_ij = (grad_i W(x_ij, h_i) / beta_i + grad_i W(x_ij, h_j) / beta_j) / 2, the variational
pressure term (``momentum``) is, exactly, with V_j = m_j / rho_j and d = rho / rho_w,

    P_i = -g sum_j m_j K_ij / rho_w = -g sum_j V_j (d_j - d_i) K_ij - g d_i sum_j V_j K_ij,

and the bed term of this form is

    dv_i/dt += -g sum_j V_j (b_j - b_i - d_i) K_ij,

so that pressure + bed = A_i = -g sum_j V_j (eta_j - eta_i) K_ij: zero in any state with a
level surface, wherever the particles are and whatever the bed (a step, a slope, a dry
crest), with b_i the bed the particles see (``bed_at_particles``). It is the
surface-gradient method of finite volumes (Zhou et al. 2001, J. Comput. Phys. 168: the
pressure gradient taken on eta, not on d) in an SPH pair sum, the idea of Vacondio, Rogers,
Stansby & Mignosa (2013, Int. J. Numer. Meth. Fluids 71, 850-872) that the bed must be seen
through the same kernel sums as the depth for a discontinuous bed to balance (their text
was not available here; this is not their formula). Where the bed is flat over a
neighbourhood the pair sum is the pressure's own sum of depth differences: it drops the
pressure's term -g d_i sum_j V_j K_ij (the gradient of the particles' volume, zero on a
regular lattice), which over a step in the bed is what holds the particles off a level
surface: the masses carry the declared depth's step, the summation depth and the bed are
smoothed over 2h, so V_j = m_j / rho_j jumps there and that term pushes the water out of
level (measured in ``tests/test_wellbalanced.py``).

``"corrected"`` (the default): the same sum of surface differences, renormalised by the
pair moment of the same operator (the first-order correction of Bonet & Lok 1999, Comput.
Methods Appl. Mech. Engrg. 180, applied to the surface gradient),

    M_i = sum_j V_j K_ij (x) (x_j - x_i)     (a scalar on a line, 2 x 2 in a plane)
    pressure + bed = M_i^-1 A_i,  i.e.  dv_i/dt += M_i^-1 A_i - P_i,

with P_i the pressure's sum -g sum_j V_j d_j K_ij as above. Still for any level surface (A_i
is zero there), and exact, -g grad(eta), for any linear surface whatever the neighbourhood:
the pair sum alone is not first-order consistent. Measured on the extremes matrix's
uniform slope (1 m of water, S = 1e-3, dx = 5 m, t = 0; ``bench/wellbalanced_slopeforce.py``):
interior a / (g S) = 1.003466 with "surface" (0.999757 on the 2D lattice), 1 to round-off
"corrected", 1.000029 "point"; that 0.35 % is what put the surface form over the matrix's
0.1 % bound on the slope rows. The same correction at a truncated support (a shoreline, a
film's end) reads the one-sided surface slope right, where the plain sum sees about half of
it. M_i is not positive definite only for a particle with no neighbours or all of them on
one line (a plane); there the plain sum A_i is kept.

Measured with "corrected" the default (``NUMBA_NUM_THREADS=1 pytest
tests/test_extremes_matrix.py``: 54 passed, 3 xfailed, the xfails the dam breaks h_r / h_l =
1e-6 in 1D and 2D and 0.05 in 2D, no bed in them): every row the point form passed (Manning
n = 0 / 0.1 / 1 on a slope, rel. error 2.5e-4 / 1.9e-4 / 2.4e-6, bound 1e-3; the 1e-5 m
film, 1.4e-10; Thacker 1D depth L1 1e-4, shorelines 0.5 dx; 2D 1.18 %, 0.32 % at dx = 0.05
m) and the 2D lake at rest with a dry mound crest that it fails (1.0e-3 m/s at 20 s, bound
5e-3; point 1.9e-2). The 1 m cliff (dx = 0.1 m): relaxed surface 5.6e-4 m off the declared
(point 0.06 m), plain start level to 6.0e-4 m and below 1e-3 m/s at 20 s. The bump lake of
``lake_at_rest.toml`` relaxed: max |u| over 100 crossings 2.8e-9 m/s (point 1.2e-11) with
the surface level to 2.3e-11 m (point 3.2e-3 m).

Both pair forms cost one more pass over the neighbours (each particle sums its own, no
pair symmetry: the bed part is not antisymmetric). Measured on case 6 (the dam break
over the cone, ``bench/bench_plane.py --threads 1``, one thread, a loaded 2-core machine):
over the run the pass costs about as much as the whole pair pass (9 ms against 10 ms an
update at dx = 0.1 m, 8,500 particles after splitting), so the run takes 1.8 times as
long as with "point": dx = 0.1 m 2.46 -> 4.32 s (least of 4 runs each), dx = 0.05 m
19.1 -> 34.9 s (6.2e5 -> 3.5e5 particle-steps/s). Flat-bed scenes have no bed term and
are unaffected (5b). Wall ghosts take the bed of the particle they
mirror.
"""
from numba import njit, prange, types
from numba.extending import overload

from .geometry import add_to, axpy, distance, dot, gradient_norm, point, row_cells
from .geometry import row_range, separation, unit, zero
from .kernels import FAST, dw_shape
from .neighbours import CellGrid

#: ``numerics.well_balanced``
BED_POINT = 0
BED_SURFACE = 1
BED_CORRECTED = 2
BED_FORMS = {"point": BED_POINT, "surface": BED_SURFACE, "corrected": BED_CORRECTED}


@njit(cache=True, nogil=True, parallel=True)
def add_bed_slope(n, p, acc, g):
    """a_i -= g grad(b)_i for particles 0..n-1."""
    grad_b = p.grad_b
    for i in prange(n):
        add_to(acc, i, -g, point(grad_b, i))


def _moment_zero(x):
    raise NotImplementedError


def _moment_add(m, s, e, d):
    raise NotImplementedError


def _solve(m, a):
    raise NotImplementedError


@overload(_moment_zero, inline="always")
def _moment_zero_impl(x):
    """The zero pair moment: a float on a line, (m_xx, m_xy, m_yy) in a plane."""
    if x.ndim == 1:
        return lambda x: 0.0
    return lambda x: (0.0, 0.0, 0.0)


@overload(_moment_add, inline="always")
def _moment_add_impl(m, s, e, d):
    """m + s e (x) d for the symmetric e (x) d, e = d / |d|."""
    if isinstance(m, types.BaseTuple):
        return lambda m, s, e, d: (m[0] + s * e[0] * d[0], m[1] + s * e[0] * d[1],
                                   m[2] + s * e[1] * d[1])
    return lambda m, s, e, d: m + s * e * d


@overload(_solve, inline="always")
def _solve_impl(m, a):
    """m^-1 a; a itself where m is not positive definite (no neighbours, or all on a line)."""
    if isinstance(m, types.BaseTuple):
        def impl(m, a):
            det = m[0] * m[2] - m[1] * m[1]
            if not (m[0] > 0.0 and det > 0.0):
                return a
            return ((m[2] * a[0] - m[1] * a[1]) / det, (m[0] * a[1] - m[1] * a[0]) / det)
        return impl

    def impl1(m, a):
        if not m > 0.0:
            return a
        return a / m
    return impl1


@njit(cache=True, nogil=True, parallel=True, fastmath=FAST)
def add_bed_surface(n, ng, p, sc, cells, rho_w, g, corrected):
    """The bed term of the surface form (module docstring) for the fluid particles, after
    ``rates.pair_pass`` (it reads the cell-order fields of that step: positions, masses,
    densities, 1/h and pc = g / (2 rho_w beta), so g K_ij . e = dw_i pc_i + dw_j pc_j)
    and ``bed_at_particles`` (b_i). Ghosts ``n..n+ng-1`` take their sources' bed first.

    ``corrected`` false: a_i -= g sum_j V_j (b_j - b_i - d_i) K_ij. True: the bed term that
    makes pressure + bed = -g M_i^-1 sum_j V_j (eta_j - eta_i) K_ij (M_i the pair moment),
    i.e. a_i += M_i^-1 A_i - P_i with A_i = -g sum_j V_j (eta_j - eta_i) K_ij and the
    pressure P_i = -g sum_j V_j d_j K_ij."""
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
    inv_g = 1.0 / g
    for ii in prange(n + ng):
        if not fluid_s[ii]:
            continue
        i = order[ii]
        grid = CellGrid(lo, cw, shape)
        pi = point(xs, ii)
        inv_hi = ihs[ii]
        ai = gradient_norm(x, inv_hi)
        pci = pcs[ii]
        ci = b[i] + rhos[ii] * inv_rw            # eta_i = b_i + d_i
        a = zero(x)                              # -g sum V_j (eta_j - eta_i) K_ij
        ap = zero(x)                             # -g sum V_j d_j K_ij (the pressure)
        mom = _moment_zero(x)                    # g M_i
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
                s = mj * rho_w / rhos[jj] * f      # g V_j K_ij . e
                e = unit(d, r)
                dj = rhos[jj] * inv_rw
                a = axpy(a, -s * (b[order[jj]] + dj - ci), e)
                ap = axpy(ap, -s * dj, e)
                if corrected:
                    mom = _moment_add(mom, -s * inv_g, e, d)
        if corrected:
            a = _solve(mom, a)
        add_to(acc, i, 1.0, axpy(a, -1.0, ap))

"""Riemann-solver pair dissipation (``numerics.dissipation = "riemann"``): an option beside
the paper's artificial viscosity (``momentum``), for sharper shocks.

Between particles i and j, with e = (x_i - x_j) / r the pair direction and u = v . e the
velocities projected on it, a Godunov-type SPH replaces the pair's pressure by the star
pressure of the Riemann problem between the two states, reconstructed to the pair midpoint.
Linearised about the pair means (the acoustic / Roe solver of the shallow-water equations
in the particles' own, Lagrangian, frame: waves u* -+ c, so the dissipative wave speed is
the celerity c = sqrt(g d)):

    h* = h_bar + h_bar (u_L - u_R) / (2 c_bar)     (characteristics u +- (g / c_bar) h)
    p* - p(h_bar) = rho_w g h_bar (h* - h_bar) = rho_bar c_bar (u_L - u_R) / 2

Taken into the pair force as the paper's viscosity is (dv_i/dt = - sum_j m_j Pi_ij
grad_i Wbar_ij, Pi_ij = 2 (p* - p_bar) / (rho_i rho_j) with rho_i rho_j ~ rho_bar^2):

    Pi_ij = - (c_i + c_j) J_ij / (rho_i + rho_j),   J_ij = u_i^m - u_j^m

With first-order states (u_i^m = u_i) and J_ij < 0 only, this is the paper's viscosity
(without its eta regularisation): the Riemann form differs by the limited linear
(MUSCL-type) reconstruction of u to the midpoint,

    u_i^m = u_i - phi_i / 2,   u_j^m = u_j + phi_j / 2,   J_ij = du - (phi_i + phi_j) / 2
    du = u_i - u_j,   a_i = r e . (grad v)_i . e     (the jump particle i's gradient predicts)
    phi_i = vanleer(2 a_i - du, du) = 2 p q / (p + q) if p q > 0 else 0

(the edge-based MUSCL of unstructured finite volumes: 2 a_i - du is the upwind difference
beyond i, du the pair's), and J_ij is held at 0 where it would change sign: J_ij du >= 0,
so the term never pumps energy,
dE/dt = - 1/2 sum_ij m_i m_j Pi_ij du dWbar/dr <= 0 (dW/dr < 0). On a linear velocity field
the reconstructed states meet (J = 0: no dissipation where the flow is smooth); at a shock
the upwind differences vanish and J = du (the full first-order dissipation). Like the
paper's viscosity it acts only where the pair approaches (du < 0): the solver's
expansion branch (p* below p_bar) made the extremes matrix's dam break at CFL 1 overshoot
(depth error / change 0.021-0.022 against the bound 0.02, max u 0.99 m/s against the exact
0.92; 0.009 with compression only), and blurred the 2D dry-bed front.

(grad v)_i is the kernel gradient corrected for linear consistency (Bonet and Lok 1999),

    (grad v)_i = [sum_j V_j (v_j - v_i) (x) grad_i W(x_ij, h_i)] L_i^-1,
    L_i = sum_j V_j (x_j - x_i) (x) grad_i W(x_ij, h_i),   V_j = m_j / rho_j,

exact for a linear field; where L_i is near singular (a particle with too few neighbours:
a dry front), or h_i is held at its cap or floor, the slope is 0 (first order: without
this the 1e-6 m film overrun by a dam break, h_min_factor = 1, ran to 6.9 m/s against the
viscosity's 6.40 and the extremes bound 6.58). Only e . (grad v) . e enters, so the symmetric
part is kept (one value on a line; xx, yy, xy in a plane).

No mass (delta-SPH-like) diffusion goes with it: the depth is the summation density
(``density``), not the solution of a continuity equation that such a term could enter.

Sources: Vila (1999), Math. Models Methods Appl. Sci. 9, 161 (SPH-ALE: a Riemann solver
between particle pairs, MUSCL states at the midpoint); Monaghan (1997), J. Comput. Phys.
136, 298 (the viscosity as the dissipative part of a Riemann solver, signal velocity c);
Ata and Soulaimani (2005), Int. J. Numer. Meth. Fluids 47, 139 (the shallow-water SPH
with a Riemann-solver stabilisation); Rosswog (2025), CMES 143, 1713 (Roe's dissipative
terms with slope-limited linear reconstruction in SPH, linearly reproducing gradients);
Frontiere, Raskin and Owen (2017), J. Comput. Phys. 332, 160 (the same limited midpoint
reconstruction in CRKSPH's viscosity).
"""
from numba import njit, prange, types
from numba.extending import overload

from .geometry import distance, dot, gradient_norm, point, row_cells, row_range, separation
from .kernels import FAST, dw_shape
from .neighbours import CellGrid

#: below this |det L_i| (L_i = I on a full lattice) the corrected gradient is not trusted
#: and the particle's slope is 0 (first-order states)
MIN_CORRECTION_DET = 0.05

#: rows of the slope array: e . (grad v) . e from the symmetric part of grad v
SLOPE_COMPONENTS = 3    # the scratch field ``slopes`` (sph.state) has this many columns


def _stub(name):
    def stub(*args):
        raise NotImplementedError(f"riemann.{name} is for numba-compiled code only")
    stub.__name__ = stub.__qualname__ = name
    return stub


slope_along = _stub("slope_along")
_gradient_at = _stub("_gradient_at")


@overload(slope_along, inline="always")
def _slope_along(slopes, i, e):
    """e . (grad v)_i . e, the derivative along e of v . e at slot i."""
    if isinstance(e, types.BaseTuple):
        return lambda slopes, i, e: (e[0] * e[0] * slopes[i, 0] + e[1] * e[1] * slopes[i, 1]
                                     + 2.0 * e[0] * e[1] * slopes[i, 2])
    return lambda slopes, i, e: slopes[i, 0]


def _gradient_line(xs, vs, ms, rhos, ihs, grid, start, count, ii, slopes):
    pi = xs[ii]
    vi = vs[ii]
    inv_h = ihs[ii]
    ai = gradient_norm(xs, inv_h)
    radius = 2.0 / inv_h
    g = 0.0
    lc = 0.0
    r0, r1 = row_range(grid, pi, radius)
    for row in range(r0, r1 + 1):
        c0, c1 = row_cells(grid, pi, radius, row)
        for jj in range(start[c0], start[c1] + count[c1]):
            d = pi - xs[jj]
            r = abs(d)
            if r == 0.0 or r * inv_h >= 2.0 or ms[jj] == 0.0:
                continue
            gw = dw_shape(r * inv_h) * ai * (d / r)         # grad_i W(x_ij, h_i)
            vol = ms[jj] / rhos[jj]
            g += vol * (vs[jj] - vi) * gw
            lc -= vol * d * gw
    slopes[ii, 0] = g / lc if lc > MIN_CORRECTION_DET else 0.0


def _gradient_plane(xs, vs, ms, rhos, ihs, grid, start, count, ii, slopes):
    pi = point(xs, ii)
    vi = point(vs, ii)
    inv_h = ihs[ii]
    ai = gradient_norm(xs, inv_h)
    radius = 2.0 / inv_h
    gxx = gxy = gyx = gyy = 0.0
    lxx = lxy = lyy = 0.0
    r0, r1 = row_range(grid, pi, radius)
    for row in range(r0, r1 + 1):
        c0, c1 = row_cells(grid, pi, radius, row)
        for jj in range(start[c0], start[c1] + count[c1]):
            d = separation(pi, point(xs, jj))
            r2 = dot(d, d)
            if r2 == 0.0 or r2 * inv_h * inv_h >= 4.0 or ms[jj] == 0.0:
                continue
            r = distance(d)
            s = dw_shape(r * inv_h) * ai / r
            wx = s * d[0]                                   # grad_i W(x_ij, h_i)
            wy = s * d[1]
            vol = ms[jj] / rhos[jj]
            dvx = vol * (vs[jj, 0] - vi[0])
            dvy = vol * (vs[jj, 1] - vi[1])
            gxx += dvx * wx
            gxy += dvx * wy
            gyx += dvy * wx
            gyy += dvy * wy
            lxx -= vol * d[0] * wx
            lxy -= vol * d[0] * wy
            lyy -= vol * d[1] * wy
    det = lxx * lyy - lxy * lxy
    if det <= MIN_CORRECTION_DET:
        slopes[ii, 0] = slopes[ii, 1] = slopes[ii, 2] = 0.0
        return
    # (grad v) = G L^-1, L symmetric: L^-1 = [[lyy, -lxy], [-lxy, lxx]] / det
    dxx = (gxx * lyy - gxy * lxy) / det
    dxy = (gxy * lxx - gxx * lxy) / det
    dyx = (gyx * lyy - gyy * lxy) / det
    dyy = (gyy * lxx - gyx * lxy) / det
    slopes[ii, 0] = dxx
    slopes[ii, 1] = dyy
    slopes[ii, 2] = 0.5 * (dxy + dyx)


@overload(_gradient_at, inline="always")
def _gradient_at_impl(xs, vs, ms, rhos, ihs, grid, start, count, ii, slopes):
    if isinstance(xs, types.Array) and xs.ndim == 2:
        return _gradient_plane
    return _gradient_line


@njit(cache=True, nogil=True, error_model="numpy", parallel=True, fastmath=FAST)
def velocity_slopes(n_all, capped, sc, cells, slopes):
    """The symmetric part of the corrected velocity gradient of every slot (cell order,
    ghosts and buffers included: they are the other side of fluid pairs) into ``slopes``
    (``(n_all, 3)``); 0 (first-order states) for a particle whose h is held at its cap or
    floor (``capped``: a drying front or a thin film overrun, MODEL.md section 8), as a
    finite-volume scheme drops to first order at a wet/dry front. Each slot sums its own
    neighbours in cell order: the result does not depend on the number of threads."""
    xs = sc.xs
    vs = sc.vs
    ms = sc.ms
    rhos = sc.rhos
    ihs = sc.ihs
    start = cells.start
    count = cells.count
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    order = cells.order
    for ii in prange(n_all):
        if ms[ii] == 0.0 or capped[order[ii]]:
            slopes[ii, 0] = slopes[ii, 1] = slopes[ii, 2] = 0.0
            continue
        grid = CellGrid(lo, cw, shape)
        _gradient_at(xs, vs, ms, rhos, ihs, grid, start, count, ii, slopes)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _van_leer(p, q):
    """van Leer's limited slope of the differences p and q (0 at an extremum)."""
    pq = p * q
    if pq <= 0.0:
        return 0.0
    return 2.0 * pq / (p + q)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def midpoint_jump(du, a_i, a_j):
    """J_ij = u_i^m - u_j^m, the jump of the limited reconstructions at the pair midpoint
    (``du`` = u_i - u_j; ``a_i``, ``a_j`` = r e . grad v . e of each side), in compression
    only (``du < 0``); 0 where the reconstructions cross (J du < 0)."""
    if du >= 0.0:
        return 0.0
    jump = du - 0.5 * (_van_leer(2.0 * a_i - du, du) + _van_leer(2.0 * a_j - du, du))
    return jump if jump < 0.0 else 0.0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def riemann_pi(c_i, c_j, rho_i, rho_j, jump):
    """Pi_ij = - (c_i + c_j) J_ij / (rho_i + rho_j): the acoustic Riemann solver's star
    pressure less the mean pressure, 2 (p* - p_bar) / rho_bar^2."""
    return -(c_i + c_j) * jump / (rho_i + rho_j)

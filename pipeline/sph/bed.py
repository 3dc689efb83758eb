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

Both pair forms are summed in the pressure's own pair loop (``momentum.internal_acceleration``:
each pair once, its share of A_i and M_i added to both sides; the bed part is not
antisymmetric, so each side has its own sums). Measured on case 6 (the dam break over the
cone, ``bench/bench_plane.py --threads 1``, dx = 0.05 m to 2 s, one thread, 2-core
machine): 22.1 s (5.6e5 particle-steps/s) against 15.5 s with "point"; as a second pass in
which each particle summed all its neighbours it took 36.4-38.7 s (3.2e5-3.4e5) in the same
minutes. Leaving the particles whose bed is level over two supports to the variational
pressure saved another 5 % there but made case 4 (the bump with a jump) worse, rel. L1 of
depth at 194 s 3.46e-3 / 2.07e-3 at dx = 0.04 / 0.02 m against 2.72e-3 / 1.31e-3: over a
flat bed too the corrected sum is the more accurate pressure. Flat-bed scenes have no bed
term and skip the bed part of the loop (5b). Wall ghosts take the bed of the particle they
mirror.

Dry fronts (seen, not changed): the surface differences see no water beyond a front's last
particles, where the variational pressure pushes them into the void with their own depth.
On the 2D dam break over a dry bed (``scenarios/dambreak_2d.toml``, dx = 0.05 m, centre
line at 0.25 / 0.5 s) the corrected form everywhere reads 4.19 / 4.82 % in depth (front
20 dx behind at 0.5 s) against the variational 1.34 / 1.61 % (14 dx); handing the pressure
back to the variational sum at particles whose pair moment's least eigenvalue is below
0.9 gave 1.67 / 1.83 % (velocity 11.9 / 4.1 % against 14.6 / 7.8 %, front 12.7 dx
behind), below 0.7: 1.83 / 2.32 % (front 11.8 dx). Not kept: with the level-bed condition
it would change only fronts on level beds (case 6 before the cone), but a moment under 0.9
is also what disordered interior particles have (positions +-0.3 dx,
``tests/test_wellbalanced.py``), so the rule needs a sharper sign of a free edge.
"""
from numba import njit, prange, types
from numba.extending import overload

from .geometry import add_to, point

#: ``numerics.well_balanced``
BED_POINT = 0
BED_SURFACE = 1
BED_CORRECTED = 2
BED_FORMS = {"point": BED_POINT, "surface": BED_SURFACE, "corrected": BED_CORRECTED}


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def add_bed_slope(n, p, acc, g):
    """a_i -= g grad(b)_i for particles 0..n-1."""
    grad_b = p.grad_b
    for i in prange(n):
        add_to(acc, i, -g, point(grad_b, i))


def moment_zero(x):
    raise NotImplementedError


def moment_add(m, s, e, d):
    raise NotImplementedError


def moment_add_part(arr, b, i, s, e, d):
    raise NotImplementedError


def moment_sum_parts(x, arr, b0, b1, i):
    raise NotImplementedError


def moment_to_part(arr, b, i, m):
    raise NotImplementedError


def solve_moment(m, a):
    raise NotImplementedError


@overload(moment_zero, inline="always")
def _moment_zero_impl(x):
    """The zero pair moment: a float on a line, (m_xx, m_xy, m_yy) in a plane."""
    if x.ndim == 1:
        return lambda x: 0.0
    return lambda x: (0.0, 0.0, 0.0)


@overload(moment_add, inline="always")
def _moment_add_impl(m, s, e, d):
    """m + s e (x) d for the symmetric e (x) d, e = d / |d|."""
    if isinstance(m, types.BaseTuple):
        return lambda m, s, e, d: (m[0] + s * e[0] * d[0], m[1] + s * e[0] * d[1],
                                   m[2] + s * e[1] * d[1])
    return lambda m, s, e, d: m + s * e * d


@overload(moment_add_part, inline="always")
def _moment_add_part_impl(arr, b, i, s, e, d):
    """arr[b, i] += s e (x) d, the moment's components in arr[b, i, 0..2] (one in 1D)."""
    if isinstance(e, types.BaseTuple):
        def impl(arr, b, i, s, e, d):
            arr[b, i, 0] += s * e[0] * d[0]
            arr[b, i, 1] += s * e[0] * d[1]
            arr[b, i, 2] += s * e[1] * d[1]
        return impl
    return lambda arr, b, i, s, e, d: _add_scalar(arr, b, i, s * e * d)


@njit(inline="always")
def _add_scalar(arr, b, i, v):
    arr[b, i, 0] += v


@overload(moment_to_part, inline="always")
def _moment_to_part_impl(arr, b, i, m):
    """arr[b, i] += m, a moment (a float on a line, three components in a plane)."""
    if isinstance(m, types.BaseTuple):
        def impl(arr, b, i, m):
            arr[b, i, 0] += m[0]
            arr[b, i, 1] += m[1]
            arr[b, i, 2] += m[2]
        return impl
    return lambda arr, b, i, m: _add_scalar(arr, b, i, m)


@overload(moment_sum_parts, inline="always")
def _moment_sum_parts_impl(x, arr, b0, b1, i):
    """The moment summed over the parts b0 <= b < b1 of arr[b, i], in order of b."""
    if x.ndim == 2:
        def impl(x, arr, b0, b1, i):
            m0 = 0.0
            m1 = 0.0
            m2 = 0.0
            for b in range(b0, b1):
                m0 += arr[b, i, 0]
                m1 += arr[b, i, 1]
                m2 += arr[b, i, 2]
            return (m0, m1, m2)
        return impl

    def impl1(x, arr, b0, b1, i):
        m0 = 0.0
        for b in range(b0, b1):
            m0 += arr[b, i, 0]
        return m0
    return impl1


@overload(solve_moment, inline="always")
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

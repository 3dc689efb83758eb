"""Backward-Euler solute diffusion by preconditioned conjugate gradients.

One step of length dt at frozen positions solves

    A C = C_old,  A = I - dt L,  (L C)_i = sum_j a_ij (C_j - C_i),  a_ij >= 0

over the fluid particles; buffers (open sections) keep their values, so their pairs put
dt a_ib C_b on the right-hand side and dt a_ib on the diagonal; ghosts are folded onto the
particles they mirror. m_i a_ij is symmetric (the pair term of ``transport``), so with
M = diag(m) the system M A C = M C_old is symmetric positive definite (the eigenvalues of A
lie in [1, 1 + beta], beta = 2 dt max_i d_i, d_i = sum_j a_ij) and CG applies in the
M-weighted inner product <u, v> = sum_i m_i u_i v_i (Hestenes and Stiefel 1952; Saad,
Iterative Methods for Sparse Linear Systems, 2003, algorithm 9.1, preconditioned CG).
The operator is ``transport.diffusion_pairs``: the pair coefficients of ``diffusion_rate``
gathered in one neighbour pass per step into a sparse matrix (rows ``row``, columns ``cols``, values
``vals``), since the positions are frozen during the solve; each CG iteration is then one
sparse product instead of a neighbour search (case 3, 4,300 particles: 0.2 ms against
2.6 ms).

Preconditioner: Jacobi, z_i = r_i / A_ii, deflated by the aggregates (DEF2 of Tang,
Nabben, Vuik and Erlangga, J. Sci. Comput. 39, 2009, 340: the coarse space of
piecewise-constant vectors of Nicolaides, SIAM J. Numer. Anal. 24, 1987, 355). R sums the
particles of square aggregates of a few h (``aggregate``), A_c = R S R^T (S = M A) is a
band matrix factored once per step (``coarse_rows``, ``coarse_matrix``, ``cholesky``),
Q = R^T A_c^-1 R M. The start is x0 = C_old + Q r(C_old) (``coarse_start``): its residual
has R M r = 0; each Jacobi residual z is replaced by (I - Q A) z (``coarse_project``), so
every search direction is A-orthogonal to the aggregates and R M r = 0 at every
iteration (from this start the iterates are those of the balancing Neumann-Neumann
preconditioner, Tang et al. 2009, at the cost of one coarse solve an iteration). R M A z =
R S z = T^T z with T = S R^T, a few aggregates a row, gathered once per step. Jacobi
alone leaves the condition number at about 1 + beta; the aggregates take out the smooth
modes it cannot reach. Case 3 (beta = 1,700, aggregates of 3 h, about 300 of them; the
step at 60 s): to max |r| <= 1e-12 max |C| CG needed 44 iterations a step with the additive coarse
correction R^T A_c^-1 R M r used before (Saad 2003, section 14.3) and 32 deflated (175
with Jacobi alone); at the default 1e-8, 28 and 20 (18.5 on average over 200 s, 31 at
most).

Threads. The matrix products (``cg_apply``, ``csr_rate``) run in parallel; the O(n)
vector updates and the sums of an iteration (``cg_update``, ``coarse_project``,
``cg_direction``, the sum in ``cg_apply``) are serial: on a busy machine a parallel
region costs more than their work at the sizes of the shipped scenes (case 3, 4,000
particles, 2 numba threads on a shared 2-core machine:
6.1x the Du = 0 run with them parallel; 1.7x to 5.2x serial, as the load varied; one
thread: 2.8x), and serial sums give the same iterates whatever the thread count.

Mass. Without open sections L 1 = 0, so A 1 = 1 and sum_i m_i (A v)_i = sum_i m_i v_i: the
zero-mass vectors are invariant under A. Started from x0 = C_old the residual
r0 = dt L C_old has zero mass. R M r = 0 implies sum m r = 0 (the aggregates cover the
fluid), and (I - Q A) z has no mass for any z (sum m Q A z = 1_c^T R S z = sum m z, since
A_c 1_c = R M 1), so the deflated directions and updates carry none but the round-off of
the coarse solves; with ``closed`` the M-mean is also taken out of the start's coarse
correction and of every preconditioned residual, z <- z - (sum m z / sum m) (with Jacobi
alone this is what keeps the mass: a Jacobi step r / A_ii has mass; the preconditioner
restricted to the invariant subspace is still symmetric and positive definite there).
The solute mass is kept to round-off at every iteration, converged or not. With open
sections the residual keeps sum m r = 0 (R M r = 0), so sum m (C - C_old) =
dt sum m (L C): an iterate, converged or not, moves exactly the diffusive flux of its own
C across the sections (pairs inside the fluid cancel), and the solute balance closes with
it.

Stop. A is an M-matrix (off-diagonal entries -dt a_ij <= 0, row sums >= 1), so A^-1 >= 0
and ||A^-1||_inf <= 1: the error of an iterate in the max norm is at most its residual's,
max_i |C_i - C*_i| <= max_i |r_i|. The solve stops when max_i |r_i| <= tol max_i |C_old,i|
(max over the active particles); the exact C* lies within the range of C_old (no new
extrema), so an iterate leaves that range by at most tol max |C_old| (the recursively
updated residual; round-off adds about eps (1 + beta) |C| per iteration). The errors of
successive solves are not amplified (||A^-1||_inf <= 1, and the particles carry C), so
after N steps C is within N tol max |C| of the exact backward-Euler sequence; the default
tol = 1e-8 (``Diffusion.cg_tol``) keeps that far below backward Euler's own first-order
error in the regime it is for (Du dt / h^2 >> 1: case 3 at 20 s, 3 % of max C against the
exponential at frozen positions, Chebyshev; 1e-8 instead of 1e-12 moves C by 1.2e-10 of
max C there, and by 1.2e-10 at 200 s).
"""
import math

from numba import njit, prange


@njit(cache=True, nogil=True, error_model="numpy")
def csr_compact(n, row, cap, cols_pad, vals_pad, cols, vals):
    """Rows of ``cap`` slots (row i from i cap, row[i + 1] of them used:
    ``transport.diffusion_pairs``) to compressed rows: row[0] = 0, row i in
    row[i] <= k < row[i + 1] of ``cols``, ``vals``. Returns the number of pairs."""
    row[0] = 0
    for i in range(n):
        k0 = row[i]
        used = row[i + 1]
        for k in range(used):
            cols[k0 + k] = cols_pad[i * cap + k]
            vals[k0 + k] = vals_pad[i * cap + k]
        row[i + 1] = k0 + used
    return row[n]


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _row_rate(i, row, cols, vals, x):
    """(L x)_i = sum_k vals[k] (x[cols[k]] - x_i) over row i."""
    xi = x[i]
    s = 0.0
    for k in range(row[i], row[i + 1]):
        s += vals[k] * (x[cols[k]] - xi)
    return s


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def csr_rate(n, kind, row, cols, vals, x, out):
    """out = L x on the fluid (0 elsewhere)."""
    for i in prange(n):
        out[i] = _row_rate(i, row, cols, vals, x) if kind[i] == 0 else 0.0


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def jacobi_inverse(n, kind, row, vals, dt, dinv):
    """dinv_i = 1 / A_ii = 1 / (1 + dt sum_k vals[k]) on the fluid (0 elsewhere)."""
    for i in prange(n):
        if kind[i] != 0:
            dinv[i] = 0.0
            continue
        s = 0.0
        for k in range(row[i], row[i + 1]):
            s += vals[k]
        dinv[i] = 1.0 / (1.0 + dt * s)


@njit(cache=True, nogil=True, error_model="numpy")
def cg_direction(n, kind, z, shift, beta, p):
    """p = (z - shift) + beta p on the fluid, 0 elsewhere (buffers are fixed: a direction
    never moves them); beta = 0: the first direction, p's old content unread."""
    for i in range(n):
        if kind[i] != 0:
            p[i] = 0.0
        elif beta == 0.0:
            p[i] = z[i] - shift
        else:
            p[i] = (z[i] - shift) + beta * p[i]


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _apply(n, kind, row, cols, vals, p, dt, q):
    """q = A p = p - dt L p on the fluid (p = 0 on the buffers: the linear part of the
    operator)."""
    for i in prange(n):
        q[i] = p[i] - dt * _row_rate(i, row, cols, vals, p) if kind[i] == 0 else 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def cg_apply(n, kind, m, row, cols, vals, p, dt, q):
    """q = A p (in parallel); returns sum m p q over the fluid (serially)."""
    _apply(n, kind, row, cols, vals, p, dt, q)
    pq = 0.0
    for i in range(n):
        if kind[i] == 0:
            pq += m[i] * p[i] * q[i]
    return pq


@njit(cache=True, nogil=True, error_model="numpy")
def cg_update(n, kind, m, alpha, p, q, x, r, dinv, z):
    """x += alpha p, r -= alpha q, z = dinv r on the fluid. Returns (max |r|, sum m z,
    sum m r z, sum m r) over the fluid."""
    rmax = 0.0
    mz = 0.0
    mrz = 0.0
    mr = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        x[i] += alpha * p[i]
        ri = r[i] - alpha * q[i]
        zi = dinv[i] * ri
        r[i] = ri
        z[i] = zi
        rmax = max(rmax, abs(ri))
        mz += m[i] * zi
        mrz += m[i] * ri * zi
        mr += m[i] * ri
    return rmax, mz, mrz, mr


@njit(cache=True, nogil=True, error_model="numpy")
def aggregate(n, kind, x, side, table, agg):
    """Square (on a line: interval) aggregates of side ``side`` over the fluid particles:
    cell (c_0, c_1) = floor((x - min x) / side) per axis, numbered along the axis with fewer
    cells first (key = c_slow n_fast + c_fast: a narrow band for A_c), the keys that hold
    a particle renumbered 0 .. nc - 1 in key order into ``agg`` (-1 off the fluid);
    ``x`` of shape (n, dim), ``table`` scratch of at least the number of keys. Returns nc,
    or -(number of keys) where ``table`` is too short (call again with a longer one)."""
    dim = x.shape[1]
    lo0 = lo1 = math.inf
    hi0 = hi1 = -math.inf
    for i in range(n):
        if kind[i] != 0:
            continue
        lo0 = min(lo0, x[i, 0])
        hi0 = max(hi0, x[i, 0])
        if dim > 1:
            lo1 = min(lo1, x[i, 1])
            hi1 = max(hi1, x[i, 1])
    if lo0 > hi0:
        return 0
    n0 = int((hi0 - lo0) / side) + 1
    n1 = int((hi1 - lo1) / side) + 1 if dim > 1 else 1
    keys = n0 * n1
    if keys > table.size:
        return -keys
    fast0 = n0 <= n1                 # axis 0 has fewer cells: it varies fastest
    table[:keys] = 0
    for i in range(n):
        if kind[i] != 0:
            agg[i] = -1
            continue
        c0 = min(int((x[i, 0] - lo0) / side), n0 - 1)
        c1 = min(int((x[i, 1] - lo1) / side), n1 - 1) if dim > 1 else 0
        key = c1 * n0 + c0 if fast0 else c0 * n1 + c1
        agg[i] = key
        table[key] = 1
    nc = 0
    for key in range(keys):
        if table[key] != 0:
            table[key] = nc
            nc += 1
    for i in range(n):
        if kind[i] == 0:
            agg[i] = table[agg[i]]
    return nc


@njit(cache=True, nogil=True, error_model="numpy")
def coarse_rows(n, kind, m, row, cols, vals, dt, agg, tcap, tcnt, tcol, tval):
    """T = S R^T, S = M (I - dt L) (the symmetric form of the system), R the aggregation
    (R_ai = 1 where fluid particle i is in aggregate ``agg[i]``; -1 off the fluid, as
    ``aggregate`` leaves it): row i of T holds, per aggregate b among i's and its fluid
    neighbours', T_ib = sum over j in b of S_ij, with S_ii = m_i (1 + dt d_i) (d_i over
    every pair, buffers included: their values are fixed) and S_ij = -dt m_i a_ij. A
    neighbour in i's own aggregate a adds dt m_i a_ij - dt m_i a_ij = 0 to T_ia, so
    T_ia = m_i (1 + dt (sum of a_ij over the buffers and the other aggregates)), without
    the cancellation. Rows of ``tcap`` slots (row i from i tcap, ``tcnt[i]`` used; 0 off
    the fluid). Returns (the longest row, the half-bandwidth of A_c = R T: the largest
    |b - agg[i]|); call again with a larger ``tcap`` where the first exceeds it."""
    longest = 0
    bw = 0
    for i in range(n):
        tcnt[i] = 0
        if kind[i] != 0 or tcap < 1:
            continue
        k0 = i * tcap
        a = agg[i]
        w = dt * m[i]
        cnt = 1
        tcol[k0] = a
        out = 0.0                     # dt sum of a_ij leaving aggregate a
        for k in range(row[i], row[i + 1]):
            b = agg[cols[k]]
            if b == a:
                continue
            v = w * vals[k]
            out += v
            if b < 0:                 # a buffer: on the diagonal only
                continue
            slot = -1
            for s in range(1, min(cnt, tcap)):
                if tcol[k0 + s] == b:
                    slot = s
                    break
            if slot >= 0:
                tval[k0 + slot] -= v
            else:
                if cnt < tcap:
                    tcol[k0 + cnt] = b
                    tval[k0 + cnt] = -v
                cnt += 1
                bw = max(bw, abs(b - a))
        tval[k0] = m[i] + out
        tcnt[i] = min(cnt, tcap)
        longest = max(longest, cnt)
    return longest, bw


@njit(cache=True, nogil=True, error_model="numpy")
def coarse_matrix(n, kind, agg, tcap, tcnt, tcol, tval, ac):
    """A_c = R S R^T = R T (``coarse_rows``): A_c[a, b] = sum over i in a of T_ib, stored as
    its lower band, ``ac[a, a - b]`` = A_c[a, b] for a - bw <= b <= a."""
    ac[:, :] = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        a = agg[i]
        for k in range(i * tcap, i * tcap + tcnt[i]):
            b = tcol[k]
            if b <= a:
                ac[a, a - b] += tval[k]


@njit(cache=True, nogil=True, error_model="numpy")
def cholesky(ac):
    """In place: the lower band ``ac`` (as ``coarse_matrix`` stores it) of a symmetric
    positive definite matrix becomes that of its Cholesky factor L (the factor of a band
    matrix keeps the band). Returns False where a pivot is not positive."""
    nc = ac.shape[0]
    bw = ac.shape[1] - 1
    for j in range(nc):
        s = ac[j, 0]
        for k in range(max(0, j - bw), j):
            s -= ac[j, j - k] * ac[j, j - k]
        if not s > 0.0:
            return False
        d = s ** 0.5
        ac[j, 0] = d
        for i in range(j + 1, min(nc, j + bw + 1)):
            t = ac[i, i - j]
            for k in range(max(0, i - bw), j):
                t -= ac[i, i - k] * ac[j, j - k]
            ac[i, i - j] = t / d
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def band_solve(chol, rc):
    """rc <- A_c^-1 rc (``chol``: the band of the Cholesky factor of A_c), by two
    triangular solves, both by rows of L."""
    nc = rc.size
    bw = chol.shape[1] - 1
    for a in range(nc):
        s = rc[a]
        for b in range(max(0, a - bw), a):
            s -= chol[a, a - b] * rc[b]
        rc[a] = s / chol[a, 0]
    for a in range(nc - 1, -1, -1):
        rc[a] /= chol[a, 0]
        for b in range(max(0, a - bw), a):
            rc[b] -= chol[a, a - b] * rc[a]


@njit(cache=True, nogil=True, error_model="numpy")
def coarse_start(n, kind, m, agg, tcap, tcnt, tcol, tval, chol, rc, closed, mt, x, r):
    """The deflated start: x += R^T y, r -= A R^T y with y = A_c^-1 R M r, so that
    R M r = 0 (the residual has no part on the aggregates, and no mass); (A R^T y)_i =
    (T y)_i / m_i. ``closed`` (A 1 = 1, sum m r = 0): R^T y has no mass but for the
    round-off of the coarse solve, which is taken out with its M-mean s (x += R^T y - s,
    r -= A R^T y - s; ``mt`` = sum m over the fluid). Returns max |r| over the fluid."""
    rc[:] = 0.0
    for i in range(n):
        if kind[i] == 0:
            rc[agg[i]] += m[i] * r[i]
    band_solve(chol, rc)
    shift = 0.0
    if closed:
        for i in range(n):
            if kind[i] == 0:
                shift += m[i] * rc[agg[i]]
        shift /= mt
    rmax = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        x[i] += rc[agg[i]] - shift
        s = 0.0
        for k in range(i * tcap, i * tcap + tcnt[i]):
            s += tval[k] * rc[tcol[k]]
        r[i] -= s / m[i] - shift
        rmax = max(rmax, abs(r[i]))
    return rmax


@njit(cache=True, nogil=True, error_model="numpy")
def coarse_transpose(n, kind, tcap, tcnt, tcol, tval, nc, hrow, hidx, hval):
    """H = T^T by aggregates (``coarse_rows``' T): aggregate a's entries in
    hrow[a] <= k < hrow[a + 1], particle ``hidx[k]``, value ``hval[k]`` = T_ia, in particle
    order, so that R S z = T^T z is one gather per aggregate (summed in a register; a
    scatter by the rows of T waits on each store to the aggregate it adds to). Returns
    the number of entries."""
    hrow[:nc + 1] = 0
    for i in range(n):
        if kind[i] == 0:
            for k in range(i * tcap, i * tcap + tcnt[i]):
                hrow[tcol[k] + 1] += 1
    for a in range(nc):
        hrow[a + 1] += hrow[a]
    for i in range(n):
        if kind[i] != 0:
            continue
        for k in range(i * tcap, i * tcap + tcnt[i]):
            a = tcol[k]
            slot = hrow[a]
            hidx[slot] = i
            hval[slot] = tval[k]
            hrow[a] = slot + 1
    for a in range(nc, 0, -1):       # hrow[a] holds the end of a now: back to the starts
        hrow[a] = hrow[a - 1]
    hrow[0] = 0
    return hrow[nc]


@njit(cache=True, nogil=True, error_model="numpy")
def coarse_project(n, kind, m, r, agg, hrow, hidx, hval, chol, rc, z):
    """z <- (I - Q A) z, Q = R^T A_c^-1 R M: z minus its A-orthogonal projection on the
    aggregates (R M A z = R S z = T^T z, S symmetric: ``coarse_transpose``). Returns
    (sum m z, sum m r z, sum m r) over the fluid."""
    for a in range(rc.size):
        s = 0.0
        for k in range(hrow[a], hrow[a + 1]):
            s += hval[k] * z[hidx[k]]
        rc[a] = s
    band_solve(chol, rc)
    mz = 0.0
    mrz = 0.0
    mr = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        zi = z[i] - rc[agg[i]]
        z[i] = zi
        mz += m[i] * zi
        mrz += m[i] * r[i] * zi
        mr += m[i] * r[i]
    return mz, mrz, mr


@njit(cache=True, nogil=True, error_model="numpy")
def data_range(n, kind, m, c):
    """(lo, hi, mass): the range of C over the fluid and the buffers (the values a solve
    starts from and holds fixed; (I - dt L)^-1 has no negative entries and unit row sums
    on them, so the exact answer lies in it) and sum m C over the fluid."""
    lo = math.inf
    hi = -math.inf
    mass = 0.0
    for i in range(n):
        if kind[i] < 0:
            continue
        lo = min(lo, c[i])
        hi = max(hi, c[i])
        if kind[i] == 0:
            mass += m[i] * c[i]
    return lo, hi, mass


@njit(cache=True, nogil=True, error_model="numpy")
def keep_range(n, kind, m, c, lo, hi, mass):
    """``diffusion.keep_bounds`` on the fluid entries of ``c``: C clipped to [lo, hi], then
    sum m C restored to ``mass`` (NaN: to its value before the clip) by moving every C
    towards the bound on the side of the defect in proportion to its room there (so C
    stays in [lo, hi]). Returns how far C was outside [lo, hi] before (0 if inside)."""
    before = 0.0
    out = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        ci = c[i]
        before += m[i] * ci
        out = max(out, lo - ci, ci - hi)
    if out <= 0.0 and mass != mass:
        return 0.0                    # inside, and no mass to restore: nothing to do
    target = before if mass != mass else mass
    after = 0.0
    for i in range(n):
        if kind[i] == 0:
            ci = min(max(c[i], lo), hi)
            c[i] = ci
            after += m[i] * ci
    defect = target - after
    total = 0.0
    for i in range(n):
        if kind[i] == 0:
            total += m[i] * ((hi - c[i]) if defect > 0.0 else (c[i] - lo))
    if total > 0.0:
        f = defect / total
        for i in range(n):
            if kind[i] == 0:
                c[i] += f * ((hi - c[i]) if defect > 0.0 else (c[i] - lo))
    return max(out, 0.0)


@njit(cache=True, nogil=True, error_model="numpy")
def cg_solve(n, kind, m, row, cols, vals, conc, dt, tol, max_iter, closed, dinv, r, z, p, q,
             agg, chol, rc, tcap, tcnt, tcol, tval, hrow, hidx, hval):
    """Solve (I - dt L) C = C_old in place in ``conc`` (fluid entries; buffers fixed) by
    preconditioned CG from x0 = C_old, L the operator as a sparse matrix
    (``transport.diffusion_pairs``). The preconditioner is Jacobi; where ``rc`` has
    entries (the aggregates ``agg``; ``chol`` the Cholesky factor of A_c, ``tcap .. tval``
    the rows of T = S R^T: ``coarse_rows``, ``hrow .. hval`` those of T^T:
    ``coarse_transpose``) it is deflated by the aggregates (DEF2):
    the start is x0 + Q r0 and each Jacobi residual z becomes (I - Q A) z,
    Q = R^T A_c^-1 R M, so R M r = 0 at every iteration. Stops when
    max |r| <= tol max |C_old| (max over the active particles) or after ``max_iter``
    iterations; ``closed`` (no open sections), with Jacobi alone, removes the M-mean of
    every preconditioned residual (deflated, it has none), so each update keeps the
    solute mass. Work arrays ``dinv .. q`` of n or more entries. Returns (iterations,
    final max |r| / max |C_old|, status): one product with the matrix per iteration plus
    one for the first residual; status 0 converged, 1 stopped by ``max_iter``, 2 broken
    down (p A p or r z not positive: the residual is zero to round-off, which at large
    beta lies above tol, about eps beta)."""
    coarse = rc.size > 0
    jacobi_inverse(n, kind, row, vals, dt, dinv)
    bnorm = 0.0
    for i in range(n):
        bnorm = max(bnorm, abs(conc[i]))
    if bnorm == 0.0:
        return 0, 0.0, 0
    csr_rate(n, kind, row, cols, vals, conc, q)
    # r = C_old - A C_old = dt L C_old: an update by alpha = -dt along q = L C_old with
    # p = 0 (x unchanged) from r = 0
    p[:n] = 0.0
    r[:n] = 0.0
    rmax, mz, mrz, mr = cg_update(n, kind, m, -dt, p, q, conc, r, dinv, z)
    mt = 0.0
    for i in range(n):
        if kind[i] == 0:
            mt += m[i]
    target = tol * bnorm
    if rmax <= target or mt <= 0.0:
        return 0, rmax / bnorm, 0
    if coarse:
        rmax = coarse_start(n, kind, m, agg, tcap, tcnt, tcol, tval, chol, rc, closed, mt,
                            conc, r)
        if rmax <= target:
            return 0, rmax / bnorm, 0
        cg_update(n, kind, m, 0.0, p, q, conc, r, dinv, z)       # z = dinv r
        mz, mrz, mr = coarse_project(n, kind, m, r, agg, hrow, hidx, hval, chol, rc, z)
    shift = mz / mt if closed else 0.0
    rz = mrz - shift * mr
    cg_direction(n, kind, z, shift, 0.0, p)
    it = 0
    status = 1
    while it < max_iter:
        pq = cg_apply(n, kind, m, row, cols, vals, p, dt, q)
        if not pq > 0.0 or not rz > 0.0:      # breakdown: nothing left to reduce
            status = 2
            break
        alpha = rz / pq
        rmax, mz, mrz, mr = cg_update(n, kind, m, alpha, p, q, conc, r, dinv, z)
        it += 1
        if rmax <= target:
            status = 0
            break
        if coarse:
            mz, mrz, mr = coarse_project(n, kind, m, r, agg, hrow, hidx, hval, chol, rc, z)
        shift = mz / mt if closed else 0.0
        rz_new = mrz - shift * mr
        beta = rz_new / rz
        rz = rz_new
        cg_direction(n, kind, z, shift, beta, p)
    return it, rmax / bnorm, status

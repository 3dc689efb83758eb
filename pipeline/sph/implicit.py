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

Preconditioner: Jacobi, z_i = r_i / A_ii, plus an additive coarse correction
R^T A_c^-1 R M r (two-level additive Schwarz with aggregation: Saad 2003, sections 14.3-14.4;
Toselli and Widlund 2005), R summing the particles of square aggregates of a few h,
A_c = R S R^T (S = M A) a band matrix factored once per step (``coarse_matrix``,
``cholesky``). Jacobi alone leaves the condition number at about 1 + beta; the coarse
level takes out the smooth modes it cannot reach: in case 3 (beta = 1,700) CG needs about
50 iterations a step instead of 180 to the same tolerance (43 on average over 200 s).

Threads. The matrix products (``cg_apply``, ``csr_rate``) run in parallel; the O(n)
vector updates and the sums of an iteration (``cg_update``, ``coarse_add``,
``cg_direction``, the sum in ``cg_apply``) are serial: on a busy machine a parallel region costs more than their work at the sizes of
the shipped scenes (case 3, 4,000 particles, 2 numba threads on a shared 2-core machine:
6.1x the Du = 0 run with them parallel; 1.7x to 5.2x serial, as the load varied; one
thread: 2.8x), and serial sums give the same iterates whatever the thread count.

Mass. Without open sections L 1 = 0, so A 1 = 1 and sum_i m_i (A v)_i = sum_i m_i v_i: the
zero-mass vectors are invariant under A. Started from x0 = C_old the residual
r0 = dt L C_old has zero mass; a Jacobi step r / A_ii does not, so the preconditioned
residual has its M-mean removed (``closed``): z <- z - (sum m z / sum m), the
preconditioner restricted to the invariant subspace (still symmetric and positive definite
there). Then every search direction, and so every update of C, carries zero mass: the
solute mass is kept to round-off at every iteration, converged or not.

Stop. A is an M-matrix (off-diagonal entries -dt a_ij <= 0, row sums >= 1), so A^-1 >= 0
and ||A^-1||_inf <= 1: the error of an iterate in the max norm is at most its residual's,
max_i |C_i - C*_i| <= max_i |r_i|. The solve stops when max_i |r_i| <= tol max_i |C_old,i|
(max over the active particles); the exact C* lies within the range of C_old (no new
extrema), so an iterate leaves that range by at most tol max |C_old| (the recursively
updated residual; round-off adds about eps (1 + beta) |C| per iteration).
"""
from numba import njit, prange


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True, inline="always")
def _row_rate(i, row, cols, vals, x):
    """(L x)_i = sum_k vals[k] (x[cols[k]] - x_i) over row i."""
    xi = x[i]
    s = 0.0
    for k in range(row[i], row[i + 1]):
        s += vals[k] * (x[cols[k]] - xi)
    return s


@njit(cache=True, nogil=True, parallel=True)
def csr_rate(n, kind, row, cols, vals, x, out):
    """out = L x on the fluid (0 elsewhere)."""
    for i in prange(n):
        out[i] = _row_rate(i, row, cols, vals, x) if kind[i] == 0 else 0.0


@njit(cache=True, nogil=True, parallel=True)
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True, parallel=True)
def _apply(n, kind, row, cols, vals, p, dt, q):
    """q = A p = p - dt L p on the fluid (p = 0 on the buffers: the linear part of the
    operator)."""
    for i in prange(n):
        q[i] = p[i] - dt * _row_rate(i, row, cols, vals, p) if kind[i] == 0 else 0.0


@njit(cache=True, nogil=True)
def cg_apply(n, kind, m, row, cols, vals, p, dt, q):
    """q = A p (in parallel); returns sum m p q over the fluid (serially)."""
    _apply(n, kind, row, cols, vals, p, dt, q)
    pq = 0.0
    for i in range(n):
        if kind[i] == 0:
            pq += m[i] * p[i] * q[i]
    return pq


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def coarse_band(n, kind, row, cols, agg):
    """The half-bandwidth of A_c: the largest |agg[i] - agg[j]| over the pairs of fluid
    particles."""
    bw = 0
    for i in range(n):
        if kind[i] != 0:
            continue
        for k in range(row[i], row[i + 1]):
            j = cols[k]
            if kind[j] == 0:
                bw = max(bw, abs(agg[i] - agg[j]))
    return bw


@njit(cache=True, nogil=True)
def coarse_matrix(n, kind, m, row, cols, vals, dt, agg, ac):
    """A_c = R S R^T, S = M (I - dt L) (the symmetric form), R the aggregation (R_ai = 1
    where fluid particle i is in aggregate ``agg[i]``): A_c[a, b] = sum over i in a and j in
    b of S_ij; pairs with a buffer add to the diagonal only (fixed values). Stored as its
    lower band, ``ac[a, a - b]`` = A_c[a, b] for a - bw <= b <= a."""
    ac[:, :] = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        a = agg[i]
        ac[a, 0] += m[i]
        for k in range(row[i], row[i + 1]):
            w = dt * m[i] * vals[k]
            ac[a, 0] += w
            j = cols[k]
            if kind[j] == 0 and agg[j] <= a:
                ac[a, a - agg[j]] -= w


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def coarse_solve(n, kind, m, r, agg, chol, rc):
    """rc = A_c^-1 R M r (``chol``: the band of the Cholesky factor of A_c), by the
    aggregate sums and two triangular solves, both by rows of L."""
    nc = rc.size
    bw = chol.shape[1] - 1
    rc[:] = 0.0
    for i in range(n):
        if kind[i] == 0:
            rc[agg[i]] += m[i] * r[i]
    for a in range(nc):
        s = rc[a]
        for b in range(max(0, a - bw), a):
            s -= chol[a, a - b] * rc[b]
        rc[a] = s / chol[a, 0]
    for a in range(nc - 1, -1, -1):
        rc[a] /= chol[a, 0]
        for b in range(max(0, a - bw), a):
            rc[b] -= chol[a, a - b] * rc[a]


@njit(cache=True, nogil=True)
def coarse_add(n, kind, m, r, agg, rc, z):
    """z += R^T rc on the fluid; returns (sum m z, sum m r z, sum m r) over the fluid."""
    mz = 0.0
    mrz = 0.0
    mr = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        zi = z[i] + rc[agg[i]]
        z[i] = zi
        mz += m[i] * zi
        mrz += m[i] * r[i] * zi
        mr += m[i] * r[i]
    return mz, mrz, mr


@njit(cache=True, nogil=True)
def cg_solve(n, kind, m, row, cols, vals, conc, dt, tol, max_iter, closed, dinv, r, z, p, q,
             agg, chol, rc):
    """Solve (I - dt L) C = C_old in place in ``conc`` (fluid entries; buffers fixed) by
    preconditioned CG from x0 = C_old, L the operator as a sparse matrix
    (``transport.diffusion_pairs``). The preconditioner is Jacobi, plus, where ``rc`` has
    entries (the aggregates), the additive coarse correction R^T A_c^-1 R (``agg``,
    ``chol``: ``coarse_matrix`` and its Cholesky factor). Stops when
    max |r| <= tol max |C_old| (max over the active particles) or after ``max_iter``
    iterations; ``closed`` (no open sections) removes the M-mean of every preconditioned
    residual, so each update keeps the solute mass. Work arrays ``dinv .. q`` of n or
    more entries. Returns (iterations, final max |r| / max |C_old|, status): one product
    with the matrix per iteration plus one for the first residual; status 0 converged,
    1 stopped by ``max_iter``, 2 broken down (p A p or r z not positive: the residual is
    zero to round-off, which at large beta lies above tol, about eps beta)."""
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
    if coarse:
        coarse_solve(n, kind, m, r, agg, chol, rc)
        mz, mrz, mr = coarse_add(n, kind, m, r, agg, rc, z)
    mt = 0.0
    for i in range(n):
        if kind[i] == 0:
            mt += m[i]
    target = tol * bnorm
    if rmax <= target or mt <= 0.0:
        return 0, rmax / bnorm, 0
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
            coarse_solve(n, kind, m, r, agg, chol, rc)
            mz, mrz, mr = coarse_add(n, kind, m, r, agg, rc, z)
        shift = mz / mt if closed else 0.0
        rz_new = mrz - shift * mr
        beta = rz_new / rz
        rz = rz_new
        cg_direction(n, kind, z, shift, beta, p)
    return it, rmax / bnorm, status

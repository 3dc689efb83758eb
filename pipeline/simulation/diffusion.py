"""Solute diffusion of a run's tracers, by the scheme its scene names (the pair term itself
is ``sph.transport.diffusion_rate``). With the rate written dC_i/dt = sum_j a_ij (C_j - C_i),
a_ij >= 0, the stiffness of a step of length dt is its diffusion number
beta = 2 dt max_i d_i, d_i = sum_j a_ij (``diffusion_rate`` with ``diagonal``): by Gershgorin
every eigenvalue of dt L lies in [-beta, 0].

- ``"explicit"``: DC/Dt is evaluated with the other rates and kicked with the velocity
  (leap-frog); the step obeys dt <= 0.125 h^2 / Du (paper eq. 34);
- ``"rkl2"``: after each step, C is advanced over dt at the new positions by RKL2
  super-time-stepping (Meyer, Balsara and Aslam 2014): s stages are stable for
  beta <= (s^2 + s - 2) / 2, and s is the larger of the count that bound asks for and the
  count for dt up to (s^2 + s - 2)/4 steps of 0.125 h_min^2 / Du (the larger one on a line,
  the bound in a plane). Stable but only accurate while dt is short against the decay
  times of the resolved modes: its polynomial does not damp the modes with dt lambda >> 1
  (|R| up to 1 there where exp(-dt lambda) is tiny), so with Du = 1e5 on a 50 m pool one
  CFL step leaves C between 0.2 and 0.8 where it should be uniform;
- ``"chebyshev"``: after each step, C = exp(dt L) C at the new positions, by the Chebyshev
  series of the exponential on [-beta, 0] (``sph.transport.chebyshev_coefficients``,
  Tal-Ezer and Kosloff 1984) to 1e-12: about 5 sqrt(beta) evaluations of the rate (RKL2
  needs 1.4 sqrt(beta)) and the exact decay of every mode, stiff or not, so it is the
  scheme for stiff cases (Du h^-2 dt >> 1). exp(dt L) has no negative entries (a_ij >= 0):
  no new extrema, beyond the 1e-12 of the truncation. The polynomial is normalised to 1 at
  0, so the solute mass is kept to round-off; with open sections, buffers are fixed
  values and the series is the exact solution of the affine problem to the same 1e-12;
- ``"implicit"``: after each step, backward Euler at the new positions,

      (I - dt L) C_new = C_old,

  solved by conjugate gradients (Hestenes and Stiefel 1952; Saad, Iterative Methods for
  Sparse Linear Systems, 2003, alg. 9.1) in the inner product sum_i m_i u_i v_i, in which
  L is symmetric (m_i a_ij = m_j a_ji), from C_old, with Jacobi preconditioning deflated
  by aggregates of ``coarse`` x h (``coarse = 0``: Jacobi alone), on the operator
  gathered once per step into a sparse matrix (``sph.transport.diffusion_pairs``,
  ``sph.implicit``); stopped at max_i |r_i| <= cg_tol max_i |C_old,i| (max norm;
  ``cg_tol`` = 1e-8), which bounds the error in C by the same amount since I - dt L is
  an M-matrix with ||(I - dt L)^-1||_inf <= 1 (and the errors of N steps by N cg_tol
  max |C|); then C is kept in the range of C_old and the buffers' values
  (``sph.implicit.keep_range``, moving no mass). Unconditionally stable and L-stable
  (every mode decays, the stiff ones to about 1 / (dt lambda) per step), no new extrema
  (the inverse has no negative entries), mass kept to round-off at every iteration, and
  with open sections exactly the flux of the new C moved across them (``sph.implicit``:
  the deflated residual has no mass). First order in time:
  a mode of rate lambda is multiplied by 1 / (1 + dt lambda) instead of exp(-dt lambda),
  an error up to 0.2 of its amplitude where dt lambda is 1 to 4. So it is accurate where
  Du dt / h^2 >> 1 only for what it converges to, the equilibrium (the slow modes, with
  dt lambda << 1, and the quasi-steady profile between fixed buffer values; the fast ones
  are gone within a few steps instead of one); where Du dt / h^2 is small, or the
  transient of the resolved modes matters, use "explicit" (or "chebyshev", exact at
  frozen positions; case 6, Du dt / h^2 = 6: at 1 s backward Euler is 0.3 % off the
  exponential in L1, 0.7 % of max C). Cost: one neighbour pass to gather the matrix,
  then one sparse product per CG iteration: in case 3 (beta = 1,700) 18.5 a step on
  average over 200 s, 31 at most (41 and 58 to cg_tol = 1e-12 with the additive coarse
  level used before; 180 with Jacobi alone), against 5 sqrt(beta) = 210 neighbour sums
  for Chebyshev (bench/bench_stiff_diffusion.py for the wall times). ``max_stages``
  records the largest iteration count of a step (+1, the first residual),
  ``iterations`` and ``solves`` the totals.

With open sections, what a step's diffusion moves across them is accumulated in
``open.diffusive_exchange`` (pairs inside the fluid cancel), so the solute balance closes.
"""
import math

import numpy as np

from ..sph.ghosts import sync_ghost_field
from ..sph.implicit import (aggregate, cg_solve, cholesky, coarse_matrix, coarse_rows,
                            coarse_transpose, csr_compact, data_range, keep_range)
from ..sph.integrate import kick_scalar
from ..sph.transport import (chebyshev_coefficients, chebyshev_stage, diffusion_pairs,
                             diffusion_rate, rkl2_coefficients, rkl2_stage, rkl2_stages)

_WORK = ("y0", "y1", "y2", "yn", "ly0", "ly1")

SCHEMES = ("explicit", "rkl2", "chebyshev", "implicit")


class Diffusion:
    """The tracers' diffusivities and the scheme; ``max_stages`` records the largest number
    of rate evaluations in one step (RKL2 stages, Chebyshev terms, or CG iterations),
    ``max_beta`` the largest diffusion number of a step (schemes applied after the step).
    The implicit scheme also counts ``iterations`` (CG iterations of all its solves),
    ``solves``, ``unconverged`` (solves stopped by the iteration cap), ``max_residual``
    (the largest final max |r| / max |C_old|: cg_tol, or the round-off floor where CG
    broke down below it) and ``max_excursion`` (how far a solve's C fell outside the
    range of C_old, below or above, before ``keep_range``; units of C)."""

    def __init__(self, scheme, du, capacity, tol=1e-12, cg_tol=1e-8, coarse=3.0,
                 max_coarse=400):
        if scheme not in SCHEMES:
            raise ValueError(f"unknown diffusion scheme {scheme!r}: one of {SCHEMES}")
        self.scheme = scheme
        self.du = np.asarray(du, float)
        self.tol = float(tol)             # the Chebyshev series' truncation
        self.cg_tol = float(cg_tol)       # the implicit solve's stop (max |r| / max |C|)
        self.work = {k: np.zeros(capacity) for k in _WORK}
        self.row = np.zeros(capacity + 1, np.int64)       # the implicit scheme's matrix
        self.coarse = float(coarse)       # aggregate size / h (0: Jacobi alone)
        self.max_coarse = int(max_coarse)
        self.agg = np.full(capacity, -1, np.int64)
        self.table = np.zeros(0, np.int64)   # aggregation scratch (cells -> aggregate)
        self.tcap = 9                     # slots per row of T = S R^T
        self.tcnt = np.zeros(capacity, np.int64)
        self.tcol = np.zeros(0, np.int64)
        self.tval = np.zeros(0)
        self.hrow = np.zeros(0, np.int64)  # T^T by aggregates
        self.hidx = np.zeros(0, np.int64)
        self.hval = np.zeros(0)
        self.ac = np.zeros(0)             # the band of A_c and its factor
        self.rc = np.zeros(0)
        self.cols = np.zeros(0, np.int64)
        self.vals = np.zeros(0)
        self.cap = 16                     # slots per row of the one-pass gathering
        self.cols_pad = np.zeros(0, np.int64)
        self.vals_pad = np.zeros(0)
        self.max_stages = 0
        self.max_beta = 0.0
        self.iterations = 0
        self.solves = 0
        self.unconverged = 0
        self.max_residual = 0.0
        self.max_excursion = 0.0

    @property
    def explicit(self):
        return self.scheme == "explicit"

    def grow(self, capacity):
        self.work = {k: np.zeros(capacity) for k in _WORK}
        self.row = np.zeros(capacity + 1, np.int64)
        self.agg = np.full(capacity, -1, np.int64)
        self.tcnt = np.zeros(capacity, np.int64)

    def step_du(self):
        """The Du that limits the time step (0 when super-time-stepped)."""
        return float(self.du.max()) if self.explicit and self.du.size else 0.0

    def _rate(self, model, k, conc, out):
        p = model.p
        sync_ghost_field(p.n, p.ng, p.src, conc)
        diffusion_rate(p.n, p.state, model.cells, conc, self.du[k], out)

    def diffusion_number(self, model, k, dt):
        """beta = 2 dt max_i d_i of tracer k at the current positions (the spectrum of
        dt L lies in [-beta, 0])."""
        p = model.p
        n = p.n
        d = self.work["ly0"]
        diffusion_rate(n, p.state, model.cells, p.conc[k], self.du[k], d, True)
        return 2.0 * dt * float(d[:n].max()) if n else 0.0

    def rates(self, model):
        """DC/Dt of every diffusing tracer at the current positions (explicit scheme)."""
        if not self.explicit:
            return
        p = model.p
        for k in range(self.du.size):
            if self.du[k] > 0.0:
                self._rate(model, k, p.conc[k], p.dcdt[k])

    def kick(self, model, dt):
        """C += dt/2 DC/Dt (explicit scheme)."""
        if not self.explicit:
            return
        p = model.p
        n = p.n
        for k in range(self.du.size):
            if self.du[k] > 0.0:
                kick_scalar(n, p.conc[k], p.dcdt[k], 0.5 * dt)
                if model.open:
                    # pairs inside the fluid cancel: what is left crossed a section
                    model.open.diffusive_exchange[k] += (
                        0.5 * dt * float(np.dot(p.m[:n], p.dcdt[k, :n])) / model.rho_w)

    def after_step(self, model, dt):
        """Advance every diffusing tracer over ``dt`` at the current positions (the
        super-time-stepped schemes; nothing for the explicit one)."""
        if self.explicit:
            return
        p = model.p
        n = p.n
        fluid_m = p.m[:n] * (p.kind[:n] == 0)
        for k in range(self.du.size):
            if self.du[k] <= 0.0:
                continue
            if self.scheme == "implicit":
                beta = self._assemble(model, k, dt)
            else:
                beta = self.diffusion_number(model, k, dt)
            self.max_beta = max(self.max_beta, beta)
            mass0 = float(np.dot(fluid_m, p.conc[k, :n]))
            if self.scheme == "rkl2":
                self._rkl2(model, k, dt, beta)
            elif self.scheme == "implicit":
                self._implicit(model, k, dt, beta)
            else:
                self._chebyshev(model, k, dt, beta)
            if model.open:
                model.open.diffusive_exchange[k] += (
                    float(np.dot(fluid_m, p.conc[k, :n])) - mass0) / model.rho_w

    def _rkl2(self, model, k, dt, beta):
        p = model.p
        n = p.n
        h_min = float(p.h[:n].min())
        du = self.du[k]
        # dt / (dt of forward Euler's bound) = beta / 2; s^2 + s - 2 >= 2 beta
        s = max(rkl2_stages(dt, 0.125 * h_min * h_min / du), rkl2_stages(0.5 * beta, 1.0))
        if s * s + s - 2 < 2.0 * beta:       # every stage of RKL2(s) is stable to here
            raise AssertionError(f"RKL2 with {s} stages is unstable at beta = {beta}")
        self.max_stages = max(self.max_stages, s)
        w = self.work
        y0 = w["y0"]
        y0[:] = p.conc[k]
        ly0 = w["ly0"]
        self._rate(model, k, y0, ly0)
        y2, y1, yn, ly1 = w["y2"], w["y1"], w["yn"], w["ly1"]
        y2[:] = y0
        coef = rkl2_coefficients(s)
        rkl2_stage(n, y1, y0, y0, y0, ly0, ly0, 0.0, 0.0, coef[0][2], 0.0, dt)
        for j in range(2, s + 1):
            mu, nu, mu_t, gamma_t = coef[j - 1]
            self._rate(model, k, y1, ly1)
            rkl2_stage(n, yn, y1, y2, y0, ly1, ly0, mu, nu, mu_t, gamma_t, dt)
            y2, y1, yn = y1, yn, y2
        p.conc[k, :n] = y1[:n]

    def _chebyshev(self, model, k, dt, beta):
        """C <- sum_k c_k T_k(Y) C, Y = I + (2 dt / beta) L, by the three-term recurrence."""
        p = model.p
        n = p.n
        if beta <= 0.0:
            return
        coef = chebyshev_coefficients(beta, self.tol)
        self.max_stages = max(self.max_stages, coef.size - 1)
        a = 2.0 * dt / beta
        w = self.work
        t0, t1, t2, acc, lt = w["y0"], w["y1"], w["y2"], w["yn"], w["ly1"]
        t0[:] = p.conc[k]
        acc[:n] = coef[0] * t0[:n]
        self._rate(model, k, t0, lt)
        chebyshev_stage(n, t1, t0, t0, lt, 1.0, 0.0, a, coef[1], acc)
        for j in range(2, coef.size):
            self._rate(model, k, t1, lt)
            chebyshev_stage(n, t2, t1, t0, lt, 2.0, 1.0, a, coef[j], acc)
            t0, t1, t2 = t1, t2, t0
        fluid = p.kind[:n] == 0           # buffers keep their imposed values exactly
        c = p.conc[k, :n]
        fixed = p.kind[:n] > 0
        lo = min(c[fluid].min(), c[fixed].min()) if fixed.any() else c[fluid].min()
        hi = max(c[fluid].max(), c[fixed].max()) if fixed.any() else c[fluid].max()
        new = acc[:n][fluid]
        mass0 = None if model.open else float(np.dot(p.m[:n][fluid], c[fluid]))
        c[fluid] = keep_bounds(new, p.m[:n][fluid], lo, hi, mass0)

    def cg_max_iterations(self, beta):
        """The iteration cap of a solve: twice the CG bound for the condition number
        1 + beta, 2 ((sqrt(1 + beta) / 2) ln(2 / cg_tol)), plus 50."""
        return int(np.sqrt(1.0 + beta) * np.log(2.0 / self.cg_tol)) + 50

    def _assemble(self, model, k, dt):
        """Tracer k's operator at the current positions as a sparse matrix into ``row``,
        ``cols``, ``vals``: one neighbour pass into rows of ``cap`` slots
        (``sph.transport.diffusion_pairs``, again with more slots where a row is longer),
        then the gaps closed (``sph.implicit.csr_compact``); returns beta = 2 dt max d_i."""
        p = model.p
        n = p.n
        d = self.work["ly0"]
        while True:
            if self.cols_pad.size < n * self.cap:
                self.cols_pad = np.zeros(n * self.cap, np.int64)
                self.vals_pad = np.zeros(n * self.cap)
            longest = diffusion_pairs(n, p.state, model.cells, p.src, self.du[k], self.cap,
                                      self.row, self.cols_pad, self.vals_pad, d)
            if longest <= self.cap:
                break
            self.cap = int(1.25 * longest) + 1
        nnz = int(self.row[1:n + 1].sum())
        if nnz > self.vals.size:
            self.cols = np.zeros(int(1.25 * nnz) + 16, np.int64)
            self.vals = np.zeros(int(1.25 * nnz) + 16)
        csr_compact(n, self.row, self.cap, self.cols_pad, self.vals_pad, self.cols, self.vals)
        return 2.0 * dt * float(d[:n].max()) if n else 0.0

    def _coarse(self, model, fluid, dt):
        """The coarse level of the preconditioner: the fluid particles grouped into square
        aggregates of side ``coarse`` x the mean h (larger where that makes more than
        ``max_coarse`` of them), numbered along the axis with fewer of them first (a
        narrow band; ``sph.implicit.aggregate``), in ``agg``; the rows of T = S R^T
        (``sph.implicit.coarse_rows``) in ``tcnt``, ``tcol``, ``tval``, by aggregates
        (``sph.implicit.coarse_transpose``) in ``hrow``, ``hidx``, ``hval``; returns the
        band of the Cholesky factor of A_c = R S R^T (``sph.implicit.coarse_matrix``),
        empty for Jacobi alone."""
        p = model.p
        n = p.n
        if self.coarse <= 0.0 or not fluid.any():
            return np.zeros((0, 1))
        x = p.state.x[:n].reshape(n, -1)
        side = self.coarse * float(np.mean(p.h[:n][fluid]))
        while True:
            nc = aggregate(n, p.kind, x, side, self.table, self.agg)
            if nc < 0:
                self.table = np.zeros(int(1.25 * -nc) + 16, np.int64)
                continue
            if nc <= self.max_coarse:
                break
            side *= 1.05 * (nc / self.max_coarse) ** (1.0 / x.shape[1])
        while True:
            if self.tcol.size < n * self.tcap:
                self.tcol = np.zeros(n * self.tcap, np.int64)
                self.tval = np.zeros(n * self.tcap)
            longest, bw = coarse_rows(n, p.kind, p.m, self.row, self.cols, self.vals, dt,
                                      self.agg, self.tcap, self.tcnt, self.tcol, self.tval)
            if longest <= self.tcap:
                break
            self.tcap = longest
        size = nc * (bw + 1)
        if self.ac.size < size:
            self.ac = np.zeros(int(1.25 * size) + 16)
        ac = self.ac[:size].reshape(nc, bw + 1)
        coarse_matrix(n, p.kind, self.agg, self.tcap, self.tcnt, self.tcol, self.tval, ac)
        if self.hrow.size < nc + 1:
            self.hrow = np.zeros(int(1.25 * nc) + 16, np.int64)
        if self.hidx.size < self.tcol.size:
            self.hidx = np.zeros(self.tcol.size, np.int64)
            self.hval = np.zeros(self.tcol.size)
        coarse_transpose(n, p.kind, self.tcap, self.tcnt, self.tcol, self.tval, nc, self.hrow,
                         self.hidx, self.hval)
        if not cholesky(ac):           # A_c is R S R^T, S SPD: only round-off could do it
            return np.zeros((0, 1))
        if self.rc.size < nc:
            self.rc = np.zeros(int(1.25 * nc) + 16)
        return ac

    def _implicit(self, model, k, dt, beta):
        """C <- (I - dt L)^-1 C (backward Euler) by CG (``sph.implicit.cg_solve``), Jacobi
        deflated by the aggregates of ``_coarse``, on the matrix of ``_assemble``, from C and
        to max |r| <= cg_tol max |C|; then C kept in the range of the data with the mass
        the solve reached (``sph.implicit.keep_range``; what it removes is at most that
        tolerance: ``max_excursion``)."""
        p = model.p
        n = p.n
        if beta <= 0.0:
            return
        w = self.work
        c = p.conc[k]
        lo, hi, mass0 = data_range(n, p.kind, p.m, c)
        closed = not model.open
        chol = self._coarse(model, p.kind[:n] == 0, dt)
        it, res, status = cg_solve(n, p.kind, p.m, self.row, self.cols, self.vals, c, dt,
                                   self.cg_tol, self.cg_max_iterations(beta), closed,
                                   w["y0"], w["y1"], w["y2"], w["yn"], w["ly1"], self.agg,
                                   chol, self.rc[:chol.shape[0]], self.tcap, self.tcnt,
                                   self.tcol, self.tval, self.hrow, self.hidx, self.hval)
        self.iterations += it
        self.solves += 1
        self.max_stages = max(self.max_stages, it + 1)   # +1: the first residual
        self.max_residual = max(self.max_residual, res)
        if status == 1:
            self.unconverged += 1
        # closed: the mass before (the solve keeps it); open: the mass the solve reached,
        # the old one plus what crossed the sections at the new C (the deflated residual
        # has no mass: sph.implicit); clipping moves none of it
        out = keep_range(n, p.kind, p.m, c, lo, hi, mass0 if closed else math.nan)
        self.max_excursion = max(self.max_excursion, out)


def keep_bounds(c, m, lo, hi, mass=None):
    """The series' last 1e-12 (its truncation and round-off, which grows with the number
    of terms) removed: C clipped to [lo, hi], the range of the data (exp(dt L) has no
    negative entries, so the exact answer lies there), and then, where ``mass`` is given
    (no open sections), sum m C restored to it by moving every C towards the bound on the
    side of the defect in proportion to its room there, which keeps C inside [lo, hi]
    (the implicit scheme's own, in numba: ``sph.implicit.keep_range``)."""
    np.clip(c, lo, hi, out=c)
    if mass is None:
        return c
    defect = mass - float(np.dot(m, c))
    room = (hi - c) if defect > 0.0 else (c - lo)
    total = float(np.dot(m, room))
    if total > 0.0:
        c += (defect / total) * room
    return c


def operator_matrix(model, k):
    """The n x n matrix of tracer k's diffusion operator at the current positions
    (column j: the rate of the unit field at particle j, ghosts following), for checks on
    small particle sets: exp(dt L) C is the exact frozen-position answer."""
    p = model.p
    n = p.n
    dif = model.diffusion
    out = np.zeros(p.capacity)
    unit = np.zeros(p.capacity)
    L = np.zeros((n, n))
    for j in range(n):
        unit[:] = 0.0
        unit[j] = 1.0
        dif._rate(model, k, unit, out)
        L[:, j] = out[:n]
    return L


#: the explicit scheme's step limit this many times below the CFL step draws a warning
EXPLICIT_STIFF = 100.0


def explicit_step_note(model, cfl):
    """A warning (or None) when the explicit diffusion step 0.125 h0^2 / Du of the initial
    state is more than ``EXPLICIT_STIFF`` times shorter than its CFL step (paper eq. 34):
    the run would take that many times more steps than its flow needs."""
    if model.diffusion.scheme != "explicit" or not np.any(model.tracer_du > 0.0):
        return None
    p = model.p
    n = p.n
    f = model.fluid()
    if not f.any():
        return None
    h = p.h[:n][f]
    c = np.sqrt(model.g * np.maximum(p.rho[:n][f], 0.0) / model.rho_w)
    u = np.abs(p.v[:n][f]) if p.v.ndim == 1 else np.hypot(p.v[:n][f, 0], p.v[:n][f, 1])
    dt_cfl = float(np.min(cfl * h / (c + u + 1e-300)))
    du = float(np.max(model.tracer_du))
    dt_du = float(0.125 * np.min(h) ** 2 / du)
    ratio = dt_cfl / dt_du
    if ratio <= EXPLICIT_STIFF:
        return None
    return (f"explicit diffusion: Du = {du:g} m2/s limits the step to 0.125 h^2 / Du = "
            f"{dt_du:.3g} s, {ratio:,.0f} times shorter than the flow's CFL step {dt_cfl:.3g} s "
            "(the run takes about that many times more steps): set numerics.diffusion = "
            "\"implicit\" (or \"rkl2\", \"chebyshev\")")

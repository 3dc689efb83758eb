"""Implicit diffusion (``numerics.diffusion = "implicit"``): backward Euler, (I - dt L) C = C_old,
solved by Jacobi-preconditioned conjugate gradients on the SPH operator gathered into a
sparse matrix (``sph.transport.diffusion_pairs``, ``sph.implicit.cg_solve``).

The judges, on the scenes of ``test_stiff_diffusion`` (the still half-and-half pool on a
line, the jittered 14 x 14 square in a plane):
- the solve is the backward-Euler answer of the same operator: (I - dt L)^-1 C0 solved
  densely in extended precision (numpy's long double; a double solve is itself off by up
  to eps beta), to cg_tol + eps beta: the stop is max |r| <= cg_tol max |C0| and
  ||A^-1||_inf <= 1, so the error is at most that, plus the round-off of a product with
  A (entries up to beta = 2 dt max d_i: 1.7e6 on the pool at Du = 1e7); at the default
  cg_tol (1e-8) and at 1e-12 (the solver itself);
- against the explicit path and exp(t L) C0: the scheme's own first-order error. For a
  step of C (C0 = 1/2 + sum_k odd (2 / (k pi)) (+-1) cos(k pi x / L) on a pool of length
  L), each mode is multiplied by 1 / (1 + z_k) instead of exp(-z_k), z_k = dt Du (k pi / L)^2,
  so max |C_BE - C_exact| <= E = sum_k odd (2 / (k pi)) |1 / (1 + z_k) - exp(-z_k)| over the
  resolved modes (k up to the particle count). E is the tolerance, plus the explicit
  path's own error against the exponential (bounded in test_stiff_diffusion);
- solute mass to 1e-12 relative, C in [0, 1] to 1e-12 (and the raw solve, before
  ``keep_range``, inside that range to the tolerance too); with open sections, what a
  solve, converged or not, moves across them is the flux at its new C, to round-off;
  the open sections (case 2 against Ogata-Banks, the balance to round-off) are in
  test_stiff_diffusion, beside Chebyshev.
"""
import numpy as np
import pytest
from scipy.linalg import expm

from test_stiff_diffusion import T, _pool, _run_pool, explicit_plane, plane_model

from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
from pipeline.simulation.diffusion import operator_matrix
from pipeline.sph.ghosts import sync_ghost_field
from pipeline.sph.implicit import cg_solve, csr_rate
from pipeline.sph.transport import diffusion_rate

DUS = [1e2, 1e4, 1e5, 1e7]
EPS = np.finfo(float).eps
# |C_explicit - exp(T L) C0| on the pool and the plane (test_stiff_diffusion: the explicit
# scheme's first-order error after 24 / 29 steps at 1e2, 2,400 / 2,900 at 1e4; uniform at 1e5)
EXPLICIT_ERROR = {1e2: 5e-3, 1e4: 2e-4, 1e5: 1e-10}
EXPLICIT_2D = (1e2, 1e4)      # 1e5 in a plane is 28,000 explicit steps (the benchmark)


def be_error_estimate(du, length, modes, dt=T):
    """E: the largest departure of one backward-Euler step from the exact decay of a step
    of C (from 0 to 1 at mid-length), summed over the modes of the pool."""
    k = np.arange(1, modes + 1, 2)
    z = dt * du * (k * np.pi / length) ** 2
    return float(np.sum(2.0 / (k * np.pi) * np.abs(1.0 / (1.0 + z) - np.exp(-z))))


def backward_euler(L, c0, dt=T):
    """(I - dt L)^-1 C0 by Gaussian elimination with partial pivoting in long double."""
    a = (np.eye(c0.size) - dt * L).astype(np.longdouble)
    b = c0.astype(np.longdouble)
    n = b.size
    for k in range(n):
        piv = k + int(np.argmax(np.abs(a[k:, k])))
        a[[k, piv]] = a[[piv, k]]
        b[[k, piv]] = b[[piv, k]]
        f = a[k + 1:, k] / a[k, k]
        a[k + 1:, k:] -= np.outer(f, a[k, k:])
        b[k + 1:] -= f * b[k]
    x = np.zeros(n, np.longdouble)
    for k in range(n - 1, -1, -1):
        x[k] = (b[k] - a[k, k + 1:] @ x[k + 1:]) / a[k, k]
    return x.astype(float)


def _still_pool(du, t_end=T, cg_tol=None):
    """The half-and-half pool run to ``t_end`` by the implicit scheme (``cg_tol``: the
    solve's stop, None the default): (C of the fluid, C0, L of the fluid, Simulation,
    solute mass at 0, the steps' dt)."""
    sim = Simulation(_pool(du, "implicit"), progress=False)
    m = sim.model
    if cg_tol is not None:
        m.diffusion.cg_tol = cg_tol
    m.update()
    f = m.fluid()
    c0 = m.p.conc[0, :m.p.n][f].copy()
    L = operator_matrix(m, 0)[np.ix_(f, f)]
    mass0 = m.solute_mass()[0]
    dts = []
    while sim.time < t_end - 1e-12:
        dts.append(min(m.stable_dt(sim.scene.numerics.cfl), t_end - sim.time))
        sim.advance(dts[-1])
    return m.p.conc[0, :m.p.n][f].copy(), c0, L, sim, mass0, dts


TOLS = [None, 1e-12]         # the default stop, and the solver to round-off


@pytest.fixture(scope="module")
def pool():
    return {(du, tol): _still_pool(du, cg_tol=tol) for du in DUS for tol in TOLS}


# ----------------------------------------------------------------- a line: the still pool

@pytest.mark.parametrize("tol", TOLS)
@pytest.mark.parametrize("du", DUS)
def test_pool_is_backward_euler_of_the_operator(pool, du, tol):
    c, c0, L, sim, mass0, dts = pool[du, tol]
    d = sim.model.diffusion
    assert dts == [T]                                 # one CFL step, 24 to 2.4e6 explicit ones
    assert d.cg_tol == (tol or 1e-8)
    bound = d.cg_tol + EPS * d.max_beta
    assert np.abs(c - backward_euler(L, c0)).max() <= bound
    assert abs(sim.model.solute_mass()[0] - mass0) <= 1e-12 * mass0
    assert c.min() >= -1e-12 and c.max() <= 1.0 + 1e-12
    assert d.max_excursion <= bound                   # the raw solve too, before keep_bounds
    assert d.solves == 1 and d.unconverged == 0 and d.max_residual <= bound
    assert d.max_stages == d.iterations + 1 and d.max_beta > 1.0


@pytest.mark.parametrize("du", DUS)
def test_pool_against_the_exponential_and_the_explicit_path(pool, du):
    """Backward Euler's first-order error is the tolerance: E (the modal estimate) against
    exp(T L) C0, and E plus the explicit scheme's own error against the explicit path
    (1e2 ... 1e5; at 1e7, 2.4 million explicit steps, the exponential is uniform to
    e^-1970 and stands for it)."""
    c, c0, L, *_ = pool[du, None]
    e = be_error_estimate(du, 50.0, c0.size)
    err = np.abs(c - expm(T * L) @ c0).max()
    assert err <= e
    assert err >= 0.5 * e                             # first order: the error is this big
    if du in EXPLICIT_ERROR:
        ce, *_ = _run_pool(du, "explicit")
        assert np.abs(c - ce).max() <= e + EXPLICIT_ERROR[du]
    else:
        assert np.abs(c - 0.5).max() <= e


def test_pool_equilibrium_of_issue_8():
    """Du = 1e5: the explicit path is uniform to 1e-9 at 0.05 s (24,000 steps); one implicit
    step is not (the slowest mode is multiplied by 1 / (1 + dt lambda_1) = 0.048, where
    exp(-dt lambda_1) = 3e-9), but a few CFL steps reach the same equilibrium: to 1 s (ten
    steps of 0.1 s) the modes fall by prod_steps (1 + z_k)^-1, and
    sum_k (2 / (k pi)) prod (1 + z_k)^-1 = 1e-16 bounds max |C - 1/2| (the equilibrium:
    sum m C / sum m = 1/2), beside each solve's own cg_tol + eps beta (the errors of
    the solves add up at most: ||A^-1||_inf <= 1)."""
    c, c0, _, sim, mass0, dts = _still_pool(1e5, 1.0)
    k = np.arange(1, c0.size + 1, 2)
    lam = 1e5 * (k * np.pi / 50.0) ** 2
    decay = np.prod([1.0 / (1.0 + dt * lam) for dt in dts], axis=0)
    bound = float(np.sum(2.0 / (k * np.pi) * decay))
    assert len(dts) >= 10 and bound <= 1e-15
    solves = len(dts) * (sim.model.diffusion.cg_tol + EPS * sim.model.diffusion.max_beta)
    assert np.abs(c - 0.5).max() <= bound + solves
    assert abs(sim.model.solute_mass()[0] - mass0) <= 1e-12 * mass0
    one, *_ = _still_pool(1e5)
    assert 0.02 <= np.abs(one - 0.5).max() <= be_error_estimate(1e5, 50.0, c0.size)


def test_the_matrix_is_the_rate_with_wall_ghosts():
    """The sparse matrix (ghosts of the walls folded onto the particles they mirror) gives
    ``diffusion_rate`` to round-off."""
    sim = Simulation(_pool(1e5, "implicit"), progress=False)
    m = sim.model
    m.update()
    p = m.p
    n = p.n
    assert p.ng > 0
    d = m.diffusion
    d._assemble(m, 0, T)
    rate = np.zeros(p.capacity)
    sync_ghost_field(n, p.ng, p.src, p.conc[0])
    # the operator's coefficient: Du over the lattice moment (kernels.laplacian_moment)
    diffusion_rate(n, p.state, m.cells, p.conc[0], d.du[0], rate)
    csr = np.zeros(p.capacity)
    csr_rate(n, p.kind, d.row, d.cols, d.vals, p.conc[0], csr)
    assert np.abs(csr[:n] - rate[:n]).max() <= 1e-12 * np.abs(rate[:n]).max()


def _truncated(m, coarse, closed, iterations, dt=T, tol=1e-12):
    """``iterations`` CG iterations of one step of ``dt`` on model ``m`` (its C left as it
    was): (C after, C before, iterations done, final max |r| / max |C|, status)."""
    p = m.p
    n = p.n
    d = m.diffusion
    d.coarse = coarse
    d._assemble(m, 0, dt)
    chol = d._coarse(m, p.kind[:n] == 0, dt)
    assert (chol.shape[0] > 1) == (coarse > 0)        # the deflated, or Jacobi alone
    w = d.work
    c = p.conc[0].copy()
    out = cg_solve(n, p.kind, p.m, d.row, d.cols, d.vals, c, dt, tol, iterations, closed,
                   w["y0"], w["y1"], w["y2"], w["yn"], w["ly1"], d.agg, chol,
                   d.rc[:chol.shape[0]], d.tcap, d.tcnt, d.tcol, d.tval, d.hrow, d.hidx,
                   d.hval)
    return (c, p.conc[0].copy()) + tuple(out)


def test_a_truncated_solve_keeps_the_mass():
    """Three CG iterations, far from converged, move no solute when the M-mean is taken
    out of the start's coarse correction and of each preconditioned residual
    (``closed``): to round-off, deflated (the default) or with Jacobi alone. Without
    that, the deflated solve still keeps it to the round-off of its coarse solves (its
    residuals have R M r = 0: no mass), about eps max |r0| / max |C| = 1e-16 x 6,000
    here; Jacobi alone does not (Jacobi is not mass-neutral where the diagonal varies:
    the jittered plane)."""
    m = plane_model(1e5, "implicit")
    p = m.p
    n = p.n
    mass0 = float(p.m[:n] @ p.conc[0, :n])
    for coarse in (3.0, 0.0):
        for closed in (True, False):
            c, _, it, res, status = _truncated(m, coarse, closed, 3)
            assert it == 3 and res > 1e-6 and status == 1
            change = abs(float(p.m[:n] @ c[:n]) - mass0) / mass0
            bound = 1e-15 if closed else (1e-12 if coarse else None)
            assert (change <= bound) if bound else (change > 1e-6), (coarse, closed, change)


def test_a_truncated_solve_across_open_sections_moves_their_flux():
    """With open sections (case 2 at Du = 2000, its inflow of C = 1 and its outflow,
    after 20 steps; a step of its CFL dt, Du dt / h^2 about 150), one deflated CG
    iteration, far from converged, moves across them exactly the flux of its own
    iterate: sum m (C - C_old) = dt sum_i m_i (L C)_i over the fluid (pairs inside the
    fluid cancel: m_i a_ij is symmetric; what is left are the pairs with buffers), to
    round-off of the solute mass, since sum m r = sum_a (R M r)_a = 0. Jacobi alone
    misses it by sum m r."""
    scene = load_scene("scenarios/case2_unit_step.toml", "du50",
                       ["tracer.C.Du=2000.0", 'numerics.diffusion="implicit"'])
    sim = Simulation(scene, progress=False)
    for _ in range(20):
        sim.advance(sim.model.stable_dt(scene.numerics.cfl))
    m = sim.model
    p = m.p
    n = p.n
    f = p.kind[:n] == 0
    assert m.open and (p.kind[:n] > 0).any()
    dt = m.stable_dt(scene.numerics.cfl)
    mass = float(p.m[:n][f] @ p.conc[0, :n][f])
    rate = np.zeros(p.capacity)
    miss = {}
    for coarse in (3.0, 0.0):
        c, c_old, it, res, status = _truncated(m, coarse, False, 1, dt)
        assert it == 1 and status == 1 and res > 1e-6
        csr_rate(n, p.kind, m.diffusion.row, m.diffusion.cols, m.diffusion.vals, c, rate)
        moved = float(p.m[:n][f] @ (c[:n][f] - c_old[:n][f]))
        miss[coarse] = abs(moved - dt * float(p.m[:n][f] @ rate[:n][f])) / mass
    assert miss[3.0] <= 1e-14 and miss[0.0] > 1e-6, miss


# ----------------------------------------------------------------- a plane of particles

def test_both_preconditioners_give_the_same_solve():
    """Jacobi alone (``coarse = 0``) and Jacobi deflated by the aggregates (the default)
    solve the same system, at cg_tol = 1e-12, to the dense backward-Euler answer within
    that plus eps beta; in a plane the deflated solve takes far fewer iterations (case 3:
    about 20 per step against 130 at the default cg_tol)."""
    out = {}
    for coarse in (0.0, 3.0):
        m = plane_model(1e5, "implicit")
        c_old = m.p.conc[0].copy()
        L = operator_matrix(m, 0)
        m.diffusion.coarse = coarse
        m.diffusion.cg_tol = 1e-12
        m.diffusion.after_step(m, T)
        out[coarse] = (m.p.conc[0].copy(), m.diffusion)
        bound = 1e-12 + EPS * m.diffusion.max_beta
        assert np.abs(out[coarse][0] - backward_euler(L, c_old)).max() <= bound
    (_, d0), (_, d3) = out[0.0], out[3.0]
    assert d0.unconverged == d3.unconverged == 0
    assert d3.iterations < d0.iterations


def test_one_and_two_threads_give_the_same_solve():
    """The products run in parallel row by row and every sum is serial: the iterates, and
    so C, do not depend on the thread count (bit for bit)."""
    import numba

    threads = numba.get_num_threads()
    out = []
    try:
        for th in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(th)
            m = plane_model(1e5, "implicit")
            m.diffusion.after_step(m, T)
            out.append(m.p.conc[0].copy())
    finally:
        numba.set_num_threads(threads)
    assert np.array_equal(out[0], out[1])


@pytest.mark.parametrize("du", DUS)
def test_plane_is_backward_euler_and_meets_the_explicit_path(du):
    m = plane_model(du, "implicit")
    c0 = m.p.conc[0].copy()
    mass0 = float(m.p.m @ c0)
    L = operator_matrix(m, 0)
    m.diffusion.after_step(m, T)
    c = m.p.conc[0]
    assert m.diffusion.max_beta > 1.0                 # stiff: beyond forward Euler's reach
    bound = m.diffusion.cg_tol + EPS * m.diffusion.max_beta
    assert np.abs(c - backward_euler(L, c0)).max() <= bound
    assert abs(float(m.p.m @ c) - mass0) <= 1e-12 * mass0
    assert c.min() >= -1e-12 and c.max() <= 1.0 + 1e-12 and m.diffusion.max_excursion <= bound
    # the square, 14 m across, free sides: the modes of a 14 m pool; the particles are
    # jittered, so E holds to 10 % (measured: 0.96 E at most)
    e = 1.1 * be_error_estimate(du, 14.0, 14)
    assert np.abs(c - expm(T * L) @ c0).max() <= e
    if du in EXPLICIT_2D:
        ex = plane_model(du, "explicit")
        explicit_plane(ex, T)
        assert np.abs(c - ex.p.conc[0]).max() <= e + EXPLICIT_ERROR[du]

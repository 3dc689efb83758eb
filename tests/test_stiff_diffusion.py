"""Stiff diffusion (issue 8): the step's diffusion number, RKL2's stage stability, and the
Chebyshev exponential scheme against the explicit path and the exact frozen-position answer
exp(t L) C0 (L: the SPH diffusion operator as a matrix), on a line and in a plane, with
Du = 1e2 ... 1e7 where one CFL step is up to 2e5 explicit steps long.

The judge on a still pool: particles do not move, so the explicit path (leap-frog kicks at
0.125 h^2 / Du) converges to exp(t L) C0 as its step goes to 0; its own error is first
order in that step. The Chebyshev series is truncated at 1e-12 (times |C0| in the M-norm),
so it must meet exp(t L) C0 to 1e-12 per unit of C times a few (sqrt(n) between the
norms, and the round-off of up to 10^4 terms).
"""
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import expm

from pipeline.runner import run_scene
from pipeline.exact import unit_step
from pipeline.exact.pool import closed_pool_step
from pipeline.scenario import load_scene
from pipeline.scenario.model import Scene
from pipeline.simulation import Simulation
from pipeline.simulation.diffusion import Diffusion, operator_matrix
from pipeline.sph.density import summation_density
from pipeline.sph.kernels import lattice_sum
from pipeline.sph.neighbours import build_cells, cell_max_h, gather_sorted, make_cells
from pipeline.sph.state import allocate_scratch, allocate_state
from pipeline.sph.transport import chebyshev_coefficients, rkl2_stability

T = 0.05          # s: one CFL step of the 50 m pool at dx = 1 m
DUS = [1e2, 1e4, 1e5, 1e7]
RHO_W = 1000.0


# ----------------------------------------------------------------- the polynomials

@pytest.mark.parametrize("beta", [0.5, 10.0, 1e3, 1e5])
def test_chebyshev_series_is_the_exponential_on_the_whole_interval(beta):
    c = chebyshev_coefficients(beta, 1e-12)
    y = np.linspace(-1.0, 1.0, 20001)
    err = np.abs(np.polynomial.chebyshev.chebval(y, c) - np.exp(0.5 * beta * (y - 1.0)))
    assert err.max() <= 3e-12                         # truncated at 1e-12, renormalised
    assert c.sum() == pytest.approx(1.0, abs=1e-15)   # exactly 1 at z = 0: mass kept
    assert c.size <= 6.0 * np.sqrt(beta) + 12         # about sqrt(beta ln 1e12) terms


@pytest.mark.parametrize("s", [2, 3, 5, 10, 51, 308])
def test_every_rkl2_stage_is_stable_up_to_its_bound_and_not_beyond(s):
    """|R_j(z)| <= 1 for every stage j on z in [-(s^2 + s - 2) / 2, 0] (the bound the stage
    count is chosen from); not much past it (by half the interval) the last stage
    exceeds 1."""
    z_min = -(s * s + s - 2) / 2.0
    r = rkl2_stability(s, np.linspace(z_min, 0.0, 40001))
    assert np.abs(r).max() <= 1.0 + 1e-10     # round-off of s stages, |mu_t z| up to ~2
    assert np.abs(rkl2_stability(s, np.linspace(1.5 * z_min, z_min, 2001))[-1]).max() > 1.0


def test_rkl2_does_not_damp_stiff_modes():
    """Why a stiff step needs the exponential: RKL2's last stage stays far from
    exp(z) ~ 0 over the stiff half of its interval (the 0.2..0.8 of the pool at 1e5)."""
    s = 308
    z = np.linspace(-(s * s + s - 2) / 2.0, -20.0, 20001)
    assert np.abs(rkl2_stability(s, z)[-1]).max() > 0.5


# ----------------------------------------------------------------- a line: the still pool

def _pool(du, scheme, dx=1.0):
    return Scene.model_validate({
        "name": "pool",
        "domain": {"x": [0.0, 50.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 50.0], "depth": 1.0}],
        "tracer": {"C": {"Du": du, "initial": [{"x": [0.0, 25.0], "value": 1.0}]}},
        "numerics": {"dx": dx, "diffusion": scheme},
        "output": {"times": [T], "grid_dx": 1.0},
    })


def _run_pool(du, scheme):
    """The half-and-half pool to t = T: (C of the fluid, exp(T L) C0, solute mass at 0
    and T, steps)."""
    scene = _pool(du, scheme)
    sim = Simulation(scene, progress=False)
    m = sim.model
    m.update()
    f = m.fluid()
    c0 = m.p.conc[0, :m.p.n][f].copy()
    ref = expm(T * operator_matrix(m, 0))[np.ix_(f, f)] @ c0
    mass0 = m.solute_mass()[0]
    steps = 0
    while sim.time < T - 1e-12:
        sim.advance(min(m.stable_dt(scene.numerics.cfl), T - sim.time))
        steps += 1
    return m.p.conc[0, :m.p.n][f].copy(), ref, mass0, m.solute_mass()[0], steps


@pytest.fixture(scope="module")
def pool():
    return {(du, s): _run_pool(du, s) for du in DUS for s in ("chebyshev", "rkl2")}


@pytest.mark.parametrize("du", DUS)
def test_chebyshev_pool_is_the_exponential(pool, du):
    c, ref, mass0, mass1, steps = pool[du, "chebyshev"]
    assert steps == 1                                 # one CFL step, 24 to 2.4e6 explicit ones
    assert np.abs(c - ref).max() <= 1e-10
    assert abs(mass1 - mass0) <= 1e-14 * mass0
    assert c.min() >= -1e-12 and c.max() <= 1.0 + 1e-12   # no new extrema
    if du >= 1e5:
        # only the slowest mode is left: its amplitude against the exact cosine series of
        # the pool (ptp 3.40e-9 at 1e5: e^(-lambda_1 T), lambda_1 T = 19.74); within 5 % in
        # the exponent's argument means lambda_1 within 0.25 %. (The operator before the
        # lattice moment was divided out diffused 2.2 % too fast: ptp 2.4e-9 where 3.4e-9 is
        # exact.)
        exact = np.ptp(closed_pool_step(np.arange(50) + 0.5, T, du, 50.0))
        if exact > 1e-14:
            assert abs(np.log(np.ptp(c) / exact)) <= 0.05, (np.ptp(c), exact)
        else:
            assert np.ptp(c) <= 1e-12


@pytest.mark.parametrize("du", [1e5, 1e7])
def test_rkl2_pool_is_stable_but_wrong_when_stiff(pool, du):
    """The issue's finding, kept as a fact about the scheme (docs: use "chebyshev")."""
    c, ref, mass0, mass1, _ = pool[du, "rkl2"]
    # each stage conserves the mass to round-off: about s n eps over s ~ 300 stages of the 50
    # particles at 1e7, 3e-12 (measured 1.0e-12 at 1e7 with the lattice-moment Du)
    assert abs(mass1 - mass0) <= 1e-11 * mass0 and c.min() >= 0.0 and c.max() <= 1.0
    assert np.abs(c - ref).max() > 0.1


@pytest.mark.parametrize("du, tol", [(1e2, 5e-3), (1e4, 2e-4), (1e5, 1e-10)])
def test_chebyshev_pool_equals_the_explicit_path(pool, du, tol):
    """Against the paper's explicit scheme (24, 2,400 and 24,000 steps): they differ by
    the explicit scheme's own first-order error (against exp(T L) C0: 3.0e-3 after 24
    steps from the step in C, 7.3e-5 after 2,400), and at 1e5 both are uniform to 2e-9."""
    c, ref, *_ = pool[du, "chebyshev"]
    ce, *_ = _run_pool(du, "explicit")
    assert np.abs(c - ce).max() <= tol


# ----------------------------------------------------------------- a plane of particles

def plane_model(du, scheme, n_side=14, dx=1.0, seed=5):
    """A jittered square of n_side^2 particles, uniform depth 1 m, C = 1 on its left half,
    with the parts of a Model that ``Diffusion`` reads (no walls, no open sections)."""
    rng = np.random.default_rng(seed)
    gx, gy = np.meshgrid((np.arange(n_side) + 0.5) * dx, (np.arange(n_side) + 0.5) * dx)
    pos = np.stack([gx.ravel(), gy.ravel()], axis=1) + rng.uniform(-0.2, 0.2, (n_side ** 2, 2)) * dx
    n = pos.shape[0]
    st = allocate_state(n, 2, 1)
    sc = allocate_scratch(n, 2, 1)
    st.x[:] = pos
    st.m[:] = RHO_W * dx * dx
    st.rho0[:] = RHO_W
    st.rho[:] = RHO_W
    st.h0[:] = 1.3 * dx
    st.h[:] = st.h0
    st.h_cap[:] = 25.0 * st.h0
    st.conc[0] = (pos[:, 0] < 0.5 * n_side * dx).astype(float)
    cw = 2.6 * dx
    lo = pos.min(axis=0) - 4.0 * dx
    shape = np.ceil((pos.max(axis=0) + 4.0 * dx - lo) / cw).astype(int) + 1
    cells = make_cells(lo, cw, shape, n)
    build_cells(st.x, n, cells)
    gather_sorted(n, cells.order, st.x, sc.xs)
    gather_sorted(n, cells.order, st.m, sc.ms)
    summation_density(n, n, st, sc, cells, 1e-12, 50, lattice_sum(1.3, 2))
    cell_max_h(n, st.h, cells)
    p = SimpleNamespace(n=n, ng=0, src=np.zeros(n, np.int64), state=st, conc=st.conc,
                        dcdt=sc.dcdt, m=st.m, kind=st.kind, h=st.h, capacity=n)
    return SimpleNamespace(p=p, cells=cells, h_max=float(st.h.max()), open=None,
                           rho_w=RHO_W, diffusion=Diffusion(scheme, [du], n))


def explicit_plane(model, t):
    """The explicit path at frozen positions: the leap-frog's two half kicks per step of
    0.125 h_min^2 / Du (``Diffusion.rates`` and ``kick``, as ``Model`` calls them)."""
    d = model.diffusion
    dt_max = 0.125 * float(model.p.h.min()) ** 2 / d.step_du()
    steps = int(np.ceil(t / dt_max))
    for _ in range(steps):
        for _half in range(2):
            d.rates(model)
            d.kick(model, t / steps)
    return steps


@pytest.mark.parametrize("du", DUS)
def test_chebyshev_plane_is_the_exponential_and_the_explicit_path(du):
    m = plane_model(du, "chebyshev")
    c0 = m.p.conc[0].copy()
    mass0 = float(m.p.m @ c0)
    ref = expm(T * operator_matrix(m, 0)) @ c0
    m.diffusion.after_step(m, T)
    c = m.p.conc[0]
    assert m.diffusion.max_beta > 1.0                 # stiff: beyond forward Euler's reach
    assert np.abs(c - ref).max() <= 1e-10
    assert abs(float(m.p.m @ c) - mass0) <= 1e-14 * mass0
    assert c.min() >= -1e-12 and c.max() <= 1.0 + 1e-12
    if du <= 1e4:                                     # 1e5: 28,000 steps, in the benchmark
        # the explicit path's first-order error after 29 steps: 1.3e-3 against exp(T L) C0;
        # after 2,800 (at 1e4 the square, 14 m across, is uniform by T) 1e-12
        e = plane_model(du, "explicit")
        assert explicit_plane(e, T) >= 29
        assert np.abs(c - e.p.conc[0]).max() <= (3e-3 if du < 1e4 else 1e-10)


def test_plane_rkl2_stage_count_covers_the_diffusion_number():
    """In a plane the Gershgorin bound asks for more stages than 0.125 h^2 / Du: the run
    takes the larger count, and stays bounded and conservative."""
    m = plane_model(1e4, "rkl2")
    c0 = m.p.conc[0].copy()
    m.diffusion.after_step(m, T)
    s = m.diffusion.max_stages
    assert s * s + s - 2 >= 2.0 * m.diffusion.max_beta
    c = m.p.conc[0]
    assert c.min() >= -1e-12 and c.max() <= 1.0 + 1e-12
    assert abs(float(m.p.m @ (c - c0))) <= 1e-13 * float(m.p.m @ c0)


# ----------------------------------------------------------------- open sections, runs

@pytest.mark.parametrize("scheme", ["chebyshev", "implicit"])
@pytest.mark.parametrize("du", [50.0, 2000.0])
def test_open_channel_against_ogata_banks_and_the_balance(du, scheme):
    """Paper case 2 (inflow of C = 1, outflow) with the Chebyshev scheme and the implicit
    one (backward Euler by CG, tests/test_implicit_diffusion.py), at its Du = 50 and at
    2000 (dt = 200 s against an explicit 4 s): the exact unit step within the 5 % L1 of
    the explicit test, C in [0, 1], and the solute balance across the open sections
    (buffers are fixed values; what the fluid gains or loses is ``diffusive_exchange``)
    closing to round-off."""
    scene = load_scene("scenarios/case2_unit_step.toml", "du50",
                       [f"tracer.C.Du={du}", f'numerics.diffusion="{scheme}"'])
    r = run_scene(scene, progress=False)
    x, c = r.particle_array("x")[:, -1], r.particle_array("C")[:, -1]
    ok = np.isfinite(x)
    ce = unit_step(x[ok], 9600.0, 0.5, du)
    assert np.abs(c[ok] - ce).sum() / np.abs(ce).sum() <= 0.05
    assert c[ok].min() >= -1e-12 and c[ok].max() <= 1.0 + 1e-12
    m0 = r.diagnostics["solute_mass"][0][0]
    assert abs(r.diagnostics["solute_balance_residual"][-1][0]) <= 1e-10 * m0

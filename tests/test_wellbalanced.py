"""The well-balanced bed term (``numerics.well_balanced = "surface"``, ``pipeline.sph.bed``)
against exact answers: its identity (pressure + bed = -g sum_j V_j (eta_j - eta_i) K_ij, a
difference of the free surface) and the lake at rest over a 1 m cliff in the bed (1D,
dx = dx_b = 0.1 m, surface 2 m, the cliff on a cell edge so the lattice's volume is the
exact 15 m^2), where the paper's point gradient is neither level nor still."""
import numpy as np
import pytest

from pipeline.scenario import Scene
from pipeline.simulation import Simulation
from pipeline.simulation.relaxation import surface_error

CLIFF = "where(x > 5.0, 1.0, 0.0)"


def _cliff(form, relax=0.0, bed=CLIFF, **num):
    return Scene.model_validate({
        "name": "cliff", "domain": {"x": [0.0, 10.0]}, "bed": {"elevation": bed},
        "water": [{"x": [0.0, 10.0], "surface": 2.0}],
        "numerics": {"dx": 0.1, "relax_time": relax, "well_balanced": form, **num},
        "output": {"times": [20.0], "grid_dx": 0.1}})


def _run(sim, t_end):
    """Step to ``t_end`` at the CFL step; (largest |u| seen, largest |u| at t_end)."""
    m = sim.model
    m.update()
    t, umax = 0.0, 0.0
    while t < t_end:
        dt = m.stable_dt(sim.cfl)
        sim.advance(dt)
        t += dt
        umax = max(umax, float(np.abs(m.p.v[: m.p.n]).max()))
    return umax, float(np.abs(m.p.v[: m.p.n]).max())


def _dw(r, h):
    """dW/dr of the 1D cubic spline, signed with r."""
    q = np.abs(r) / h
    t2 = np.maximum(2.0 - q, 0.0)
    t1 = np.maximum(1.0 - q, 0.0)
    return -0.5 * (t2 ** 2 - 4.0 * t1 ** 2) / h ** 2 * np.sign(r)


@pytest.mark.parametrize("form", ["surface", "corrected"])
def test_pressure_plus_bed_is_a_difference_of_the_surface(form):
    """On disordered particles (positions +-0.03 m, reference densities +-10 %, so h and
    beta vary) over the cliff, the model's acceleration without viscosity is
    -g sum_j V_j (eta_j - eta_i) K_ij, K_ij = (grad W(h_i) / beta_i + grad W(h_j) / beta_j) / (2 S),
    for the "surface" form (S the lattice sum the density is divided by), and that divided
    by the pair moment M_i = sum_j V_j K_ij (x_j - x_i) for the "corrected" one, computed
    here independently from the model's rho, h, beta and b (to 1e-9 relative: the sums'
    round-off), so a level surface is still whatever the particles' positions (and the
    corrected form is exact for a linear one)."""
    sim = Simulation(_cliff(form, artificial_viscosity=False), progress=False)
    m = sim.model
    p = m.p
    n = p.n
    rng = np.random.default_rng(1)
    p.x[:n] += rng.uniform(-0.03, 0.03, n)
    p.rho0[:n] *= rng.uniform(0.9, 1.1, n)
    m.update()
    x, rho, h, beta, b = (a[:n] for a in (p.x, p.rho, p.h, p.beta, p.b))
    g, rw = m.g, m.rho_w
    eta = rho / rw + b
    vol = p.m[:n] / rho
    for i in range(20, 80):                      # away from the walls' images
        r = x[i] - x
        j = (r != 0.0) & (np.abs(r) < 2.0 * np.maximum(h[i], h))
        k = 0.5 * (_dw(r[j], h[i]) / beta[i] + _dw(r[j], h[j]) / beta[j]) / m.lattice_sum
        a = -g * np.sum(vol[j] * (eta[j] - eta[i]) * k)
        if form == "corrected":
            a /= np.sum(vol[j] * k * (x[j] - x[i]))
        assert p.acc[i] == pytest.approx(a, rel=1e-9, abs=1e-9 * g)


def test_lake_over_a_cliff_from_a_plain_start():
    """No relaxation: the summation smooths the masses' step, so the first surface is
    2.2e-2 m off level (the waves this sends out are the whole transient). After 20 s,
    max |u| = 3.9e-4 m/s (measured; the paper's point gradient: 7.4e-3 m/s, its own
    equilibrium being 0.06 m off level), below the project's 1e-3 m/s bound for a lake at
    rest (README), and the surface is level to 6.2e-4 m (the point form: 5.1e-2)."""
    sim = Simulation(_cliff("surface"), progress=False)
    _, u_end = _run(sim, 20.0)
    assert u_end < 1e-3
    assert surface_error(sim.model) < 1e-3


@pytest.fixture(scope="module")
def relaxed():
    sim = Simulation(_cliff("surface", relax=20.0), progress=False)
    sim.relax(20.0)
    sim.model.update()
    return sim


def test_relaxed_lake_over_a_cliff_keeps_the_declared_surface(relaxed):
    """Relaxed 20 s: d + b within 1e-3 m of the declared 2 m at every particle (measured
    5.6e-4 m, d + b in 1.9994-2.0000 m: what is left is the bottom cells' sub-sampling of the
    step, 0.0025 m^2 of bed over the 10 m channel, and the relaxation's residual). The point
    form: 1.9396-2.0368 m (``tests/test_relaxation.py``)."""
    assert surface_error(relaxed.model) <= 1e-3


def test_relaxed_lake_over_a_cliff_keeps_the_volume_and_stays_still(relaxed):
    """Fixed masses: the volume is the lattice's exact 15 m^2 to round-off. The kinetic
    damping leaves max |a| = 3.2e-4 m/s^2 after 20 s (measured; 2.1e-4 after 40 s: the
    surface form's equilibrium is approached slowly); 20 s of free run then reaches
    1.6e-5 m/s, 1/60 of the 1e-3 m/s bound for a lake at rest (README)."""
    assert relaxed.model.water_volume() == pytest.approx(15.0, rel=1e-13)
    umax, _ = _run(relaxed, 20.0)
    assert umax < 1e-4


def test_flat_bed_in_a_bed_scene_is_the_declared_surface():
    """Where the bed is flat over a neighbourhood the surface form is the pressure's sum of
    depth differences; on the regular lattice the flat lake stays at rest to round-off (a
    bed that varies only far away: a step at x = 9.5 m beyond the water's edge at 9 m)."""
    bed = "where(x > 9.5, 3.0, 0.0)"
    scene = Scene.model_validate({
        "name": "flat", "domain": {"x": [0.0, 10.0]}, "bed": {"elevation": bed},
        "water": [{"x": [0.0, 9.0], "surface": 2.0}, {"x": [9.0, 10.0], "depth": 0.0}],
        "numerics": {"dx": 0.1, "well_balanced": "surface"},
        "output": {"times": [1.0], "grid_dx": 0.1}})
    sim = Simulation(scene, progress=False)
    assert sim.model.use_bed
    x0 = sim.model.p.x[: sim.model.p.n].copy()
    interior = x0 < 4.0          # the wave from the water's edge at 9 m: 5 m in 0.3 s
    _run(sim, 0.3)
    np.testing.assert_allclose(sim.model.p.x[: sim.model.p.n][interior], x0[interior],
                               rtol=0, atol=1e-12)


# ---- the corrected form (numerics.well_balanced = "corrected") ------------------------
def _slope_acceleration(form, dim):
    """a_x / (g S) and a_y / (g S) at t = 0 of uniform water 1 m deep on the extremes
    matrix's uniform slope S = 1e-3 (1000 m at dx = 5 m; in 2D a 20 m channel), at the
    particles more than 50 m from the end walls (exact: 1 and 0, no pressure gradient)."""
    from pipeline.compare import extreme_scenes as X
    from pipeline.compare import extreme_scenes_2d as X2

    d = X._slope(0.0, 1.0) if dim == 1 else X2._slope2(0.0, 1.0)
    d["numerics"] = {**d["numerics"], "well_balanced": form}
    m = Simulation(Scene.model_validate(d), progress=False).model
    m.update()
    n = m.p.n
    x = m.p.x[:n] if dim == 1 else m.p.x[:n, 0]
    inner = (x > 50.0) & (x < 950.0)
    acc = m.p.acc[:n].reshape(n, -1)[inner] / (m.g * X.SLOPE)
    return acc[:, 0], (acc[:, 1] if dim == 2 else np.zeros(1))


@pytest.mark.parametrize("dim", [1, 2])
def test_corrected_form_gives_the_exact_slope_force(dim):
    """Uniform water on a uniform slope: the corrected form gives a = g S to round-off at
    every particle away from the end walls, and so does the surface form since its pair
    sum is divided by the lattice sum S as the density is (before, 1.003466 = S in 1D and
    0.999757 on the 2D lattice, which made it fail the matrix's slope rows, bound 1e-3 on
    u(t)); the point form 1.000029 in 1D, the pressure's residual on the lattice."""
    for form in ("corrected", "surface"):
        ax, ay = _slope_acceleration(form, dim)
        np.testing.assert_allclose(ax, 1.0, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ay, 0.0, rtol=0, atol=1e-9)


def test_corrected_lake_over_a_cliff_from_a_plain_start():
    """As ``test_lake_over_a_cliff_from_a_plain_start`` with the corrected form: below the
    1e-3 m/s bound at 20 s and level to 1e-3 m (measured surface 6.0e-4 m off)."""
    sim = Simulation(_cliff("corrected"), progress=False)
    _, u_end = _run(sim, 20.0)
    assert u_end < 1e-3
    assert surface_error(sim.model) < 1e-3


def test_corrected_relaxed_lake_over_a_cliff_is_level_and_still():
    """Relaxed 20 s with the corrected form: d + b within 1e-3 m of the declared 2 m
    (measured 5.6e-4 m, 1.9994-2.0000 m), the exact 15 m^2 of water, and 20 s of free run
    below 1e-4 m/s (measured 1.5e-5)."""
    sim = Simulation(_cliff("corrected", relax=20.0), progress=False)
    sim.relax(20.0)
    sim.model.update()
    assert surface_error(sim.model) <= 1e-3
    assert sim.model.water_volume() == pytest.approx(15.0, rel=1e-13)
    umax, _ = _run(sim, 20.0)
    assert umax < 1e-4

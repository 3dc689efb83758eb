"""The 2D lake at rest over the cone of case 6 (surface 1.2 m, 0.2 m over the apex): the
exact answer is that nothing moves and the surface stays flat.

The apex mode that grew after 12 s at dx = 0.1 m (6e-3 m/s at 20 s from the relaxed
start) was a static instability of the square lattice: the four particles next to the
apex started with h = h0 sqrt(rho_w d0 / rho) = 1.13 dx (their summation density is the
depth smoothed over h, 13 % above d0 at the depth minimum), and below about 1.18 dx the
lattice has modes with no restoring force (still water over a flat bed at h = 1.16 dx:
eigenvalue +15 s^-2 of the four particles around a point, -6 at 1.2 dx). The relaxation
now runs with rho0 = rho, so the relaxed particles start at h = h0 = 1.2 dx.
"""
import numpy as np
import pytest

from pipeline.runner import run_scene
from pipeline.scenario import Scene, load_scene
from pipeline.simulation import Simulation

SURFACE = 1.2
RHO_W = 1000.0


def _cone_bed(c):
    return lambda xx, yy: np.maximum(1.0 - np.hypot(xx - c[0], yy - c[1]), 0.0)


def _flat_within(eta, x, y, sml, bed):
    """|eta - 1.2| <= 5e-3, or the kernel's smoothing of the bed where that is larger."""
    offset = np.abs(_kernel_bed_offset(x, y, sml, bed))
    return np.all(np.abs(eta - SURFACE) <= np.maximum(5e-3, offset))


def _kernel_bed_offset(x, y, h, bed, nq=41):
    """(W_h * b)(x_i) - b(x_i): how far the kernel average of the exact bed over a
    particle's support (2D cubic spline at its h) lies from the bed at the particle. SPH
    sees depth and bed at the kernel's scale, so a still surface over a kink of the bed
    reads off by about this much (0 where the bed is linear across the support)."""
    u = np.linspace(-2.0, 2.0, nq)
    qx, qy = np.meshgrid(u, u)
    q = np.hypot(qx, qy)
    w = np.where(q < 1, 2 / 3 - q**2 + q**3 / 2, np.where(q < 2, (2 - q) ** 3 / 6, 0.0))
    w /= w.sum()
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = (w * bed(x[i] + h[i] * qx, y[i] + h[i] * qy)).sum() - bed(x[i], y[i])
    return out


def _cone(length=3.0, relax=2.0):
    """The cone of case 6 (base radius 1 m, height 1 m) in the middle of a closed square
    box of side ``length``, still water to 1.2 m, dx = 0.1 m."""
    c = 0.5 * length
    return Scene.model_validate({
        "name": "cone", "domain": {"x": [0.0, length], "y": [0.0, length]},
        "bed": {"elevation": f"maximum(1.0 - sqrt((x - {c})**2 + (y - {c})**2), 0.0)"},
        "water": [{"x": [0.0, length], "surface": SURFACE}],
        "numerics": {"dx": 0.1, "relax_time": relax},
        "output": {"times": [20.0], "grid_dx": 0.1}})


@pytest.fixture(scope="module")
def relaxed():
    sim = Simulation(_cone(), progress=False)
    sim.relax(sim.scene.numerics.relax_time)
    sim.model.update()
    return sim


def _apex_jacobian(m, k=4, eps=1e-4):
    """d(acc)/d(x) of the k particles nearest the apex, the others held (central
    differences, density solved to 1e-13 so that the differences are not Newton noise)."""
    p = m.p
    n = p.n
    tol = m.newton_tol
    m.newton_tol = 1e-13
    sel = np.argsort(np.hypot(p.x[:n, 0] - 1.5, p.x[:n, 1] - 1.5))[:k]
    jac = np.zeros((2 * k, 2 * k))
    try:
        for a, i in enumerate(sel):
            for c in range(2):
                x0 = p.x[i, c]
                p.x[i, c] = x0 + eps
                m.update()
                ap = p.acc[sel].copy()
                p.x[i, c] = x0 - eps
                m.update()
                am = p.acc[sel].copy()
                p.x[i, c] = x0
                jac[:, 2 * a + c] = ((ap - am) / (2.0 * eps)).ravel()
    finally:
        m.newton_tol = tol
        m.update()
    return jac


def test_relaxed_particles_start_at_the_reference_smoothing_length(relaxed):
    """After the relaxation every fluid particle has h = h0 = 1.2 dx (to 1e-3), the apex
    ones included (1.13 dx when rho0 came from the declared depth)."""
    p = relaxed.model.p
    n = p.n
    np.testing.assert_allclose(p.h[:n] / p.h0[:n], 1.0, atol=1e-3)


def test_relaxed_apex_is_a_stable_equilibrium(relaxed):
    """The four particles around the apex sit in a potential well: every eigenvalue of
    their force Jacobian is negative (measured about -10 s^-2 at the largest; it was +8 to +10,
    growth 3 /s without damping, before the relaxation ran at h0)."""
    lam = np.linalg.eigvals(_apex_jacobian(relaxed.model))
    assert np.abs(lam.imag).max() < 1e-3 * np.abs(lam.real).max()   # a conservative force
    assert lam.real.max() < -1.0


def test_relaxed_cone_stays_still_to_20_s():
    """3 m box, relaxed 4 s, then 20 s: max |v| below 5e-5 m/s at every step (measured
    1.8e-5 in the first second, the relaxation's leftover, decaying after; the apex mode
    reached 1.7e-3 m/s at 15 s and 4.5e-3 at 20 s before), the surface within 1e-4 m of
    where it started and within 5e-3 m of 1.2 m, or the kernel's smoothing of the bed where
    that is larger (the apex: 5.9e-3 against an offset of 2.5e-2)."""
    sim = Simulation(_cone(relax=4.0), progress=False)
    m = sim.model
    sim.relax(sim.scene.numerics.relax_time)
    m.update()
    n = m.p.n
    eta0 = m.p.rho[:n] / m.rho_w + m.p.b[:n]
    vmax = 0.0
    while sim.time < 20.0:
        sim.advance(m.stable_dt(sim.cfl))
        vmax = max(vmax, float(np.hypot(m.p.v[:n, 0], m.p.v[:n, 1]).max()))
    assert vmax < 5e-5
    eta = m.p.rho[:n] / m.rho_w + m.p.b[:n]
    assert np.abs(eta - eta0).max() < 1e-4
    assert _flat_within(eta, m.p.x[:n, 0], m.p.x[:n, 1], m.p.h[:n], _cone_bed((1.5, 1.5)))


def test_scene_relaxed_stays_still_to_20_s():
    """The scene itself (25 m x 5 m, dx = 0.1 m, relaxed 2 s): max |v| below 1e-4 m/s at
    5, 10, 15 and 20 s (measured 3.0e-5, 2.1e-5, 2.2e-5, 1.7e-5; 6.3e-3 at 20 s before);
    the surface moves < 1e-4 m and is flat to 5e-3 m, or to the kernel's smoothing of the
    bed where that is larger: SPH sees depth and bed at the kernel's scale, and over the
    apex, where the cone's slope turns, the kernel average of the bed lies 2.5e-2 to
    3.5e-2 m below the bed (the surface there reads 5.9e-3 off; elsewhere at most 4.2e-3,
    at the base circle)."""
    scene = load_scene("scenarios/lake_at_rest_2d.toml", "mound_relaxed",
                       ["output.times=[5.0, 10.0, 15.0, 20.0]"])
    r = run_scene(scene, progress=False)
    speed = np.hypot(r.particle_array("u"), r.particle_array("v"))
    assert np.nanmax(speed) < 1e-4
    eta = r.particle_array("eta")
    assert np.nanmax(np.abs(eta[:, -1] - eta[:, 0])) < 1e-4
    x, y, sml = (r.particle_array(k)[:, -1] for k in ("x", "y", "sml"))
    assert _flat_within(eta[:, -1], x, y, sml, _cone_bed((12.0, 2.5)))


def test_plain_start_has_h0_over_the_level_lake_and_the_declared_rho0_at_fronts():
    """``initial.interior_reference_density``: over still water with a level surface and a
    full kernel support, rho0 is the lattice sum at h0, so the first solve returns h = h0
    (to 1e-6); at a dam (a step in the surface) and next to walls rho0 stays rho_w d0."""
    from pipeline.simulation.model import build_model

    m = build_model(_cone(relax=0.0))
    m.update()
    p = m.p
    n = p.n
    sel = p.rho0[:n] != RHO_W * (SURFACE - np.maximum(
        1.0 - np.hypot(p.x[:n, 0] - 1.5, p.x[:n, 1] - 1.5), 0.0))
    assert m.rho0_from_lattice > 0.7 * n          # 676 of 900: all but two rows along the walls
    np.testing.assert_allclose(p.h[:n][sel] / p.h0[:n][sel], 1.0, atol=1e-6)
    dam = build_model(Scene.model_validate({
        "name": "dam", "domain": {"x": [0.0, 3.0], "y": [0.0, 1.0]},
        "water": [{"x": [0.0, 1.5], "depth": 1.0}, {"x": [1.5, 3.0], "depth": 0.5}],
        "numerics": {"dx": 0.1}, "output": {"times": [0.1]}}))
    q = dam.p
    keep = q.rho0[:q.n] == RHO_W * np.where(q.x[:q.n, 0] < 1.5, 1.0, 0.5)
    near_dam = np.abs(q.x[:q.n, 0] - 1.5) < 2.0 * 1.2 * 0.1
    assert keep[near_dam].all()
    # a level lake on a flat bed: the lattice sum is rho_w d0 itself (to round-off)
    np.testing.assert_allclose(q.rho0[:q.n], RHO_W * np.where(q.x[:q.n, 0] < 1.5, 1.0, 0.5),
                               rtol=1e-12)


def test_plain_start_over_the_cone_stays_below_1e_3_to_20_s():
    """The scene's plain start (no relaxation), dx = 0.1 m: max |v| below 1e-3 m/s at 5,
    10, 15 and 20 s (issue 8; measured 7.2e-4, 5.5e-4, 2.5e-4, 1.8e-4; 4.1e-3 at 20 s when
    the apex particles started at h = 1.13 dx)."""
    scene = load_scene("scenarios/lake_at_rest_2d.toml", "mound",
                       ["output.times=[5.0, 10.0, 15.0, 20.0]"])
    r = run_scene(scene, progress=False)
    speed = np.hypot(r.particle_array("u"), r.particle_array("v"))
    assert np.nanmax(speed) < 1e-3

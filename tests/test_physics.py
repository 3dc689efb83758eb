"""Single-term checks against exact answers: lake at rest, bed gradient, friction, diffusion,
and a run that goes unstable."""
import json

import numpy as np
import pytest

import pipeline.simulation.model as model_mod
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene
from pipeline.scenario.model import Scene
from pipeline.runner import run_scene
from pipeline.simulation import Simulation, SimulationError
from pipeline.sph.line.bottom import BedLine, bed_at_particles
from pipeline.sph.state import allocate_state


def _scene(**over):
    base = {
        "name": "t",
        "domain": {"x": [0.0, 1000.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 1000.0], "depth": 1.0}],
        "numerics": {"dx": 2.0},
        "output": {"times": [10.0], "grid_dx": 1.0},
    }
    for k, v in over.items():
        base[k] = v
    return Scene.model_validate(base)


def test_lake_at_rest_over_bump_100_crossings():
    """max |u| < 1e-3 m/s over the whole run of 100 gravity-wave crossings (1 m depth)."""
    scene = load_scene("scenarios/lake_at_rest.toml", "bump")
    sim = Simulation(scene, progress=False)
    sim.relax(scene.numerics.relax_time)
    m = sim.model
    m.update()
    n = m.p.n
    t_end = 100 * 10.0 / np.sqrt(9.81)
    umax = 0.0
    while sim.time < t_end:
        sim.advance(m.stable_dt(scene.numerics.cfl))
        umax = max(umax, float(np.abs(m.p.v[:n]).max()))
    assert umax < 1e-3
    eta = m.p.rho[:n] / 1000.0 + m.p.b[:n]
    assert eta.max() - eta.min() < 5e-3   # surface flat to a few mm (O(h^2) of the bump)


def _plain_start_umax(*over):
    scene = load_scene("scenarios/lake_at_rest.toml", "bump", ["relax_time=0.0", *over])
    sim = Simulation(scene, progress=False)
    m = sim.model
    m.update()
    umax = 0.0
    while sim.time < 10.0:
        sim.advance(m.stable_dt(scene.numerics.cfl))
        umax = max(umax, float(np.abs(m.p.v[: m.p.n]).max()))
    return umax


def test_lake_at_rest_without_relaxation_is_the_weak_point():
    """With the paper's point bed gradient and without the relaxation the transient of the
    plain equations exceeds 1e-3 m/s: this documents why the shipped scene relaxes first
    (see README). The default, well-balanced bed term (``sph.bed``, "corrected") stays
    below it over 10 s from the plain start (measured 5.9e-4 m/s)."""
    assert _plain_start_umax("well_balanced=point") > 1e-3
    assert _plain_start_umax() < 1e-3


def _bed(x, dxb=0.5, hb=0.65):
    xb = -3.0 + np.arange(60) * dxb
    b_bp = 0.1 + 0.03 * xb
    n_bp = np.full_like(xb, 0.02)
    return _bed_sums(x, BedLine(xb[0], dxb, hb, b_bp, n_bp, np.zeros(xb.size, np.bool_)))


def _bed_sums(x, bed):
    """(b, db/dx, n) at positions x from the bottom particles ``bed``."""
    p = allocate_state(x.size, 1, 0)
    p.x[:] = x
    bed_at_particles(x.size, p, bed)
    return p.b, p.grad_b, p.nman


def test_corrected_bed_gradient_exact_for_linear_bed():
    """L_i makes the gradient of a linear bed exact where the bottom neighbourhood is
    symmetric (particle on a bottom particle or midway between two)."""
    x = np.arange(2.0, 20.0, 0.25)
    b, dbdx, nman = _bed(x)
    np.testing.assert_allclose(dbdx, 0.03, rtol=1e-12)
    np.testing.assert_allclose(b, 0.1 + 0.03 * x, rtol=1e-12)
    np.testing.assert_allclose(nman, 0.02, rtol=1e-12)


def test_flat_stretches_skip_the_sums_with_the_same_values():
    from pipeline.sph.line.bottom import flat_bottom

    dxb, hb = 0.5, 0.65
    xb = -3.0 + np.arange(80) * dxb
    b_bp = np.where(np.abs(xb - 15.0) < 3.0, 0.2 - 0.02 * (xb - 15.0) ** 2, 0.0)
    n_bp = np.full_like(xb, 0.03)
    x = np.linspace(0.0, 35.0, 301)
    out = []
    for flat in (np.zeros(xb.size, np.bool_), flat_bottom(b_bp, n_bp, dxb, hb)):
        out.append(_bed_sums(x, BedLine(xb[0], dxb, hb, b_bp, n_bp, flat)))
    assert flat_bottom(b_bp, n_bp, dxb, hb).sum() > 40
    for full, fast in zip(*out):
        np.testing.assert_allclose(fast, full, atol=1e-15)


def test_bed_at_arbitrary_positions():
    """Elsewhere the Shepard value of b_i enters the gradient: measured 7.5e-5 relative for
    h_b = 1.3 dx_b; b_i itself is made exact for linear beds by the mean-position correction."""
    x = np.linspace(1.0, 20.0, 37) + 0.0123
    b, dbdx, _ = _bed(x)
    np.testing.assert_allclose(dbdx, 0.03, rtol=2e-4)
    np.testing.assert_allclose(b, 0.1 + 0.03 * x, atol=1e-7)


def test_manning_friction_decay_of_uniform_flow():
    """Uniform flow decelerated by friction: v(t) = v0 / (1 + g n^2 v0 t / d^(4/3)).
    The middle of a long channel is reached by no wave from the walls before t = 50 s."""
    n, v0, d = 0.03, 1.0, 1.0
    scene = _scene(water=[{"x": [0.0, 1000.0], "depth": d, "velocity": v0}],
                   bed={"elevation": 0.0, "manning_n": n}, output={"times": [50.0], "grid_dx": 5.0})
    r = run_scene(scene, progress=False)
    x = r.particle_array("x")[:, -1]
    u = r.particle_array("u")[:, -1]
    mid = (x > 400) & (x < 600)
    exact = v0 / (1 + 9.81 * n * n * v0 * 50.0 / d ** (4 / 3))
    # semi-implicit friction: first-order in dt, dt * g n^2 v / d^(4/3) ~ 1e-3 per step
    np.testing.assert_allclose(u[mid], exact, rtol=2e-3)


def test_friction_cannot_reverse_thin_water():
    scene = _scene(water=[{"x": [0.0, 1000.0], "depth": 1e-3, "velocity": 0.5}],
                   bed={"elevation": 0.0, "manning_n": 0.1}, output={"times": [5.0], "grid_dx": 5.0})
    r = run_scene(scene, progress=False)
    x = r.particle_array("x")[:, -1]
    u = r.particle_array("u")[:, -1]
    mid = (x > 100) & (x < 900)
    assert np.all(u[mid] >= 0.0) and np.all(u[mid] <= 0.5)


@pytest.mark.parametrize("scheme", ["explicit", "rkl2"])
def test_diffusion_of_gaussian_in_still_water(scheme):
    """sigma^2 = sigma0^2 + 2 Du t at uniform depth; solute mass kept to round-off.
    The SPH Laplacian is within 1.8 % of Du C'' at sigma = 20 dx (MODEL.md 9); after the
    spread the L1 error of C itself is well under 1 %."""
    s0, du, t = 20.0, 1.0, 100.0
    scene = _scene(tracer={"C": {"Du": du, "initial": [{"x": [0.0, 1000.0],
                                                         "value": f"exp(-(x-500)**2/{2*s0*s0})"}]}},
                   numerics={"dx": 1.0, "diffusion": scheme}, output={"times": [t], "grid_dx": 5.0})
    r = run_scene(scene, progress=False)
    x = r.particle_array("x")[:, -1]
    c = r.particle_array("C")[:, -1]
    s = np.sqrt(s0 * s0 + 2 * du * t)
    ce = s0 / s * np.exp(-(x - 500) ** 2 / (2 * s * s))
    l1 = np.abs(c - ce).sum() / ce.sum()
    assert l1 < 0.01
    m = np.array(r.diagnostics["solute_mass"])[:, 0]
    assert abs(m[-1] - m[0]) / m[0] < 1e-12
    assert c.min() >= 0.0


def test_unstable_run_stops_with_clear_message_and_keeps_partial_files(tmp_path, monkeypatch):
    scene = load_scene("scenarios/case5_dambreak.toml", "dry_bed",
                       ["numerics.dx=1.0", "output.times=[0.5, 2.0]"])
    real_drift = model_mod.drift
    state = {"calls": 0}

    def drift_then_nan(n, x, v, dt, rho, drho):
        real_drift(n, x, v, dt, rho, drho)
        state["calls"] += 1
        if state["calls"] == 12:
            v[3] = np.nan

    monkeypatch.setattr(model_mod, "drift", drift_then_nan)
    with pytest.raises(SimulationError) as err:
        run_to_files(scene, tmp_path)
    msg = str(err.value)
    assert "step 12" in msg and "particle 3" in msg and "non-finite" in msg and "t = " in msg
    d = tmp_path / scene.key()
    summary = json.loads((d / "run.json").read_text())
    assert summary["status"] == "failed" and "particle 3" in summary["error"]
    assert (d / "grid.partial.nc").exists() and not (d / "grid.nc").exists()


def test_a_tracer_narrower_than_the_spacing_is_not_lost_silently():
    """C = 1 on [24.9, 25.1] m at dx = 0.5 m falls between particle centres: the run says
    the particles carry 0 % of the declared solute (in run.json and on stderr); a region
    whose edges lie on particle-cell edges carries all of it and says nothing."""
    def spec(x):
        return {"name": "narrow", "domain": {"x": [0.0, 50.0]},
                "water": [{"x": [0.0, 50.0], "depth": 1.0}],
                "tracer": {"C": {"initial": [{"x": x, "value": 1.0}]}},
                "numerics": {"dx": 0.5}, "output": {"times": [0.5]}}

    r = run_scene(Scene.model_validate(spec([24.9, 25.1])), progress=False)
    (w,) = r.diagnostics["initial_warnings"]
    assert "tracer C" in w and "carry 0 %" in w
    r = run_scene(Scene.model_validate(spec([20.0, 30.0])), progress=False)
    assert "initial_warnings" not in r.diagnostics

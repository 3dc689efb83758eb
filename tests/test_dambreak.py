"""The solver against the exact dam-break solutions (paper case 5; issue 2 'must show')."""
import numpy as np
import pytest

from pipeline.exact import ritter, ritter_front, stoker, stoker_contact, stoker_state
from pipeline.scenario import load_scene
from pipeline.output.grid import interpolate_1d
from pipeline.output.memory import scene_grid
from pipeline.runner import run_scene
from pipeline.simulation import Simulation

CASE5 = "scenarios/case5_dambreak.toml"


def _dry_bed(dx):
    return run_scene(load_scene(CASE5, "dry_bed", [f"numerics.dx={dx}"]), progress=False)


def _ritter_l1(result):
    """sum|h - h_exact| / sum h_exact over the exact wetted region (dry grid points: h = 0)."""
    xg = result.grid_x
    h = np.nan_to_num(result.grid_array("h")[-1])
    he, _ = ritter(xg, result.times[-1], h0=1.0, x0=20.0)
    wet = he > 0
    return np.abs(h[wet] - he[wet]).sum() / he[wet].sum()


@pytest.fixture(scope="module")
def dry_runs():
    return {dx: _dry_bed(dx) for dx in (0.5, 0.25, 0.125)}


def test_ritter_depth_error_and_order(dry_runs):
    err = {dx: _ritter_l1(r) for dx, r in dry_runs.items()}
    assert err[0.5] <= 0.05
    assert err[0.25] <= 0.03
    assert err[0.125] < err[0.25]
    dxs = np.array(sorted(err))
    order = np.polyfit(np.log(dxs), np.log([err[d] for d in dxs]), 1)[0]
    assert order >= 0.6, (err, order)


def test_ritter_tracer_kept_exactly_and_front_lags_less_than_particle_spacing_scale(dry_runs):
    for dx, r in dry_runs.items():
        c = r.particle_array("C")
        assert np.all(c == 1.0), f"dx={dx}: a particle changed its concentration"
        # The last particle carries the tip's mass; its position is the tip's centre of mass,
        # which lies behind the exact front (x0 + 2 c0 t) but must approach it.
        x_last = r.particle_array("x")[:, -1].max()
        assert x_last < ritter_front(2.0, 1.0, 20.0)
    lags = [ritter_front(2.0, 1.0, 20.0) - r.particle_array("x")[:, -1].max() for r in dry_runs.values()]
    assert lags[0] > lags[1] > lags[2]


def test_ritter_mass_conserved():
    """Particle masses are constant; the grid's "summation" depth integrates to the water
    volume (walls mirror it). The default "blend" depth trades that for accuracy: it is
    Shepard-normalised where the kernel support is full, which does not conserve the
    integral where h varies (-0.7 % in the fan at dx = 0.5 m)."""
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=0.5"])
    sim = Simulation(scene, progress=False)
    r = sim.run()
    assert r.diagnostics["water_volume"][-1] == pytest.approx(20.0, rel=1e-12)
    p = sim.model.p
    na = p.n + p.ng
    xg = scene_grid(scene)
    g = interpolate_1d(xg, p.x[:na], p.m[:na], p.rho[:na], p.h[:na], 1000.0,
                       {"u": p.v[:na]}, {"h": "summation"})
    assert np.trapezoid(np.nan_to_num(g["h"]), xg) == pytest.approx(20.0, rel=1e-6)


@pytest.fixture(scope="module")
def wet_run():
    scene = load_scene(CASE5, "wet_bed", ["output.times=[50.0]"])
    return scene, run_scene(scene, progress=False)


def test_stoker_depth_middle_state_shock(wet_run):
    scene, r = wet_run
    t = 50.0
    st = stoker_state(1.0, 0.2)
    xg = r.grid_x
    h = r.grid_array("h")[-1]
    he, _ = stoker(xg, t, 1.0, 0.2, x0=1000.0)
    x_head = 1000.0 + st["head_speed"] * t
    x_shock = 1000.0 + st["shock_speed"] * t
    reach = (xg >= x_head - 20.0) & (xg <= x_shock + 20.0)
    l1 = np.abs(h[reach] - he[reach]).sum() / he[reach].sum()
    assert l1 <= 0.01
    xp = r.particle_array("x")[:, -1]
    hp = r.particle_array("h")[:, -1]
    middle = (xp > 1000.0 + st["tail_speed"] * t + 10.0) & (xp < x_shock - 10.0)
    assert np.median(hp[middle]) == pytest.approx(st["h_m"], rel=0.01)
    beyond_tail = xg > 1000.0 + st["tail_speed"] * t
    x_sim = xg[beyond_tail][np.argmax(h[beyond_tail] < 0.5 * (st["h_m"] + 0.2))]
    assert abs(x_sim - x_shock) <= 3 * scene.numerics.dx


def test_stoker_tracer_contact(wet_run):
    scene, r = wet_run
    xp = r.particle_array("x")[:, -1]
    c = r.particle_array("C")[:, -1]
    order = np.argsort(xp)
    x_contact = xp[order][np.argmax(c[order] < 0.6)]
    assert abs(x_contact - stoker_contact(50.0, 1.0, 0.2, x0=1000.0)) <= 2 * scene.numerics.dx
    assert c.min() >= 0.5 and c.max() <= 0.7
    assert set(np.unique(c)) == {0.5, 0.7}  # Du = 0: carried unchanged


def _du100(t_end, scheme):
    scene = load_scene(CASE5, "wet_bed_du100",
                       [f"output.times=[{t_end}]", f'numerics.diffusion="{scheme}"'])
    return run_scene(scene, progress=False)


def _mass_conserved_no_new_extrema(r):
    m = np.array(r.diagnostics["solute_mass"])[:, 0]
    assert abs(m[-1] - m[0]) / m[0] <= 1e-10
    c = r.particle_array("C")[:, -1]
    assert c.min() >= 0.5 - 1e-12 and c.max() <= 0.7 + 1e-12   # diffusion: no new extrema


def test_du100_solute_mass_conserved_explicit_short():
    _mass_conserved_no_new_extrema(_du100(2.0, "explicit"))


def test_du100_solute_mass_conserved_rkl2_to_50s():
    _mass_conserved_no_new_extrema(_du100(50.0, "rkl2"))


@pytest.mark.slow
def test_du100_explicit_to_50s_and_rkl2_agree():
    """The paper's explicit scheme over the whole run (about 20 min on this machine)."""
    ex = _du100(50.0, "explicit")
    _mass_conserved_no_new_extrema(ex)
    rk = _du100(50.0, "rkl2")
    x_e, c_e = ex.particle_array("x")[:, -1], ex.particle_array("C")[:, -1]
    x_r, c_r = rk.particle_array("x")[:, -1], rk.particle_array("C")[:, -1]
    assert np.abs(np.interp(x_e, x_r, c_r) - c_e).max() < 1e-3

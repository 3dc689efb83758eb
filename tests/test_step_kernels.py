"""The step's cheap kernels against their plain definitions: the time step (two vectorised
passes, the least taken on bit patterns) is the least of eq. 34's limits, exactly; the
branch-free health pass flags exactly the states the searches name; images made only
where a particle needs one (``sph.ghosts.wall_reach``) give the accelerations that the
images of every particle within twice the largest h give, to round-off."""
import math

import numpy as np
import pytest

from pipeline.scenario import Scene
from pipeline.simulation import Simulation
from pipeline.simulation.checks import first_bad_particle, first_too_fast, healthy
from pipeline.sph.integrate import stable_dt

G, RHO_W = 9.81, 1000.0


def _state(rng, n, d):
    kind = rng.choice(np.array([0, 0, 0, 1, -1], np.int8), n)
    h = rng.uniform(0.05, 0.5, n)
    rho = rng.uniform(1.0, 2000.0, n)
    v = rng.normal(0.0, 2.0, n if d == 1 else (n, 2))
    return kind, h, rho, v


def _eq34(kind, h, rho, v, cfl, du):
    speed = np.abs(v) if v.ndim == 1 else np.hypot(v[:, 0], v[:, 1])
    d = cfl * h / (np.sqrt(G * rho / RHO_W) + speed)
    if du > 0.0:
        d = np.minimum(d, 0.125 * h * h / du)
    d = d[kind >= 0]
    return float(d.min()) if d.size else 1e300


@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("du", [0.0, 1e-3, 50.0])
def test_stable_dt_is_the_least_limit_exactly(d, du):
    rng = np.random.default_rng(7)
    for n in (1, 5, 1000, 8001):
        kind, h, rho, v = _state(rng, n, d)
        got = stable_dt(n, kind, h, rho, v, G, RHO_W, 0.25, du, np.empty(n))
        assert got == _eq34(kind, h, rho, v, 0.25, du)


def test_stable_dt_reports_nan_and_no_particles():
    rng = np.random.default_rng(3)
    kind, h, rho, v = _state(rng, 100, 1)
    kind[:] = 0
    rho[17] = np.nan
    assert math.isnan(stable_dt(100, kind, h, rho, v, G, RHO_W, 0.25, 0.0, np.empty(100)))
    rho[17] = -1.0                              # sqrt of a negative depth: a NaN too
    assert math.isnan(stable_dt(100, kind, h, rho, v, G, RHO_W, 0.25, 0.0, np.empty(100)))
    kind[:] = -1                                # only inactive particles: no limit
    assert stable_dt(100, kind, h, rho, v, G, RHO_W, 0.25, 0.0, np.empty(100)) == 1e300
    assert stable_dt(0, kind, h, rho, v, G, RHO_W, 0.25, 0.0, np.empty(0)) == 1e300


def _searches_flag(n, kind, x, v, rho, scale):
    i, _ = first_bad_particle(n, kind, x, v, rho)
    j, _, _ = first_too_fast(n, kind, v, rho, G, RHO_W, scale, 10.0)
    return i >= 0 or j >= 0


@pytest.mark.parametrize("d", [1, 2])
def test_health_pass_flags_what_the_searches_name(d):
    rng = np.random.default_rng(11)
    faults = ["none", "nan x", "inf v", "nan rho", "zero rho", "too fast", "fast buffer",
              "nan inactive"]
    for trial in range(200):
        n = 50
        kind, _, rho, v = _state(rng, n, d)
        x = rng.uniform(0.0, 10.0, n if d == 1 else (n, 2))
        scale = 2.0
        fault = faults[trial % len(faults)]
        i = int(rng.integers(n))
        kind[i] = -1 if fault == "nan inactive" else (1 if fault == "fast buffer" else 0)
        if fault == "nan x" or fault == "nan inactive":
            x[i] = np.nan
        elif fault == "inf v":
            v[i] = np.inf
        elif fault == "nan rho":
            rho[i] = np.nan
        elif fault == "zero rho":
            rho[i] = 0.0
        elif fault == "too fast":
            v[i] = 1e3                          # beyond 10 x the fastest wave
        elif fault == "fast buffer":
            v[i] = 1e3                          # a buffer's |v| raises the limit instead
        expected = _searches_flag(n, kind, x, v, rho, scale)
        assert healthy(n, kind, x, v, rho, G, RHO_W, scale, 10.0) == (not expected), fault
        if fault in ("nan x", "inf v", "nan rho", "zero rho", "too fast"):
            assert expected, fault              # the fault is one the searches name


def _box_dam_break():
    """A dry-bed dam break in a box: its front's large h is what the scene-wide reach of
    the images was set by."""
    return Scene.model_validate({
        "name": "box", "domain": {"x": [0.0, 3.0], "y": [0.0, 1.0]},
        "water": [{"x": [0.0, 1.0], "depth": 0.5}],
        "numerics": {"dx": 0.05, "h_max_factor": 8.0},
        "output": {"times": [0.4], "grid_dx": 0.1}})


def test_images_where_needed_give_the_accelerations_of_all_images():
    sim = Simulation(_box_dam_break(), progress=False)
    sim.run()
    m = sim.model
    p = m.p
    n = p.n
    rho0 = p.rho[:n].copy()                     # the same Newton start for both
    m.update()
    local_ghosts = p.ng
    acc_local = p.scratch.acc[:n].copy()
    drho_local = p.scratch.drho[:n].copy()
    p.reach[:n] = np.inf                        # every particle within the scene-wide reach
    p.rho[:n] = rho0
    m.update()
    assert p.ng > 1.5 * local_ghosts            # the front's h: many more images
    fluid = p.kind[:n] == 0
    a, b = acc_local[fluid], p.scratch.acc[:n][fluid]
    scale = np.abs(b).max()
    assert np.abs(a - b).max() <= 1e-12 * scale
    r, s = drho_local[fluid], p.scratch.drho[:n][fluid]
    assert np.abs(r - s).max() <= 1e-12 * np.abs(s).max()

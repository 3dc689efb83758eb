"""The initial relaxation (``numerics.relax_time``, ``pipeline.simulation.relaxation``)
against the exact still state of a lake at rest: v = 0, d + b = the declared surface,
the declared volume.

Over a 1 m cliff in the bed (1D, dx = 0.1 m, surface 2 m, the cliff on a cell edge so the
lattice's volume is the exact 15 m^2): with the paper's bed gradient (``numerics.
well_balanced = "point"``) the relaxed state is still to round-off and keeps the volume,
but it is not level (d + b in 1.9396-2.0368 m next to the cliff, measured): the
equilibrium of the variational pressure and the bottom particles' bed gradient, sampled by
2-3 particles across the cliff, is not a level surface (see the module docstring of
``relaxation``). With the well-balanced bed term (``"corrected"``, the default, or
``"surface"``; ``sph.bed``) the relaxed surface is the declared one to 5.6e-4 m (more in
``tests/test_wellbalanced.py``). In 2D the kinetic damping reaches the equilibrium
of still water in a basin rotated 30 degrees to the lattice only slowly (60 s of
relaxation for 1e-3 m/s).
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.scenario import Scene
from pipeline.simulation import Simulation
from pipeline.simulation.relaxation import surface_error

SURFACE = 2.0
VOLUME = 10.0 * SURFACE - 5.0 * 1.0      # exact: a 1 m cliff at x = 5 in a 10 m channel


def _cliff(relax=20.0, tracer=None, bed="where(x > 5.0, 1.0, 0.0)", times=(20.0,),
           form="point"):
    """The cliff scene with bed form ``form`` (None: the default)."""
    num = {"dx": 0.1, "relax_time": relax}
    if form is not None:
        num["well_balanced"] = form
    spec = {"name": "cliff", "domain": {"x": [0.0, 10.0]}, "bed": {"elevation": bed},
            "water": [{"x": [0.0, 10.0], "surface": SURFACE}],
            "numerics": num,
            "output": {"times": list(times), "grid_dx": 0.1}}
    if tracer:
        spec["tracer"] = tracer
    return Scene.model_validate(spec)


def _free_run(sim, t_end):
    """Step the (relaxed) model to ``t_end`` at its CFL step; the largest |v| seen."""
    m = sim.model
    p = m.p
    m.update()
    t, umax = 0.0, 0.0
    dt = m.stable_dt(sim.cfl)
    while t < t_end:
        sim.advance(dt)
        t += dt
        v = p.v[: p.n]
        umax = max(umax, float(np.abs(v).max() if v.ndim == 1 else np.hypot(*v.T).max()))
        dt = m.stable_dt(sim.cfl)
    return umax


def _relaxed(scene):
    """A Simulation of ``scene`` relaxed for its relax_time, its rates at the relaxed state."""
    sim = Simulation(scene, progress=False)
    sim.relax(scene.numerics.relax_time)
    sim.model.update()
    return sim


@pytest.fixture(scope="module")
def cliff():
    return _relaxed(_cliff(relax=40.0))


def test_relaxed_lake_over_a_cliff_stays_still(cliff):
    """Relaxed 40 s, then 20 s of free run: max |u| below 1e-10 m/s (measured 1.2e-13; the
    round-off of the force sums, eps g d / h ~ 2e-13 m/s^2, over 20 s is 3e-12 m/s). The
    kinetic damping has not reached this equilibrium after 20 s of relaxation (3.3e-8 m/s
    in the free run since the pressure is divided by the lattice sum as the depth is,
    ``sph.momentum.gather_pair_fields``; 2.5e-12 before), after 40 s or 80 s it has. The
    plain start reaches 3e-2 m/s at 1 s."""
    assert _free_run(cliff, 20.0) < 1e-10


def test_relaxed_lake_over_a_cliff_keeps_the_declared_volume(cliff):
    """Fixed masses: the volume is the lattice's, here the exact 15 m^2, to round-off."""
    assert cliff.model.water_volume() == pytest.approx(VOLUME, rel=1e-13)


def test_relaxed_lake_over_a_cliff_keeps_the_declared_surface():
    """With the default, well-balanced bed term (``"corrected"``) the relaxed d + b is the
    declared 2 m to 1e-3 m (measured 5.6e-4 m; ``"surface"`` likewise). With the paper's
    point gradient it is 1.9396-2.0368 m
    (``test_relaxed_lake_over_a_cliff_point_form_is_not_level``)."""
    assert surface_error(_relaxed(_cliff(form=None)).model) <= 1e-3
    assert surface_error(_relaxed(_cliff(form="surface")).model) <= 1e-3


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "the point form's equilibrium over the cliff is not level: d + b in 1.9396-2.0368 m "
    "(the pair forces sample a bed gradient that changes over 2-3 particles); the "
    "well-balanced forms (numerics.well_balanced = 'corrected', the default, or "
    "'surface') are level to 5.6e-4 m"))
def test_relaxed_lake_over_a_cliff_point_form_is_not_level(cliff):
    assert surface_error(cliff.model) <= 1e-3


def test_relaxed_flat_lake_is_the_declared_surface():
    """Flat bed: the lattice with its wall images is the equilibrium; after the relaxation
    d = 2 m to round-off at every particle and nothing moved (measured 1.8e-15 m)."""
    sim = Simulation(_cliff(relax=2.0, bed=0.0), progress=False)
    x0 = sim.model.p.x[: sim.model.p.n].copy()
    sim.relax(sim.scene.numerics.relax_time)
    sim.model.update()
    assert surface_error(sim.model) < 1e-12
    np.testing.assert_allclose(sim.model.p.x[: sim.model.p.n], x0, rtol=0, atol=1e-13)


def test_relaxation_keeps_the_declared_tracer_and_its_mass():
    """A tracer with Du = 10 over the cliff: the relaxation moves water, not solute; each
    particle keeps its declared concentration bit for bit, so the solute mass
    sum m C / rho_w (fixed masses) is the initial one exactly."""
    tracer = {"C": {"Du": 10.0, "initial": [{"x": [2.0, 4.0], "value": 1.0}]}}
    sim = Simulation(_cliff(relax=2.0, tracer=tracer), progress=False)
    m = sim.model
    c0 = m.p.conc[:, : m.p.n].copy()
    s0 = m.solute_mass()
    sim.relax(sim.scene.numerics.relax_time)
    np.testing.assert_array_equal(m.p.conc[:, : m.p.n], c0)
    np.testing.assert_array_equal(m.solute_mass(), s0)


def test_run_records_the_relaxed_surface_error():
    """``Simulation.run`` records max |d + b - declared surface| of the relaxed particles."""
    from pipeline.runner import run_scene

    r = run_scene(_cliff(relax=2.0, times=(0.1,)), progress=False)
    err = r.diagnostics["relax_surface_error_m"]
    assert 0.0 < err < 0.1


def test_relaxed_rotated_basin_stays_still():
    """Still water (0.2 m) in a basin rotated 30 degrees to the lattice, walls along its
    sides: the lattice cut by the oblique walls is not an equilibrium, and the relaxation
    reaches one, slowly. Measured (max |a| after the relaxation; max |v| over a 1 s free
    run): 5 s, 0.067 m/s^2 and 1.1e-2 m/s; 20 s, 0.038 and 5.0e-3; 60 s (20 crossings of
    the basin by the fastest wave), 6.7e-4 and 8.8e-5 m/s. The residual is spread over the
    whole basin (median |a| 9e-3 at 5 s) with no tilt of the surface: a slow rearrangement
    of the disordered particles, not an oscillation; FIRE's velocity mixing (Bitzek et al.
    2006) at the CFL step, or a viscous damping 2 pi c / L of the longest mode, instead of
    the kinetic damping left the same residual after 5 s (0.061 / 0.062 m/s^2)."""
    sys.path.insert(0, str(Path(__file__).parent))
    from test_walls_2d import _rotated_basin

    scene = _rotated_basin(np.pi / 6, speed=0.0)[0]
    sim = Simulation(scene, progress=False)
    sim.relax(60.0)
    assert _free_run(sim, 1.0) < 1e-3

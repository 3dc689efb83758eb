"""Nearly dry beds (issue 9, item 1): a thin film overrun by a dam break neither explodes nor
stalls the time step, and a run whose particles leave every wave speed of the scene behind
stops and says so.

Exact answer: Stoker's wet-bed dam break (h_r / h_l small tends to Ritter), whose speeds are
all below 2 sqrt(g h_l). Before the smoothing-length floor (``numerics.h_min_factor``), the
film particles under the bore shrank their h 1000-fold (h = h0 rho0 / rho on a line): a 1 m
column over a 1e-4 m film (dx = 0.1 m, to 2 s) took 843,334 steps with 238 particles above
10 m/s (up to 1,121 m/s) and was reported "completed". With the floor alone (``merge = 0``)
it took 1,906 steps and the film particles rebounded off the bore at up to 6.42 m/s; with
the overrun film merged into the bore (``numerics.merge``, the default) it takes the dry
bed's 201 steps, at most 4.86 m/s.
"""
import math

import numpy as np
import pytest

from pipeline.exact import stoker
from pipeline.runner import run_scene
from pipeline.scenario import Scene
from pipeline.simulation import SimulationError

G = 9.81


def _film(film=1e-4, h_left=1.0, dx=0.1, t=2.0, **numerics):
    return Scene.model_validate({
        "name": "film", "domain": {"x": [0.0, 50.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 25.0], "depth": h_left}, {"x": [25.0, 50.0], "depth": film}],
        "numerics": {"dx": dx, **numerics},
        "output": {"times": [t], "grid_dx": dx}})


@pytest.mark.parametrize("merge", [100.0, 0.0], ids=["merged", "floor_only"])
def test_thin_film_under_a_dam_break_stays_bounded_and_near_stoker(merge):
    """1 m over a 1e-4 m film at dx = 0.1 m to 2 s, depth within 3 % rel. L1 of Stoker over
    the wetted region, every particle's h at or above its floor:
    - merged (the default): every speed below Stoker's bound 2 sqrt(g h_l) = 6.26 m/s
      (measured 4.86), no more steps than the dry bed's 201 (measured 201), depth 0.32 %;
    - the floor alone (merge = 0): within 5 % of the bound (measured 6.42: film particles
      thrown off the bore), fewer than 5,000 steps (measured 1,906), depth 0.37 %, and
      the floor acted."""
    scene = _film(merge=merge)
    r = run_scene(scene, progress=False)
    assert r.status == "completed"
    u = r.particle_array("u")[:, -1]
    if merge:
        assert np.nanmax(np.abs(u)) < 2.0 * math.sqrt(G * 1.0)
        dry = run_scene(Scene.model_validate({**scene.model_dump(exclude_none=True),
                                              "water": [scene.water[0].model_dump()]}),
                        progress=False)
        assert r.diagnostics["steps"] <= dry.diagnostics["steps"]   # the film sets no step
        assert r.diagnostics["merged_particles"] > 0
    else:
        assert np.nanmax(np.abs(u)) < 1.05 * 2.0 * math.sqrt(G * 1.0)
        assert r.diagnostics["steps"] < 5000
        assert max(r.diagnostics["h_floored"]) > 0   # the floor acted, and the run says so
    x = r.grid_x
    h = np.nan_to_num(r.grid_array("h")[-1])
    he = stoker(x, 2.0, h_left=1.0, h_right=1e-4, x0=25.0, g=G)[0]
    wet = he > 1e-4 * 1.01
    assert np.abs(h - he)[wet].sum() / he[wet].sum() < 0.03
    sml = r.particle_array("sml")[:, -1]
    assert np.nanmin(sml) >= 0.2 * 1.3 * 0.1 * (1 - 1e-9)


def test_a_particle_far_faster_than_any_wave_stops_the_run():
    """The same scene with neither the floor (h_min_factor 1e-6) nor merging: the film
    particles under the bore shoot off (62.9 m/s at step 2,430, the scene's fastest wave
    6.26 m/s); the run stops with step, time, particle, position, speed and what to change."""
    with pytest.raises(SimulationError) as err:
        run_scene(_film(h_min_factor=1e-6, merge=0.0), progress=False)
    msg = str(err.value)
    assert "more than 10 times the fastest wave" in msg and "h_min_factor" in msg
    assert err.value.partial is not None and err.value.partial.status == "failed"


def test_stoker_over_a_millimetre_film_does_not_stall_the_time_step():
    """Stoker 1 m / 1e-3 m at dx = 2 m in 2 km to 20 s: fewer than 2,000 steps (measured
    101 with the overrun film merged; 815 with the floor alone, 10,230 without it), depth
    within 4.5 % rel. L1 of Stoker (the measure below: 3.7 % with the floor alone, 3.9 %
    without), speeds below 2 sqrt(g h_l) (4.39 m/s; 5.43 with the floor alone)."""
    scene = Scene.model_validate({
        "name": "stoker_film", "domain": {"x": [0.0, 2000.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 1000.0], "depth": 1.0}, {"x": [1000.0, 2000.0], "depth": 1e-3}],
        "numerics": {"dx": 2.0}, "output": {"times": [20.0], "grid_dx": 2.0}})
    r = run_scene(scene, progress=False)
    assert r.diagnostics["steps"] < 2000
    x = r.grid_x
    h = np.nan_to_num(r.grid_array("h")[-1])
    he = stoker(x, 20.0, h_left=1.0, h_right=1e-3, x0=1000.0, g=G)[0]
    assert np.abs(h - he).sum() / he.sum() < 0.045
    assert np.nanmax(np.abs(r.particle_array("u")[:, -1])) < 2.0 * math.sqrt(G * 1.0)


@pytest.mark.parametrize("du,warned", [(1.0, False), (1e2, False), (1e5, True), (1e8, True)])
def test_explicit_diffusion_warns_when_its_step_is_absurdly_small(du, warned):
    """Still water 1 m deep, dx = 1 m (h = 1.3 m, CFL step 0.25 h / sqrt(g) = 0.10 s): the
    explicit step 0.125 h^2 / Du is 0.21 s at Du = 1, 2.1e-3 s at 1e2 (48 times shorter: no
    warning), 2.1e-6 s at 1e5: the run says so at the start and names the setting."""
    from pipeline.simulation.model import build_model

    scene = Scene.model_validate({
        "name": "stiff", "domain": {"x": [0.0, 50.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 50.0], "depth": 1.0}],
        "tracer": {"C": {"Du": du, "initial": [{"x": [0.0, 25.0], "value": 1.0}]}},
        "numerics": {"dx": 1.0}, "output": {"times": [1.0]}})
    notes = [w for w in build_model(scene).warnings if w.startswith("explicit diffusion")]
    assert bool(notes) == warned
    if warned:
        assert 'numerics.diffusion = "implicit"' in notes[0]
        implicit = scene.model_copy(update={"numerics": scene.numerics.model_copy(
            update={"diffusion": "implicit"})})
        assert not [w for w in build_model(implicit).warnings if "explicit" in w]


def test_thin_film_under_a_2d_dam_break():
    """The 2D box dam break (0.7 m column, dx = 0.05 m) over a 1e-4 m film instead of a dry
    bed, to 0.5 s: it completes in the dry bed's steps or fewer (measured 89, as the dry
    bed; with the floor alone, merge = 0, 873), every speed below Stoker's bound
    2 sqrt(g h_l) (measured 4.71 against 5.24 m/s; 6.06 with the floor alone: floored film
    particles thrown off the bore), the centre-line depth within 3 % rel. L1 of Stoker
    (measured 1.34 % at 0.25 s, 1.93 % at 0.5 s, as with the floor alone; the dry bed's
    against Ritter 1.34 / 1.61 %), and the overrun film merged."""
    scene = Scene.model_validate({
        "name": "film2d", "domain": {"x": [0.0, 6.0], "y": [0.0, 1.0]},
        "water": [{"x": [0.0, 2.0], "depth": 0.7}, {"x": [2.0, 6.0], "depth": 1e-4}],
        "numerics": {"dx": 0.05}, "output": {"times": [0.25, 0.5], "grid_dx": 0.05}})
    r = run_scene(scene, progress=False)
    dry = run_scene(Scene.model_validate({**scene.model_dump(exclude_none=True),
                                          "water": [scene.water[0].model_dump()]}),
                    progress=False)
    assert r.status == "completed" and r.diagnostics["steps"] <= dry.diagnostics["steps"]
    speed = np.hypot(r.particle_array("u"), r.particle_array("v"))
    assert np.nanmax(speed) < 2.0 * math.sqrt(G * 0.7)
    assert r.diagnostics["merged_particles"] > 0
    x = r.grid_x
    iy = int(np.argmin(np.abs(r.grid_y - 0.5)))
    for k, t in enumerate(r.times):
        if t == 0.0:
            continue
        h = np.nan_to_num(r.grid_array("h")[k][iy])
        he = stoker(x, t, h_left=0.7, h_right=1e-4, x0=2.0, g=G)[0]
        wet = he > 2e-4
        assert np.abs(h - he)[wet].sum() / he[wet].sum() < 0.03, t

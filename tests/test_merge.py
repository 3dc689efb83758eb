"""Coalescing of light particles overrun by heavy water (``sph.merge``,
``simulation.merging``; issue 9, nearly dry beds).

A merge keeps water, momentum and solute exactly and leaves C between the two particles'
values; only particles at least ``numerics.merge`` times lighter than a neighbour that
dominates their depth sum merge; a scene whose masses cannot differ that much has no
merging at all. The dam breaks over films (against Stoker) are in ``test_extremes.py`` and
the extremes matrix.
"""
import math

import numpy as np
import pytest

from pipeline.runner import run_scene
from pipeline.scenario import Scene
from pipeline.simulation import Simulation
from pipeline.sph.merge import merge_candidates, merge_into
from pipeline.sph.state import allocate_state

G = 9.81


def _pair(ndim):
    """Particle 0 light (m 1e-3, C 0.2), particle 1 heavy (m 10, C 0.9), two tracers."""
    p = allocate_state(4, ndim, 2)
    p.kind[:2] = 0
    p.m[:2] = (1e-3, 10.0)
    v = np.array([[3.0, -1.0], [1.0, 0.5]])
    if ndim == 1:
        p.v[:2] = v[:, 0]
        p.x[:2] = (0.0, 0.05)
    else:
        p.v[:2] = v
        p.x[:2] = ((0.0, 0.0), (0.05, 0.02))
    p.conc[0, :2] = (0.2, 0.9)
    p.conc[1, :2] = (1.0, 0.0)
    for f, val in ((p.h0, 0.13), (p.h, 0.1), (p.h_cap, 3.25), (p.h_floor, 0.026),
                   (p.reach, 6.5), (p.rho, 100.0)):
        f[:2] = val
    return p


@pytest.mark.parametrize("ndim", [1, 2])
def test_a_merge_keeps_water_momentum_and_solute(ndim):
    p = _pair(ndim)
    m0 = p.m[:2].sum()
    mom0 = (p.m[:2, None] * p.v[:2].reshape(2, -1)).sum(axis=0)
    sol0 = (p.conc[:, :2] * p.m[:2]).sum(axis=1)
    merge_into(0, 1, p)
    assert p.kind[0] == -1 and p.m[0] == 0.0
    assert p.m[1] == pytest.approx(m0, rel=1e-15)
    mom = p.m[1] * p.v[1].reshape(-1)
    np.testing.assert_allclose(mom, mom0, rtol=1e-14)
    np.testing.assert_allclose(p.conc[:, 1] * p.m[1], sol0, rtol=1e-14)
    assert 0.2 <= p.conc[0, 1] <= 0.9 and 0.0 <= p.conc[1, 1] <= 1.0
    # the heavy particle's smoothing lengths follow its mass: h0^d_m proportional to m
    f = (m0 / 10.0) ** (1.0 / ndim)
    for name, val in (("h0", 0.13), ("h", 0.1), ("h_cap", 3.25), ("h_floor", 0.026),
                      ("reach", 6.5)):
        assert getattr(p, name)[1] == pytest.approx(val * f, rel=1e-14), name


def test_candidates_are_only_the_fluid_particles_lighter_by_the_ratio():
    kind = np.array([0, 0, 0, 1, -1, 0], np.int8)
    m = np.array([100.0, 1.0, 0.99, 1e-6, 0.0, 50.0])
    out = np.zeros(8, np.int64)
    k = merge_candidates(6, kind, m, 100.0, out)
    assert sorted(out[:k]) == [1, 2]       # not the buffer (kind 1), not the inactive slot
    assert merge_candidates(6, kind, m, 101.0, out) == 1


def _film_scene(film, merge=100.0, ndim=1, tracer=False, t=1.0):
    d = {"name": "film", "domain": {"x": [0.0, 50.0], "left": "wall", "right": "wall"},
         "water": [{"x": [0.0, 25.0], "depth": 1.0}, {"x": [25.0, 50.0], "depth": film}],
         "numerics": {"dx": 0.25, "merge": merge},
         "output": {"times": [t], "grid_dx": 0.25}}
    if ndim == 2:
        d["domain"]["y"] = [0.0, 1.0]
    if tracer:
        d["tracer"] = {"C": {"initial": [{"x": [20.0, 30.0], "value": 1.0}]}}
    return Scene.model_validate(d)


def test_a_scene_whose_masses_cannot_differ_by_the_ratio_has_no_merging():
    """Model only what a scene requires: a dry-bed dam break (one mass), a wet one at
    h_r / h_l = 0.1 (a ratio of 10) and merge = 0 build no merging and record no term."""
    for scene in (_film_scene(0.1), _film_scene(1e-6, merge=0.0)):
        assert Simulation(scene, progress=False).merging is None
    dry = Scene.model_validate({"name": "dry", "domain": {"x": [0.0, 50.0]},
                                "water": [{"x": [0.0, 25.0], "depth": 1.0}],
                                "numerics": {"dx": 0.25}, "output": {"times": [1.0]}})
    assert Simulation(dry, progress=False).merging is None
    r = run_scene(_film_scene(0.1), progress=False)
    assert "particle_merging" not in r.terms and "merged_particles" not in r.diagnostics


@pytest.mark.parametrize("ndim", [1, 2])
def test_film_particles_under_a_bore_merge_and_nothing_is_lost(ndim):
    """1 m over a 1e-6 m film carrying a tracer across the dam, dx = 0.25 m, to 1 s: the
    film particles the bore overruns merge (the run says how many and lists the term),
    water and solute to round-off, C in [0, 1], every speed below Ritter's 2 sqrt(g h_l)
    (the exact bound of every dam break over a film), and no more steps than the dry bed
    would take (the film no longer sets the time step)."""
    scene = _film_scene(1e-6, ndim=ndim, tracer=True)
    r = run_scene(scene, progress=False)
    d = r.diagnostics
    assert d["merged_particles"] > 0 and "particle_merging" in r.terms
    assert d["merged_by_output"][-1] == d["merged_particles"]
    vol = np.asarray(d["water_volume"])
    assert np.abs(vol - vol[0]).max() <= 1e-12 * vol[0]
    sol = np.asarray(d["solute_mass"])[:, 0]
    assert np.abs(sol - sol[0]).max() <= 1e-12 * sol[0]
    assert min(c[0] for c in d["c_min"]) >= 0.0 and max(c[0] for c in d["c_max"]) <= 1.0
    u = r.particle_array("u")
    speed = np.abs(u) if ndim == 1 else np.hypot(u, r.particle_array("v"))
    assert np.nanmax(speed) < 2.0 * math.sqrt(G * 1.0)
    dry = run_scene(Scene.model_validate({
        **scene.model_dump(exclude_none=True), "name": "dry",
        "water": [{"x": [0.0, 25.0], "depth": 1.0}], "tracer": {}}), progress=False)
    assert d["steps"] <= 1.1 * dry.diagnostics["steps"]

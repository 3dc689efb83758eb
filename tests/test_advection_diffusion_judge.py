"""Any initial tracer in uniform flow (``exact = "advection_diffusion"``): the reference
against closed forms (the Gaussian pulse and hill, the top hat), its validity window, the
scenes it refuses, and SPH runs of scenarios/gaussian_pulse.toml judged by it.

Bounds: the reference is exact for the linear interpolant of the initial profile, so
against a smooth closed form it is off by the interpolation error s^2 max|C''| / 8 (s the
node spacing); against the top hat's jumps by at most s / 2 per jump in L1. The SPH runs:
with Du = 0 each particle keeps its concentration, so at the particles the pulse is exact
to round-off; with Du > 0 the SPH Laplacian is second order on the particles' lattice, so
the error at the particles must fall at an order of at least 1.8 from dx = 10 to 5 m.
"""
import math

import numpy as np
import pytest

from pipeline.compare import run_metrics
from pipeline.exact.advection import tophat
from pipeline.exact.judge_profile import advected_profile, smoothed_hat
from pipeline.exact.registry import ParameterError, get
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

SCENE = "scenarios/gaussian_pulse.toml"
S0 = 50.0


def test_smoothed_hat_is_the_hat_convolved():
    a = np.linspace(-5.0, 5.0, 2001)
    s = 1.0
    assert np.array_equal(smoothed_hat(a, s, 0.0), np.maximum(0.0, 1.0 - np.abs(a) / s))
    sigma = 0.7
    z = np.linspace(-12.0, 12.0, 240001)
    g = np.exp(-0.5 * (z / sigma) ** 2) / (sigma * math.sqrt(2.0 * math.pi))
    for a0 in (-2.0, -0.3, 0.0, 0.9, 3.0):
        quad = np.trapezoid(np.maximum(0.0, 1.0 - np.abs(a0 - z) / s) * g, z)
        assert smoothed_hat(a0, s, sigma) == pytest.approx(quad, abs=1e-9)
    # the hats of a lattice sum to one, smoothed or not
    nodes = np.arange(-50, 51) * s
    x = np.linspace(-10.0, 10.0, 77)
    total = sum(smoothed_hat(x - n, s, sigma) for n in nodes)
    assert np.allclose(total, 1.0, atol=1e-12)


@pytest.mark.parametrize("du, t, u", [(0.0, 1000.0, 0.5), (1.0, 1000.0, 0.5), (5.0, 100.0, 0.0)])
def test_gaussian_pulse_on_a_line(du, t, u):
    nodes = np.linspace(0.0, 2000.0, 3201)               # s = 0.625 m
    c0 = np.exp(-(nodes - 500.0) ** 2 / (2 * S0 ** 2))
    x = np.linspace(0.0, 2000.0, 4001)
    sig = math.sqrt(2.0 * du * t)
    S = math.hypot(S0, sig)
    exact = S0 / S * np.exp(-(x - 500.0 - u * t) ** 2 / (2 * S * S))
    bound = 0.625 ** 2 / 8.0 / S0 ** 2                   # s^2 max|C''| / 8
    assert np.abs(advected_profile(nodes, c0, 0.0, u * t, sig, x) - exact).max() <= bound


def test_gaussian_hill_in_the_plane():
    xn, yn = np.linspace(0.0, 1000.0, 401), np.linspace(0.0, 600.0, 241)   # s = 2.5 m
    X, Y = np.meshgrid(xn, yn)
    c0 = np.exp(-((X - 300.0) ** 2 + (Y - 300.0) ** 2) / (2 * S0 ** 2))
    rng = np.random.default_rng(1)
    xt, yt = rng.uniform(0, 1000, 4000), rng.uniform(0, 600, 4000)
    t, u, v, du = 400.0, 0.5, 0.1, 1.0
    sig = math.sqrt(2.0 * du * t)
    S2 = S0 ** 2 + sig ** 2
    exact = S0 ** 2 / S2 * np.exp(-((xt - 300 - u * t) ** 2 + (yt - 300 - v * t) ** 2) / (2 * S2))
    got = advected_profile((xn, yn), c0, 0.0, (u * t, v * t), sig, xt, yt)
    # sampled on the nodes, then interpolated back: twice the interpolation error
    assert np.abs(got - exact).max() <= 2.0 * 2.5 ** 2 / 8.0 / S0 ** 2


def test_top_hat_within_the_node_spacing():
    s = 0.5
    nodes = np.arange(0.0, 2000.0 + s / 2, s)
    c0 = np.where((nodes >= 400.0) & (nodes <= 600.0), 1.0, 0.0)
    x = np.linspace(0.0, 2000.0, 8001)
    got = advected_profile(nodes, c0, 0.0, 300.0, math.sqrt(2.0 * 3.0 * 600.0), x)
    want = tophat(x, 600.0, 0.5, 400.0, 600.0, Du=3.0)
    l1 = np.abs(got - want).sum() * (x[1] - x[0]) / (want.sum() * (x[1] - x[0]))
    # the interpolant's ramps beyond the two jumps hold s / 2 each of extra mass: the bound
    # is reached when nodes fall on the jumps, as here
    assert l1 <= 2 * (s / 2) / 200.0 * (1.0 + 1e-9)


def test_walls_by_images_against_the_closed_pool_series(tmp_path):
    """A step in a closed 50 m pool (the extremes matrix's cosine series): the mirrored
    profile is exact up to the step's smear (s / 2 of mass at the one jump)."""
    from pipeline.exact.pool import closed_pool_step

    text = '''title = "pool"
description = "a closed pool"
[[case]]
name = "step"
domain.x = [0.0, 50.0]
water = [{x = [0.0, 50.0], depth = 1.0}]
tracer.C = {Du = 0.5, initial = [{x = [0.0, 25.0], value = 1.0}]}
numerics.dx = 0.5
output.times = [100.0]
compare.exact = "advection_diffusion"
'''
    path = tmp_path / "pool.toml"
    path.write_text(text)
    scene = load_scene(str(path), "step")
    sol = get("advection_diffusion")
    p = sol.resolve(scene)
    x = np.linspace(0.0, 50.0, 501)
    for t in (10.0, 100.0, 2000.0):        # sigma 3.2, 10, 45 m: up to several images
        got = sol.concentration(p, scene, t, x)
        want = closed_pool_step(x, t, 0.5, 50.0)
        s = 0.5 / 16
        assert np.abs(got - want).mean() <= s / 2 / 50.0 * 1.5, t
        nodes, c0 = sol._nodes(p, scene)
        assert sol._valid(p, scene, nodes, c0, t)
    moving = load_scene(str(path), "step", ["water=[{x = [0.0, 50.0], depth = 1.0, velocity = 0.1}]"])
    with pytest.raises(ParameterError, match="walls at both ends"):
        sol.resolve(moving)


def test_validity_and_refusals(tmp_path):
    sol = get("advection_diffusion")
    p = sol.resolve(load_scene(SCENE, "du1"))
    assert (p.tracer, p.u, p.depth, p.Du, p.background, p.margin) == ("C", 0.5, 1.0, 1.0, 0.0, 20.0)
    scene = load_scene(SCENE, "du1", ["tracer.C.Du=10.0"])
    q = sol.resolve(scene)
    nodes, c0 = sol._nodes(q, scene)
    # at Du = 10 the pulse, 141 m wide by 1000 s, reaches 1e-6 of its peak at the outflow
    # (1980 m) between 1000 and 2000 s
    assert sol._valid(q, scene, nodes, c0, 1000.0)
    assert not sol._valid(q, scene, nodes, c0, 2000.0)
    text = open(SCENE).read().replace("velocity = 0.5\ntracer.C = 0.0", "velocity = 0.5\ntracer.C = 0.2")
    bad = tmp_path / "inflow.toml"
    bad.write_text(text)
    with pytest.raises(ParameterError, match="inflow brings C"):
        sol.resolve(load_scene(str(bad), "du1"))
    with pytest.raises(ParameterError, match="initial depth is not uniform"):
        sol.resolve(load_scene("scenarios/case5_dambreak.toml", "wet_bed"))


@pytest.fixture(scope="module")
def line_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("pulse")
    out = {}
    for case, dx in (("du0", 10.0), ("du1", 10.0), ("du1", 5.0)):
        scene = load_scene(SCENE, case, [f"numerics.dx={dx}"])
        paths = run_to_files(scene, str(base), progress=False)
        out[case, dx] = run_metrics(paths["summary"].parent, scene)
    return out


def test_carried_pulse_exact_at_the_particles(line_runs):
    for t, r in line_runs["du0", 10.0].items():
        if t > 0:
            assert r["valid"] and r["l1_c_particles"] <= 1e-12, (t, r["l1_c_particles"])


def test_spread_pulse_converges_at_second_order(line_runs):
    for t in (500.0, 1000.0, 2000.0):
        a, b = line_runs["du1", 10.0][t], line_runs["du1", 5.0][t]
        assert a["valid"] and b["valid"]
        order = math.log(a["l1_c_particles"] / b["l1_c_particles"]) / math.log(2.0)
        assert order >= 1.8, (t, a["l1_c_particles"], b["l1_c_particles"])
        assert abs(b["balance_residual"]) <= 1e-12
        assert b["h_uniformity"] <= 1e-10 and b["u_uniformity"] <= 1e-10


POOL = '''title = "pool"
description = "a Gaussian pulse reflected by the walls of a closed pool"
[[case]]
name = "pulse"
domain.x = [0.0, 50.0]
water = [{x = [0.0, 50.0], depth = 1.0}]
tracer.C = {Du = 0.5, initial = [{x = [0.0, 50.0], value = "exp(-(x - 10.0)**2 / (2 * 3.0**2))"}]}
numerics.dx = 0.5
output.times = [20.0, 100.0, 400.0]
compare.exact = "advection_diffusion"
'''


def test_pulse_in_a_closed_pool_converges_at_second_order(tmp_path):
    """A 3 m pulse 10 m from a wall, Du = 0.5: 10 m wide by 100 s, 20 m by 400 s (its
    images across both walls count); L1 at the particles at dx = 0.5 / 0.25 m measured
    7.4e-4 / 8.2e-5, 1.7e-4 / 1.9e-5, 4.0e-5 / 4.8e-6."""
    path = tmp_path / "pool.toml"
    path.write_text(POOL)
    recs = {}
    for dx in (0.5, 0.25):
        scene = load_scene(str(path), "pulse", [f"numerics.dx={dx}"])
        paths = run_to_files(scene, str(tmp_path), progress=False)
        recs[dx] = run_metrics(paths["summary"].parent, scene)
    for t in (20.0, 100.0, 400.0):
        a, b = recs[0.5][t], recs[0.25][t]
        assert a["valid"] and b["valid"]
        order = math.log(a["l1_c_particles"] / b["l1_c_particles"]) / math.log(2.0)
        assert order >= 1.8, (t, a["l1_c_particles"], b["l1_c_particles"])


def _plane(tmp_path, dx):
    scene = load_scene(SCENE, "plane", [f"numerics.dx={dx}"])
    paths = run_to_files(scene, str(tmp_path), progress=False)
    return run_metrics(paths["summary"].parent, scene)


def test_gaussian_hill_in_the_plane_judged(tmp_path):
    # 2.5 particles per s0 (the slow test below halves dx: 4x smaller)
    for t, r in _plane(tmp_path, 20.0).items():
        if t > 0:
            assert r["valid"] and r["l1_c_particles"] <= 0.015, (t, r["l1_c_particles"])
            assert abs(r["balance_residual"]) <= 1e-12


@pytest.mark.slow
def test_gaussian_hill_converges_at_second_order(tmp_path):
    a, b = _plane(tmp_path, 20.0), _plane(tmp_path, 10.0)
    for t in (500.0, 1000.0):
        order = math.log(a[t]["l1_c_particles"] / b[t]["l1_c_particles"]) / math.log(2.0)
        assert order >= 1.8, (t, a[t]["l1_c_particles"], b[t]["l1_c_particles"])

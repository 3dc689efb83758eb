"""Thacker's planar sloshing as a registered exact solution (``exact = "thacker"``): its
parameters read from a scene's data (the bed fitted as a basin, the initial surface as a
plane), and runs judged by it on a line and in the plane, turned too. Bounds are those of
the extremes matrix's Thacker rows (rel. L1 of depth 1 % on a line, 1.5 % in the plane at
dx = 0.1 m, shorelines within 2 dx)."""
import math

import numpy as np

import pytest

from pipeline.compare import run_metrics
from pipeline.exact.judge_sloshing import thacker_parameters
from pipeline.exact.registry import ParameterError, infer
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

G = 9.81


def _omega(h0, a):
    return math.sqrt(2.0 * G * h0) / a


def _scenes():
    h0, a, A, xc = 1.0, 10.0, 0.5, 15.0
    s, P = A * _omega(h0, a) / G, 2.0 * math.pi / _omega(h0, a)
    h2, a2, A2 = 0.2, 2.0, 0.3
    s2, P2 = A2 * _omega(h2, a2) / G, 2.0 * math.pi / _omega(h2, a2)
    c = s2 * math.cos(math.pi / 4.0)
    bowl = f"{h2!r} * (((x - 3.0)**2 + (y - 3.0)**2) / {a2!r}**2 - 1)"
    return f'''
title = "Thacker"
description = "planar surface in a parabola and a paraboloid"
[defaults.domain]
left = "wall"
right = "wall"
[defaults.numerics]
dx = 0.1
[defaults.compare]
exact = "thacker"

[[case]]
name = "line"
domain.x = [0.0, 30.0]
bed.elevation = "{h0!r} * ((x - {xc!r})**2 / {a!r}**2 - 1)"
water = [{{x = [0.0, 30.0], surface = "-{s!r} * (x - {xc!r})"}}]
output.times = [{P / 4:.6f}, {P / 2:.6f}, {3 * P / 4:.6f}, {P:.6f}]
output.grid_dx = 0.05

[[case]]
name = "plane"
domain.x = [0.0, 6.0]
domain.y = [0.0, 6.0]
bed.elevation = "{bowl}"
water = [{{x = [0.0, 6.0], y = [0.0, 6.0], surface = "-{s2!r} * (x - 3.0)"}}]
output.times = [{P2 / 4:.6f}, {P2 / 2:.6f}]
output.grid_dx = 0.05

[[case]]
name = "plane_turned"
domain.x = [0.0, 6.0]
domain.y = [0.0, 6.0]
bed.elevation = "{bowl}"
water = [{{x = [0.0, 6.0], y = [0.0, 6.0], surface = "-{c!r} * (x - 3.0) - {c!r} * (y - 3.0)"}}]
output.times = [{P2 / 4:.6f}, {P2 / 2:.6f}]
output.grid_dx = 0.05

[[case]]
name = "capped_bowl"
domain.x = [0.0, 30.0]
bed.elevation = "minimum({h0!r} * ((x - {xc!r})**2 / {a!r}**2 - 1), 0.5)"
water = [{{x = [0.0, 30.0], surface = "-{s!r} * (x - {xc!r})"}}]
output.times = [1.0]
'''


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    p = tmp_path_factory.mktemp("thacker") / "thacker.toml"
    p.write_text(_scenes())
    return p


@pytest.mark.parametrize("case, want", [
    ("line", dict(h0=1.0, a=10.0, xc=15.0, amplitude=0.5, theta=0.0)),
    ("plane", dict(h0=0.2, a=2.0, xc=3.0, yc=3.0, amplitude=0.3, theta=0.0)),
    ("plane_turned", dict(h0=0.2, a=2.0, xc=3.0, yc=3.0, amplitude=0.3, theta=math.pi / 4)),
])
def test_parameters_read_from_the_scene(path, case, want):
    scene = load_scene(str(path), case)
    got = thacker_parameters(scene)
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
    assert infer(scene) == "thacker"


def test_a_bed_that_is_not_a_basin_is_refused(path):
    scene = load_scene(str(path), "capped_bowl")
    with pytest.raises(ParameterError, match="not a parabolic basin"):
        thacker_parameters(scene)
    assert infer(scene) != "thacker"


@pytest.mark.parametrize("case, bound", [("line", 0.01), ("plane", 0.015), ("plane_turned", 0.015)])
def test_sloshing_judged_against_thacker(path, tmp_path, case, bound):
    scene = load_scene(str(path), case)
    paths = run_to_files(scene, str(tmp_path), progress=False)
    recs = run_metrics(paths["summary"].parent, scene)
    assert len(recs) == len(scene.output.times)
    for t, r in recs.items():
        assert r["l1_h"] <= bound, (t, r["l1_h"])
        assert r["shore_err_dx"] <= 2.0, (t, r["shore_err_dx"])
        assert r["l1_u"] <= 0.05, (t, r["l1_u"])      # the uniform velocity, against A
        assert r["volume_drift"] <= 1e-12


# ---- the radially symmetric (curved) oscillation -----------------------------------------
def _curved_scene(a=1.0, r0=0.8, h0=0.1):
    A = (a * a - r0 * r0) / (a * a + r0 * r0)
    w = math.sqrt(8.0 * G * h0) / a
    T, D = 2.0 * math.pi / w, 1.0 - A
    c1 = h0 * (math.sqrt(1.0 - A * A) / D - 1.0)
    c2 = h0 * ((1.0 - A * A) / D ** 2 - 1.0) / a ** 2
    return A, f'''title = "Thacker curved"
description = "SWASHES 4.2.2.1"
[[case]]
name = "curved"
domain = {{x = [0.0, 4.0], y = [0.0, 4.0]}}
bed.elevation = "-{h0!r} * (1 - ((x - 2.0)**2 + (y - 2.0)**2) / {a * a!r})"
water = [{{x = [0.0, 4.0], y = [0.0, 4.0], surface = "{c1!r} - {c2!r} * ((x - 2.0)**2 + (y - 2.0)**2)"}}]
numerics.dx = 0.04
output = {{times = [{T / 4:.6f}, {T:.6f}], grid_dx = 0.02}}
compare.exact = "thacker_curved"
'''


def test_curved_solution_conserves_and_satisfies_continuity():
    from pipeline.exact.judge_thacker_curved import thacker_curved

    x = np.linspace(0.0, 4.0, 801)
    X, Y = np.meshgrid(x, x)
    vols = [thacker_curved(X, Y, t, 0.1, 1.0, 0.2195, 2.0, 2.0)[0].sum() for t in (0.0, 0.3, 0.9)]
    assert np.ptp(vols) / vols[0] < 1e-3          # the volume (on a 5 mm grid)
    # h_t + div(h u) = 0 at interior wet points, by central differences
    t, e = 0.4, 1e-5
    h0_, u, v = thacker_curved(X, Y, t, 0.1, 1.0, 0.2195, 2.0, 2.0)
    ht = (thacker_curved(X, Y, t + e, 0.1, 1.0, 0.2195, 2.0, 2.0)[0]
          - thacker_curved(X, Y, t - e, 0.1, 1.0, 0.2195, 2.0, 2.0)[0]) / (2 * e)
    dx = x[1] - x[0]
    div = np.gradient(h0_ * u, dx, axis=1) + np.gradient(h0_ * v, dx, axis=0)
    inner = np.hypot(X - 2.0, Y - 2.0) < 0.6
    assert np.abs(ht + div)[inner].max() < 1e-4 * np.abs(ht[inner]).max() + 1e-9


def test_curved_oscillation_judged(tmp_path):
    """Parameters read back from the scene (A = 0.2195 for a = 1, r0 = 0.8 m); at dx = 0.04 m
    rel. L1 of depth 0.0077 at T/4 and 0.024 after a period (0.0025 / 0.010 at 0.02 m),
    shoreline within 0.2 dx."""
    from pipeline.exact.judge_thacker_curved import thacker_curved_parameters

    A, text = _curved_scene()
    path = tmp_path / "curved.toml"
    path.write_text(text)
    scene = load_scene(str(path), "curved")
    got = thacker_curved_parameters(scene)
    assert got["A"] == pytest.approx(A, rel=1e-9) and got["h0"] == pytest.approx(0.1, rel=1e-9)
    assert got["a"] == pytest.approx(1.0, rel=1e-9)
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    recs = list(run_metrics(paths["summary"].parent, scene).values())
    assert recs[0]["l1_h"] < 0.015 and recs[1]["l1_h"] < 0.04
    assert all(abs(r["shore_err_dx"]) < 1.0 and r["l1_u"] < 0.02 for r in recs)

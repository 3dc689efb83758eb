"""Case 4: transcritical flow over a bump with a hydraulic jump, and a pulsed tracer."""
import numpy as np
import pytest

from pipeline.exact import goutal_maurel, goutal_maurel_jump, pulsed_tracer, travel_time
from pipeline.scenario import load_scene
from pipeline.runner import run_scene

CASE4 = "scenarios/case4_bump.toml"


def _steady_checks(r, l1_tol, jump_tol, q_tol=None):
    xg = r.grid_x
    hg, ug = r.grid_array("h")[-1], r.grid_array("u")[-1]
    he, _ = goutal_maurel(xg)
    assert np.abs(hg - he).sum() / he.sum() <= l1_tol
    xs = goutal_maurel_jump()
    mid = 0.5 * (goutal_maurel(xs - 1e-6)[0] + goutal_maurel(xs + 1e-6)[0])
    sel = xg > 10.5
    x_jump = xg[sel][np.argmax(hg[sel] > mid)]
    assert abs(x_jump - xs) <= jump_tol
    if q_tol is not None:
        away = np.abs(xg - xs) > 0.5
        assert np.abs(hg[away] * ug[away] / 0.18 - 1.0).max() <= q_tol


def _pulse_edges_checks(r, t, spacings=3.0):
    """Every simulated edge of a pulse (a change of C between neighbouring particles) lies
    within `spacings` local particle spacings of an exact edge of C_in(t - tau(x))."""
    x, c = r.particle_array("x")[:, -1], r.particle_array("C")[:, -1]
    ok = np.isfinite(x)
    o = np.argsort(x[ok])
    xs, cs = x[ok][o], c[ok][o]
    assert cs.min() >= 0.0 and cs.max() <= 1.0
    xf = np.linspace(0.0, 25.0, 25001)
    ce = pulsed_tracer(xf, t, lambda xx: travel_time(xx))
    exact_edges = xf[1:][np.diff(ce) != 0]
    change = np.nonzero(np.diff(cs) != 0)[0]
    assert change.size > 0
    for j in change:
        edge = 0.5 * (xs[j] + xs[j + 1])
        spacing = xs[j + 1] - xs[j]
        assert np.abs(exact_edges - edge).min() <= spacings * spacing, (edge, spacing)


def test_bump_coarse_steady_flow_and_jump():
    """dx = 0.04 m (4x coarser than the paper), t = 100 s: the depth within 2 % and the
    jump within 0.1 m already; the paper resolution is the slow test below."""
    r = run_scene(load_scene(CASE4, overrides=["numerics.dx=0.04", "output.times=[100.0]",
                                               "output.grid_dx=0.02"]), progress=False)
    _steady_checks(r, l1_tol=0.02, jump_tol=0.1)
    assert r.diagnostics["boundary_warnings"] == []


@pytest.mark.slow
def test_bump_paper_resolution():
    """dx = 0.01 m to t = 194 s (about 2.5 minutes on one core)."""
    r = run_scene(load_scene(CASE4), progress=False)
    _steady_checks(r, l1_tol=0.02, jump_tol=0.1, q_tol=0.02)
    _pulse_edges_checks(r, 194.0)

"""The Riemann-solver pair dissipation (``numerics.dissipation = "riemann"``,
``pipeline.sph.riemann``) against its formula, its invariants and the paper's viscosity.

The pair loop computes each pair once and adds it to both sides: the dissipative force
equals a direct O(n^2) evaluation of the formula for any number of blocks, and conserves
momentum to round-off; it vanishes for uniform flow, for a lake at rest and (away from the
edges, where the corrected gradient is exact) for a linear velocity field; in a closed box
it only takes energy out; on Stoker h_r / h_l = 0.5 its shock is no wider than the
viscosity's.
"""
import math

import numpy as np
import pytest

from pipeline.compare.extreme_scenes import _dambreak
from pipeline.compare.shock import shock_width
from pipeline.exact import stoker_state
from pipeline.runner import run_scene
from pipeline.scenario import Scene
from pipeline.sph.momentum import NO_DISSIPATION, RIEMANN, VISCOSITY, gather_pair_fields
from pipeline.sph.momentum import internal_acceleration
from test_geometry import G, RHO_W, _pairs, _scene, _solve, dWdr


def _acc(p, sc, cells, n, mode, parts=None):
    """The internal acceleration with dissipation ``mode`` (the density solved already:
    ``_solve``), the pair loop in ``parts`` blocks (default: one per thread)."""
    if parts is not None:
        sc = sc._replace(acc_t=np.zeros((parts,) + sc.acc.shape), drho_t=np.zeros((parts, n)))
        cells = cells._replace(blocks=np.zeros(parts + 1, np.int64))
    gather_pair_fields(n, n, cells.order, p, sc, G, RHO_W, False, 1.0)  # the velocities since
    internal_acceleration(n, n, p, sc, cells, G, RHO_W, 0.01, mode, 0)
    return (p.x * 0 + sc.acc).reshape(n, -1).copy()


def _prepared(d):
    p, sc, cells, n = _scene(d)
    _solve(p, sc, cells, n, d)
    return p, sc, cells, n


def _van_leer(p, q):
    return np.where(p * q > 0, 2.0 * p * q / np.where(p + q == 0, 1.0, p + q), 0.0)


def _riemann_formula(p, d):
    """The Riemann dissipation's acceleration in numpy, from the module's formula
    (``pipeline.sph.riemann``)."""
    n = p.x.shape[0]
    sep, r = _pairs(p.x, d)
    sep = sep.reshape(n, n, -1)
    h, rho, m = p.h, p.rho, p.m
    v = p.v.reshape(n, -1)
    e = np.where(r > 0, 1.0, 0.0)[..., None] * sep / np.where(r > 0, r, 1.0)[..., None]
    # corrected velocity gradient: [sum V (v_j - v_i) (x) gradW] L^-1
    vol = m / rho
    gw = dWdr(r, h[:, None], d)[..., None] * e                       # grad_i W(x_ij, h_i)
    dv = v[None, :, :] - v[:, None, :]
    gmat = np.einsum("j,ija,ijb->iab", vol, dv, gw)
    lmat = np.einsum("j,ija,ijb->iab", vol, -sep, gw)
    det = np.linalg.det(lmat)
    grad = np.einsum("iac,icb->iab", gmat, np.linalg.inv(lmat))
    grad[det <= 0.05] = 0.0
    slope = np.einsum("ija,iab,ijb->ij", e, grad, e)                  # e . grad v_i . e
    slope_j = np.einsum("ija,jab,ijb->ij", e, grad, e)
    du = np.einsum("ija,ija->ij", dv * -1.0, e)                       # (v_i - v_j) . e
    jump = du - 0.5 * (_van_leer(2 * r * slope - du, du) + _van_leer(2 * r * slope_j - du, du))
    jump = np.where((du < 0) & (jump < 0), jump, 0.0)            # compression only
    c = np.sqrt(G * rho / RHO_W)
    pi = -(c[:, None] + c[None, :]) * jump / (rho[:, None] + rho[None, :])
    f = pi * 0.5 * (dWdr(r, h[:, None], d) + dWdr(r, h[None, :], d))
    return -(m[None, :, None] * f[..., None] * e).sum(axis=1)


@pytest.mark.parametrize("d,parts", [(1, None), (2, None), (1, 5), (2, 1), (2, 7)])
def test_riemann_force_equals_the_formula_and_conserves_momentum(d, parts):
    """Pair force (pressure + Riemann) minus pressure alone = the formula, for any number
    of blocks; sum_i m_i a_i = 0 to round-off."""
    p, sc, cells, n = _prepared(d)
    a_r = _acc(p, sc, cells, n, RIEMANN, parts)
    a_0 = _acc(p, sc, cells, n, NO_DISSIPATION, parts)
    want = _riemann_formula(p, d)
    assert np.abs(want).max() > 1e-3 * np.abs(a_0).max()       # the term is really there
    np.testing.assert_allclose(a_r - a_0, want, atol=1e-9 * np.abs(a_r).max())
    total = (p.m[:, None] * a_r).sum(axis=0)
    assert np.all(np.abs(total) <= 1e-12 * (p.m[:, None] * np.abs(a_r)).sum())


@pytest.mark.parametrize("d", [1, 2])
def test_riemann_results_do_not_depend_on_the_blocks(d):
    """Blocks of the pair loop change only the order of the sums."""
    p, sc, cells, n = _prepared(d)
    ref = _acc(p, sc, cells, n, RIEMANN, 1)
    for parts in (3, 8):
        np.testing.assert_allclose(_acc(p, sc, cells, n, RIEMANN, parts), ref,
                                   rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("flow", ["rest", "uniform"])
def test_riemann_term_is_zero_for_a_lake_at_rest_and_uniform_flow(d, flow):
    """v_ij = 0 for every pair: the jump and the term vanish exactly."""
    p, sc, cells, n = _prepared(d)
    p.v[:] = 0.0 if flow == "rest" else (0.7 if d == 1 else np.array([0.7, -0.3]))
    np.testing.assert_array_equal(_acc(p, sc, cells, n, RIEMANN),
                                  _acc(p, sc, cells, n, NO_DISSIPATION))


@pytest.mark.parametrize("d", [1, 2])
def test_riemann_term_vanishes_for_a_linear_velocity_field_in_the_interior(d):
    """Where the support is full the corrected gradient is exact for v = A x: the
    reconstructed states meet at the midpoints and the term is zero to round-off (the
    paper's viscosity is not: it is first order)."""
    p, sc, cells, n = _prepared(d)
    if d == 1:
        p.v[:] = -0.05 * p.x                        # converging: the viscosity acts
        inner = (p.x > p.x.min() + 6.0) & (p.x < p.x.max() - 6.0)
    else:
        p.v[:] = p.x @ np.array([[0.05, -0.02], [0.03, -0.04]]).T
        inner = np.all((p.x > p.x.min(axis=0) + 6.0) & (p.x < p.x.max(axis=0) - 6.0), axis=1)
    a_0 = _acc(p, sc, cells, n, NO_DISSIPATION)
    d_r = np.abs(_acc(p, sc, cells, n, RIEMANN) - a_0)[inner].max()
    d_v = np.abs(_acc(p, sc, cells, n, VISCOSITY) - a_0)[inner].max()
    assert d_r <= 1e-9 * d_v, (d_r, d_v)


def _box_energy(r):
    """E = sum m (u^2/2 + g d/2) (the variational scheme's energy, p = rho_w g d^2/2) at
    every output time."""
    m, u, h = (r.particle_array(k) for k in ("mass", "u", "h"))
    return np.nansum(m * (0.5 * u * u + 0.5 * G * h), axis=0)


def test_riemann_dissipates_in_a_closed_box():
    """A dam break sloshing in a closed box: the energy falls from output to output (the
    leap-frog's own energy error is measured on the same run without dissipation and is
    the tolerance) and a bounded share of it is lost."""
    def run(diss, viscosity=True):
        sc = _dambreak(0.5, dx=0.5, t=1.0)
        sc["name"] = "box"
        sc["output"] = {"times": [float(t) for t in np.arange(1.0, 81.0, 1.0)], "grid_dx": 0.5}
        sc["numerics"] = {"dx": 0.5, "dissipation": diss, "artificial_viscosity": viscosity}
        return _box_energy(run_scene(Scene.model_validate(sc), progress=False))

    e_free = run("artificial_viscosity", viscosity=False)
    e = run("riemann")
    wobble = np.abs(np.diff(e_free)).max()            # the integrator's, no dissipation
    assert np.all(np.diff(e) <= wobble), (np.diff(e).max(), wobble)
    assert e[-1] < e[0] - 20.0 * wobble


def test_riemann_shock_on_stoker_half_no_wider_than_the_viscosity():
    """Stoker h_r / h_l = 0.5 at dx = 0.1 m, t = 6 s (the extremes matrix's scene): the
    10 %-90 % width of the bore in dx (measured: 4.7 with the viscosity, 3.1 with the
    Riemann term) and its centre within a spacing of the exact shock."""
    st = stoker_state(1.0, 0.5, G)
    out = {}
    for diss in ("artificial_viscosity", "riemann"):
        sc = _dambreak(0.5, dx=0.1, t=6.0)
        sc["numerics"] = {"dx": 0.1, "dissipation": diss}
        r = run_scene(Scene.model_validate(sc), progress=False)
        w, xc = shock_width(r.particle_array("x")[:, -1], r.particle_array("h")[:, -1],
                            st["h_m"], 0.5)
        out[diss] = w / 0.1, xc
    exact = 50.0 + st["shock_speed"] * 6.0
    w_v, x_v = out["artificial_viscosity"]
    w_r, x_r = out["riemann"]
    assert w_r <= w_v, (w_r, w_v)
    assert abs(x_r - exact) <= 0.1 and math.isfinite(w_r), (x_r, exact)


def test_the_slopes_scratch_field_has_the_riemann_components():
    """The pair loop takes its Riemann slopes from the scratch bundle (no array made per
    step): the field has the components the slopes need, in a line and a plane."""
    from pipeline.sph.riemann import SLOPE_COMPONENTS
    from pipeline.sph.state import allocate_scratch

    for ndim in (1, 2):
        assert allocate_scratch(10, ndim, 1).slopes.shape == (10, SLOPE_COMPONENTS)

"""Goutal-Maurel transcritical flow with a jump and the pulsed tracer (paper case 4)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from pipeline.exact import (
    bump_bed,
    critical_depth,
    goutal_maurel,
    goutal_maurel_jump,
    pulsed_tracer,
    travel_time,
)

Q, H_OUT, G = 0.18, 0.33, 9.81
HC = (Q * Q / G) ** (1.0 / 3.0)


def head(h, x):
    return Q * Q / (2 * G * h * h) + h + bump_bed(x)


def momentum(h):
    return Q * Q / (G * h) + 0.5 * h * h


@pytest.fixture(scope="module")
def xs():
    return goutal_maurel_jump(Q, H_OUT, G)


@pytest.fixture(scope="module")
def grid():
    x = np.linspace(0.0, 25.0, 2501)
    h, u = goutal_maurel(x, Q, H_OUT, G)
    return x, h, u


def test_jump_position(xs):
    assert 11.5 <= xs <= 12.0
    assert xs == pytest.approx(11.6656, abs=1e-4)


def test_bernoulli_constant_on_each_branch(grid, xs):
    x, h, _ = grid
    e_up = 1.5 * HC + 0.2
    e_down = Q * Q / (2 * G * H_OUT**2) + H_OUT
    up = x < xs
    np.testing.assert_allclose(head(h[up], x[up]), e_up, rtol=0, atol=1e-14)
    np.testing.assert_allclose(head(h[~up], x[~up]), e_down, rtol=0, atol=1e-14)
    # flow regimes: subcritical, supercritical between crest and jump, subcritical
    fr = (Q / h) / np.sqrt(G * h)
    assert np.all(fr[x < 10.0] < 1.0)
    assert np.all(fr[(x > 10.0) & (x < xs)] > 1.0)
    assert np.all(fr[x >= xs] < 1.0)


def test_critical_at_crest(grid):
    h_crest, u_crest = goutal_maurel(10.0, Q, H_OUT, G)
    assert h_crest == HC == critical_depth(Q, G)
    assert u_crest / math.sqrt(G * h_crest) == pytest.approx(1.0, rel=1e-14)
    # continuous through the crest (smooth transcritical branch)
    for d in (1e-3, 1e-6):
        hl, _ = goutal_maurel(10.0 - d)
        hr, _ = goutal_maurel(10.0 + d)
        assert hl > HC > hr
        assert abs(hl - HC) < 0.2 * d + 1e-7 and abs(hr - HC) < 0.2 * d + 1e-7


def test_conjugate_depths_at_jump(xs):
    h1, u1 = goutal_maurel(np.nextafter(xs, 0.0))
    h2, _ = goutal_maurel(xs)
    assert h1 < HC < h2
    assert abs(momentum(h1) - momentum(h2)) < 1e-10
    fr1 = u1 / math.sqrt(G * h1)
    assert h2 / h1 == pytest.approx((math.sqrt(1 + 8 * fr1**2) - 1) / 2, rel=1e-9)


def test_discharge_and_outlet(grid):
    x, h, u = grid
    np.testing.assert_allclose(h * u, Q, rtol=1e-15)
    assert h[-1] == pytest.approx(H_OUT, rel=1e-14)
    np.testing.assert_allclose(h[x >= 12.0], H_OUT, rtol=1e-14)
    # inflow: flat upstream reach, u(0) = 0.435 m/s as in the paper
    np.testing.assert_allclose(h[x <= 8.0], h[0], rtol=1e-14)
    assert u[0] == pytest.approx(0.435, abs=1e-3)
    assert h[0] == pytest.approx(0.41374, abs=1e-5)
    assert np.all(np.isfinite(h)) and np.all(h > 0)


def test_generic_bed_path_matches_default(xs):
    # a callable bed takes the generic path (crest located numerically)
    x = np.linspace(0.0, 25.0, 101)
    h_gen, _ = goutal_maurel(x, bed=lambda z: bump_bed(z))
    h_def, _ = goutal_maurel(x)
    np.testing.assert_allclose(h_gen, h_def, atol=1e-7)
    assert goutal_maurel_jump(bed=lambda z: bump_bed(z)) == pytest.approx(xs, abs=1e-7)


def test_the_outlet_chooses_the_regime():
    """The other two steady regimes (SWASHES 3.1.1, 3.1.2) instead of an error: q = 1 m^2/s
    (h_c = 0.467 m) with an outlet below h_c, ones too low for a jump inside the channel, one
    with a jump, and one that drowns the crest (E_down - b_max >= 3/2 h_c: h_out = 1 m) (tests/test_bump_regimes.py checks their profiles)."""
    from pipeline.exact.bump import bump_regime

    assert bump_regime(1.0, h_out=0.1) == "transcritical"      # below critical depth
    assert bump_regime(1.0, h_out=0.2) == "transcritical"      # the jump would lie beyond
    assert bump_regime(1.0, h_out=0.5) == "transcritical"      # the jump would lie beyond
    assert bump_regime(1.0, h_out=0.8) == "jump"
    assert bump_regime(1.0, h_out=1.0) == "subcritical"        # drowned crest
    assert bump_regime(1.0, h_out=None) == "transcritical"     # a supercritical outflow
    assert goutal_maurel_jump(1.0, h_out=1.0) == float("inf")


def test_travel_time(grid, xs):
    x, h, _ = grid
    tau = travel_time(x)
    assert tau[0] == 0.0
    assert np.all(np.diff(tau) > 0.0)
    # flat upstream reach: tau = x h0 / q exactly
    np.testing.assert_allclose(tau[x <= 8.0], x[x <= 8.0] * h[0] / Q, rtol=1e-13)
    # tau' = 1/u away from the jump
    for x0 in (3.0, 8.7, 9.99, 10.5, 11.2, 11.9, 20.0):
        d = 1e-4
        deriv = (travel_time(x0 + d) - travel_time(x0 - d)) / (2 * d)
        assert deriv == pytest.approx(1.0 / goutal_maurel(x0)[1], rel=1e-7)
    # total against adaptive quadrature per smooth piece
    pieces = [(0, 8), (8, 10), (10, xs), (xs, 12), (12, 25)]
    tot = sum(quad(lambda z: goutal_maurel(z)[0] / Q, a, b, epsabs=1e-13, epsrel=1e-13,
                   limit=200)[0] for a, b in pieces)
    assert tau[-1] == pytest.approx(tot, rel=1e-11)
    # order of the query points does not matter; shapes are kept
    perm = np.random.default_rng(0).permutation(x.size)
    np.testing.assert_array_equal(travel_time(x[perm]), tau[perm])
    assert travel_time(5.0).shape == ()
    assert travel_time(x.reshape(41, 61)).shape == (41, 61)


def test_pulsed_tracer_simple():
    tau = lambda z: np.asarray(z) / 2.0  # noqa: E731  (u = 2 m/s)
    # at the inlet C = C_in(t)
    t = np.array([0.0, 1.0, 3.0, 3.5, 9.9, 10.0, 12.0, 13.0, 13.01, 194.0, 193.0])
    c = np.array([pulsed_tracer(0.0, tt, tau) for tt in t])
    np.testing.assert_array_equal(c, [1, 1, 1, 0, 0, 1, 1, 1, 0, 0, 1])
    # downstream: delayed by tau; not yet reached -> 0
    x = np.array([0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 20.0])  # tau = 0, 1, 2, 3, 4, 5, 10
    np.testing.assert_array_equal(pulsed_tracer(x, 4.5, tau), [0, 0, 1, 1, 1, 0, 0])
    np.testing.assert_array_equal(pulsed_tracer(x, 10.5, tau, c_in=2.0), [2, 0, 0, 0, 0, 0, 2])
    np.testing.assert_array_equal(pulsed_tracer(x, 3.0, tau, period=4.0, width=1.0),
                                  [0, 0, 1, 1, 0, 0, 0])


def test_pulsed_tracer_case4():
    x = np.linspace(0.0, 25.0, 2501)
    tau = travel_time(x)
    c = pulsed_tracer(x, 194.0, travel_time)
    # 194 s: the inlet is between pulses (194 mod 10 = 4 > 3)
    assert c[0] == 0.0
    s = 194.0 - tau
    np.testing.assert_array_equal(c, np.where(np.mod(s, 10.0) <= 3.0, 1.0, 0.0))
    # pulses present: every point of the channel has been reached (tau < 194)
    assert tau[-1] < 194.0 and 0.0 < c.mean() < 1.0

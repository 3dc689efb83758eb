"""Tests of the analytic dam-break solutions in ``pipeline.exact``."""
import math

import numpy as np
import pytest

from pipeline.exact import (
    ritter,
    ritter_front,
    ritter_wetted_region,
    stoker,
    stoker_contact,
    stoker_state,
    stoker_tracer,
)

G = 9.81


def _trapz(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


# ---------------------------------------------------------------------------
# Ritter
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("h0,x0,t", [(1.0, 0.0, 1.0), (0.5, 2.0, 3.0), (2.0, -1.0, 0.25)])
def test_ritter_mass_conservation(h0, x0, t):
    c0 = math.sqrt(G * h0)
    L = 3.0 * c0 * t + 1.0  # wider than the disturbed region on both sides
    x = np.linspace(x0 - L, x0 + L, 400_001)
    h, _ = ritter(x, t, h0=h0, x0=x0)
    volume = _trapz(h, x)
    assert volume == pytest.approx(h0 * L, rel=1e-6)


def test_ritter_continuity_at_fan_edges():
    h0, x0, t = 1.0, 0.5, 2.0
    lo, hi = ritter_wetted_region(t, h0=h0, x0=x0)
    c0 = math.sqrt(G * h0)
    assert lo == pytest.approx(x0 - c0 * t)
    assert hi == pytest.approx(x0 + 2.0 * c0 * t)
    eps = 1e-9
    h, u = ritter(np.array([lo - eps, lo + eps, hi - eps, hi + eps]), t, h0=h0, x0=x0)
    assert h[0] == h0 and h[1] == pytest.approx(h0, abs=1e-8)
    assert u[0] == 0.0 and u[1] == pytest.approx(0.0, abs=1e-8)
    assert h[2] == pytest.approx(0.0, abs=1e-15) and h[3] == 0.0
    # velocity at the front tends to 2 c0 (then 0 by convention on dry bed)
    assert u[2] == pytest.approx(2.0 * c0, rel=1e-8) and u[3] == 0.0
    # whole profile: no jumps anywhere (max increment shrinks with dx)
    x = np.linspace(x0 - 20, x0 + 20, 200_001)
    hh, _ = ritter(x, t, h0=h0, x0=x0)
    assert np.max(np.abs(np.diff(hh))) < 1e-3


@pytest.mark.parametrize("t", [0.1, 1.0, 5.0])
def test_ritter_front_position(t):
    h0, x0 = 0.8, 1.0
    xf = ritter_front(t, h0=h0, x0=x0)
    assert xf == pytest.approx(x0 + 2.0 * math.sqrt(G * h0) * t, rel=1e-14)
    h, _ = ritter(np.array([xf * (1 - 1e-6) - 1e-6, xf + 1e-6]), t, h0=h0, x0=x0)
    assert h[0] > 0.0 and h[1] == 0.0


def test_ritter_characteristic_invariant_in_fan():
    h0, x0, t = 1.3, 0.0, 1.7
    c0 = math.sqrt(G * h0)
    lo, hi = ritter_wetted_region(t, h0=h0, x0=x0)
    x = np.linspace(lo, hi, 1001)[1:-1]
    h, u = ritter(x, t, h0=h0, x0=x0)
    np.testing.assert_allclose(u + 2.0 * np.sqrt(G * h), 2.0 * c0, rtol=1e-12)
    # and the fan is a simple wave: u - c = xi (characteristic speed)
    np.testing.assert_allclose(u - np.sqrt(G * h), (x - x0) / t, atol=1e-12)


def test_ritter_initial_state_and_shapes():
    h, u = ritter(np.array([-1.0, 0.0, 1.0]), 0.0, h0=2.0)
    np.testing.assert_array_equal(h, [2.0, 2.0, 0.0])
    np.testing.assert_array_equal(u, 0.0)
    hs, us = ritter(0.3, 1.0)
    assert isinstance(hs, np.ndarray) and hs.shape == () and hs.dtype == float
    assert isinstance(us, np.ndarray) and us.dtype == float
    hi, _ = ritter([1, 2, 3], 1.0)  # integer input -> float output
    assert hi.dtype == float
    with pytest.raises(ValueError):
        ritter(0.0, -1.0)
    with pytest.raises(ValueError):
        ritter(0.0, 1.0, h0=0.0)


# ---------------------------------------------------------------------------
# Stoker
# ---------------------------------------------------------------------------

CASES = [(1.0, 0.2), (10.0, 1.0), (1.0, 0.5), (0.005, 0.001), (3.0, 1e-4)]


@pytest.mark.parametrize("h_left,h_right", CASES)
def test_stoker_rankine_hugoniot(h_left, h_right):
    st = stoker_state(h_left, h_right)
    hm, um, s = st["h_m"], st["u_m"], st["shock_speed"]
    scale_mass = hm * abs(um) + s * hm
    assert abs(s * (hm - h_right) - hm * um) <= 1e-10 * scale_mass
    lhs = s * hm * um
    rhs = hm * um**2 + 0.5 * G * (hm**2 - h_right**2)
    assert abs(lhs - rhs) <= 1e-10 * max(abs(lhs), abs(rhs))


@pytest.mark.parametrize("h_left,h_right", CASES)
def test_stoker_riemann_invariant(h_left, h_right):
    st = stoker_state(h_left, h_right)
    c_left = math.sqrt(G * h_left)
    assert st["c_m"] == pytest.approx(math.sqrt(G * st["h_m"]), rel=1e-14)
    assert abs(st["u_m"] + 2.0 * st["c_m"] - 2.0 * c_left) <= 1e-10 * c_left


@pytest.mark.parametrize("h_left,h_right", CASES)
def test_stoker_swashes_polynomial(h_left, h_right):
    """Independent check: the c_m equation as written in SWASHES (eq. 4.1.1)."""
    cm = stoker_state(h_left, h_right)["c_m"]
    c_left = math.sqrt(G * h_left)
    res = -8.0 * G * h_right * cm**2 * (c_left - cm) ** 2 + (cm**2 - G * h_right) ** 2 * (
        cm**2 + G * h_right
    )
    assert abs(res) <= 1e-10 * (cm**2 + G * h_right) ** 3


def test_stoker_reference_value():
    # SWASHES / Stoker classic: h_L = 1, h_R = 0.2 -> h_m ~ 0.5079
    st = stoker_state(1.0, 0.2, g=9.81)
    assert st["h_m"] == pytest.approx(0.5079, abs=1e-3)
    assert st["u_m"] == pytest.approx(1.800, abs=1e-3)
    assert st["shock_speed"] == pytest.approx(2.969, abs=1e-3)


@pytest.mark.parametrize("h_left,h_right,t", [(1.0, 0.2, 1.0), (10.0, 1.0, 0.7), (2.0, 0.01, 2.0)])
def test_stoker_mass_conservation(h_left, h_right, t):
    x0 = 0.3
    st = stoker_state(h_left, h_right)
    L = 1.5 * max(abs(st["head_speed"]), st["shock_speed"]) * t + 1.0
    x = np.linspace(x0 - L, x0 + L, 400_001)
    h, u = stoker(x, t, h_left, h_right, x0=x0)
    assert _trapz(h, x) == pytest.approx((h_left + h_right) * L, rel=1e-5)
    # momentum balance: d/dt int(hu) = g/2 (h_L^2 - h_R^2), int(hu)(0) = 0
    assert _trapz(h * u, x) == pytest.approx(0.5 * G * (h_left**2 - h_right**2) * t, rel=1e-5)


def test_stoker_profile_structure():
    h_left, h_right, x0, t = 1.0, 0.2, 0.0, 1.5
    st = stoker_state(h_left, h_right)
    c_left = math.sqrt(G * h_left)
    assert st["head_speed"] == pytest.approx(-c_left)
    assert st["tail_speed"] == pytest.approx(st["u_m"] - st["c_m"])
    assert st["head_speed"] < st["tail_speed"] < st["u_m"] < st["shock_speed"]
    eps = 1e-9
    xh, xt, xs = (x0 + st[k] * t for k in ("head_speed", "tail_speed", "shock_speed"))
    h, u = stoker(np.array([xh - eps, xh + eps, xt - eps, xt + eps, xs - eps, xs + eps]),
                  t, h_left, h_right, x0=x0)
    assert h[0] == h_left and h[1] == pytest.approx(h_left, abs=1e-8)
    assert h[2] == pytest.approx(st["h_m"], abs=1e-8) and h[3] == pytest.approx(st["h_m"])
    assert u[2] == pytest.approx(st["u_m"], abs=1e-8) and u[3] == pytest.approx(st["u_m"])
    assert h[4] == pytest.approx(st["h_m"]) and h[5] == h_right
    assert u[4] == pytest.approx(st["u_m"]) and u[5] == 0.0
    # fan formula and initial state
    x = np.linspace(xh, xt, 51)[1:-1]
    hf, uf = stoker(x, t, h_left, h_right, x0=x0)
    np.testing.assert_allclose(hf, (2 * c_left - x / t) ** 2 / (9 * G), rtol=1e-13)
    np.testing.assert_allclose(uf, 2.0 / 3.0 * (x / t + c_left), rtol=1e-13)
    h0, u0 = stoker(np.array([-1.0, 0.0, 1.0]), 0.0, h_left, h_right)
    np.testing.assert_array_equal(h0, [h_left, h_left, h_right])
    np.testing.assert_array_equal(u0, 0.0)


def test_stoker_tends_to_ritter():
    h_left = 1.0
    c_left = math.sqrt(G * h_left)
    ratios = [1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12]
    states = [stoker_state(h_left, r * h_left) for r in ratios]
    hm = np.array([s["h_m"] for s in states])
    sp = np.array([s["shock_speed"] for s in states])
    assert np.all(np.diff(hm) < 0) and np.all(np.diff(sp) > 0)
    assert np.all(sp < 2 * c_left)
    assert hm[-1] < 1e-3 * h_left
    assert sp[-1] == pytest.approx(2 * c_left, rel=0.05)
    # profile converges to Ritter in L1
    t = 1.0
    x = np.linspace(-5, 10, 30_001)
    hr, _ = ritter(x, t, h0=h_left)
    errs = [_trapz(np.abs(stoker(x, t, h_left, r)[0] - hr), x) for r in (1e-2, 1e-4, 1e-8)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 2e-3
    # exact limit h_right = 0 is Ritter
    hs0, us0 = stoker(x, t, h_left, 0.0)
    np.testing.assert_array_equal(hs0, hr)
    assert stoker_state(h_left, 0.0)["shock_speed"] == pytest.approx(2 * c_left)


@pytest.mark.parametrize("g", [9.81, 1.0])
def test_stoker_root_finder_wide_range(g):
    for h_left in (0.01, 1.0, 50.0):
        c_left = math.sqrt(g * h_left)
        for ratio in np.concatenate([np.logspace(-6, math.log10(0.99), 40), [0.999999]]):
            h_right = ratio * h_left
            st = stoker_state(h_left, h_right, g=g)
            hm, um, cm, s = st["h_m"], st["u_m"], st["c_m"], st["shock_speed"]
            assert h_right < hm < h_left
            assert 0.0 < um < s
            assert st["head_speed"] < st["tail_speed"] < um
            assert abs(um + 2 * cm - 2 * c_left) <= 1e-10 * c_left
            assert abs(s * (hm - h_right) - hm * um) <= 1e-10 * s * hm
            # shock faster than downstream gravity waves, slower than c_m + u_m (Lax)
            assert math.sqrt(g * h_right) < s < um + cm


def test_stoker_invalid_inputs():
    for hl, hr in [(1.0, 1.0), (0.2, 1.0), (1.0, -0.1), (float("nan"), 0.1)]:
        with pytest.raises(ValueError):
            stoker_state(hl, hr)
    with pytest.raises(ValueError):
        stoker(0.0, -0.5, 1.0, 0.5)


# ---------------------------------------------------------------------------
# Tracer
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("h_left,h_right,x0,t", [(1.0, 0.2, 0.0, 1.0), (10.0, 1.0, -2.0, 0.4)])
def test_stoker_tracer_contact(h_left, h_right, x0, t):
    st = stoker_state(h_left, h_right)
    xc = stoker_contact(t, h_left, h_right, x0=x0)
    assert xc == pytest.approx(x0 + st["u_m"] * t, rel=1e-14)
    # contact lies in the middle state
    assert x0 + st["tail_speed"] * t < xc < x0 + st["shock_speed"] * t
    x = np.array([x0 - 100.0, x0, xc - 1e-9, xc + 1e-9, x0 + st["shock_speed"] * t + 1.0])
    C = stoker_tracer(x, t, 5.0, 1.0, x0=x0, h_left=h_left, h_right=h_right)
    assert C.dtype == float
    np.testing.assert_array_equal(C, [5.0, 5.0, 5.0, 1.0, 1.0])
    # the contact moves with the fluid: the water left of it is the initial left volume
    L = 1.5 * abs(st["head_speed"]) * t + 1.0
    xl = np.linspace(x0 - L, xc, 200_001)
    assert _trapz(stoker(xl, t, h_left, h_right, x0=x0)[0], xl) == pytest.approx(
        h_left * L, rel=1e-6
    )


def test_stoker_tracer_initial_and_scalar():
    C0 = stoker_tracer(np.array([-1.0, 0.0, 1.0]), 0.0, 2.0, 0.0, h_left=1.0, h_right=0.5)
    np.testing.assert_array_equal(C0, [2.0, 2.0, 0.0])
    c = stoker_tracer(1.0, 1.0, 1.0, 0.0, h_left=1.0, h_right=0.2)
    assert c.shape == () and float(c) == 1.0  # contact at ~1.8 m after 1 s

"""Analytic advection-diffusion solutions of paper cases 1 and 2 (pipeline.exact.advection)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.sparse import diags, identity
from scipy.sparse.linalg import splu

from pipeline.exact import half_line_slug, ogata_banks, peclet, tophat, unit_step

U = 0.5
T_OUT = 9600.0


# ---------------------------------------------------------------------------
# Case 1: top hat
# ---------------------------------------------------------------------------


def test_tophat_exact_shift_without_diffusion():
    x = np.arange(0.0, 10000.0 + 1.0, 1.0)
    for t in (0.0, 4000.0, 8000.0, 12000.0):
        c = tophat(x, t, U, 2700.0, 3300.0)
        expected = np.where(np.abs(x - 3000.0 - U * t) <= 300.0, 1.0, 0.0)
        np.testing.assert_array_equal(c, expected)
    # just inside / outside the shifted edges, and a negative velocity
    assert tophat(4700.0 + 1e-9, 4000.0, U, 2700.0, 3300.0) == 1.0
    assert tophat(4700.0 - 1e-6, 4000.0, U, 2700.0, 3300.0) == 0.0
    assert tophat(5300.0 + 1e-6, 4000.0, U, 2700.0, 3300.0) == 0.0
    assert tophat(-1000.0, 4000.0, -1.0, 2700.0, 3300.0, c_in=2.5) == 2.5
    assert tophat(-1301.0, 4000.0, -1.0, 2700.0, 3300.0, c_in=2.5) == 0.0
    assert tophat(np.array(1.0), 0.0, U, 0.0, 2.0).shape == ()


@pytest.mark.parametrize("du", [1e-3, 2.0, 50.0, 1e4])
def test_tophat_mass_conserved_with_diffusion(du):
    t = 4000.0
    s = math.sqrt(4 * du * t)
    centre = 3000.0 + U * t
    half = 300.0 + 12.0 * s
    x = np.linspace(centre - half, centre + half, 400001)
    c = tophat(x, t, U, 2700.0, 3300.0, c_in=0.7, Du=du)
    mass = np.trapezoid(c, x) if hasattr(np, "trapezoid") else np.trapz(c, x)
    assert mass == pytest.approx(0.7 * 600.0, rel=1e-7)
    assert c.min() >= 0.0 and c.max() <= 0.7 + 1e-15
    # symmetric about the advected centre
    np.testing.assert_allclose(c, c[::-1], atol=1e-13)
    # t = 0 gives the initial hat even with Du > 0
    np.testing.assert_array_equal(tophat([2699.0, 3000.0, 3301.0], 0.0, U, 2700.0, 3300.0, Du=du),
                                  [0.0, 1.0, 0.0])


def test_tophat_satisfies_pde():
    du, t = 50.0, 4000.0
    x = np.linspace(4000.0, 6000.0, 41)
    dt, dx = 1e-1, 1e-1
    c_t = (tophat(x, t + dt, U, 2700, 3300, Du=du) - tophat(x, t - dt, U, 2700, 3300, Du=du)) / (2 * dt)
    cp, c0, cm = (tophat(x + k * dx, t, U, 2700, 3300, Du=du) for k in (1, 0, -1))
    res = c_t + U * (cp - cm) / (2 * dx) - du * (cp - 2 * c0 + cm) / dx**2
    assert np.abs(res).max() < 1e-7  # terms are ~1e-3; FD roundoff ~1e-16/dx^2 ~ 1e-14 .. 1e-8


def test_tophat_tail_accuracy():
    # far tail: erfc differences keep relative accuracy (plain erf would give 0)
    c = tophat(3300.0 + 20.0 * 10.0, 1.0, 0.0, 2700.0, 3300.0, Du=25.0)  # s = 10 m
    assert c == pytest.approx(0.5 * math.erfc(20.0), rel=1e-12)
    assert 0.0 < c < 1e-100


# ---------------------------------------------------------------------------
# Case 2: half line -- Green's function, boundary, overflow
# ---------------------------------------------------------------------------


def _green(x, xi, t, u, du):
    """Half-line Dirichlet Green's function of C_t + u C_x = Du C_xx (module docstring)."""
    four = 4 * du * t
    return (np.exp(-(x - xi - u * t) ** 2 / four)
            - np.exp(-u * xi / du) * np.exp(-(x + xi - u * t) ** 2 / four)) / np.sqrt(math.pi * four)


def test_green_function_vanishes_at_boundary_and_solves_pde():
    u, du = 0.5, 20.0
    for xi in (1.0, 50.0, 300.0):
        for t in (10.0, 200.0, 1000.0):
            assert abs(_green(0.0, xi, t, u, du)) < 1e-16 * max(1.0, _green(xi, xi, t, u, du))
    x = np.linspace(5.0, 800.0, 30)
    xi, t, d = 100.0, 300.0, 1e-2
    g_t = (_green(x, xi, t + d, u, du) - _green(x, xi, t - d, u, du)) / (2 * d)
    gp, g0, gm = (_green(x + k * d, xi, t, u, du) for k in (1, 0, -1))
    res = g_t + u * (gp - gm) / (2 * d) - du * (gp - 2 * g0 + gm) / d**2
    assert np.abs(res).max() < 1e-8 * np.abs(g_t).max() + 1e-9


@pytest.mark.parametrize("x0,t,u,du,a,b", [
    (50.0, 100.0, 0.5, 20.0, 0.0, 200.0),
    (300.0, 200.0, 0.5, 50.0, 30.0, 200.0),
    (10.0, 50.0, 0.1, 5.0, 0.0, 200.0),
    (900.0, 9600.0, 0.5, 2.0, 0.0, 1000.0),
])
def test_slug_closed_form_matches_green_quadrature(x0, t, u, du, a, b):
    num, _ = quad(lambda xi: _green(x0, xi, t, u, du), a, b, limit=400, epsabs=1e-14, epsrel=1e-12)
    assert half_line_slug(x0, t, u, du, (a, b)) == pytest.approx(num, rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("du", [2.0, 50.0])
def test_unit_step_finite_bounded_no_overflow(du):
    x = np.linspace(0.0, 20000.0, 20001)
    for t in (1.0, 200.0, T_OUT, 40000.0):
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            c = unit_step(x, t, U, du)
        assert np.all(np.isfinite(c))
        assert c.min() >= 0.0 and c.max() <= 1.0 + 1e-14
        assert c[0] == 1.0
    # tiny Du: u x / Du ~ 1e9, still no overflow
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        c = unit_step(x, T_OUT, U, 1e-5)
    assert np.all(np.isfinite(c)) and c[0] == 1.0


def test_unit_step_boundary_value_and_decomposition():
    for du in (0.5, 2.0, 50.0):
        for t in (10.0, 1000.0, T_OUT):
            assert unit_step(0.0, t, U, du, c_boundary=0.8, c_slug=0.3) == 0.8
            assert ogata_banks(0.0, t, U, du) == pytest.approx(1.0, abs=1e-15)
            assert half_line_slug(0.0, t, U, du) == pytest.approx(0.0, abs=1e-15)
            x = np.array([1.0, 100.0, 3000.0])
            np.testing.assert_allclose(
                unit_step(x, t, U, du, c_boundary=0.8, c_slug=0.3),
                ogata_banks(x, t, U, du, 0.8) + half_line_slug(x, t, U, du, c_slug=0.3), rtol=1e-15)
    # t = 0: the initial slug (paper: C = 1 on [0, 1000])
    np.testing.assert_array_equal(unit_step([0.0, 999.0, 1000.0, 1001.0], 0.0, U, 2.0), [1, 1, 1, 0])


def test_unit_step_pure_advection():
    x = np.array([0.0, 100.0, 4799.0, 4800.0, 5000.0, 5799.0, 5800.0, 5800.5, 19000.0])
    np.testing.assert_array_equal(unit_step(x, T_OUT, U, 0.0), [1, 1, 1, 1, 1, 1, 1, 0, 0])
    # distinct boundary and slug values: boundary fluid on [0, ut), slug on [ut, 1000 + ut]
    np.testing.assert_array_equal(unit_step(x, T_OUT, U, 0.0, c_boundary=0.2, c_slug=0.9),
                                  [0.2, 0.2, 0.2, 0.9, 0.9, 0.9, 0.9, 0, 0])


def test_unit_step_small_du_limit():
    x = np.linspace(0.0, 20000.0, 4001)
    t = T_OUT
    exact0 = unit_step(x, t, U, 0.0)
    for du in (1e-4, 1e-2, 2.0, 50.0):
        s = math.sqrt(4 * du * t)
        away = np.abs(x - (1000.0 + U * t)) > 10.0 * s
        c = unit_step(x, t, U, du)
        np.testing.assert_allclose(c[away], exact0[away], atol=1e-30)
    # the front itself: C = 1/2 at x = 1000 + u t to O(exp(-(u t)^2/(Du t))) for small Du
    assert unit_step(1000.0 + U * t, t, U, 1e-2) == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(ValueError):
        unit_step(x, t, U, -1.0)
    with pytest.raises(ValueError):
        unit_step(x, t, 0.0, 2.0)


def test_unit_step_satisfies_pde():
    for du in (2.0, 50.0):
        x = np.linspace(4000.0, 7000.0, 31)
        d = 0.05
        f = lambda xx, tt: unit_step(xx, tt, U, du)  # noqa: E731
        c_t = (f(x, T_OUT + d) - f(x, T_OUT - d)) / (2 * d)
        cp, c0, cm = f(x + d, T_OUT), f(x, T_OUT), f(x - d, T_OUT)
        res = c_t + U * (cp - cm) / (2 * d) - du * (cp - 2 * c0 + cm) / d**2
        assert np.abs(res).max() < 1e-6  # c_t ~ 1e-3 at the front; roundoff ~1e-16 du / d^2


def test_peclet():
    assert peclet(0.5, 200.0, 0.0) == math.inf
    assert peclet(0.5, 200.0, 2.0) == 50.0
    assert peclet(0.5, 200.0, 50.0) == 2.0
    np.testing.assert_array_equal(peclet(0.5, 200.0, [0.0, 2.0]), [np.inf, 50.0])
    with pytest.raises(ValueError):
        peclet(0.5, 200.0, -1.0)


# ---------------------------------------------------------------------------
# Case 2 against an independent fine finite-difference solve
# ---------------------------------------------------------------------------


def _crank_nicolson(du, dx, dt, length, t_end=T_OUT, u=U, c_boundary=1.0, c_slug=1.0):
    """C_t + u C_x = Du C_xx on [0, length]: central differences, Crank-Nicolson.

    C(0, t) = c_boundary, C(length, t) = 0, C(x, 0) = c_slug on [0, 1000]
    (c_slug/2 on a node at x = 1000). Rannacher start (4 backward-Euler half steps) damps the
    CN-undamped high modes of the discontinuous initial data. Second order
    in dx and dt; no upwinding, so no numerical diffusion ~ u dx / 2.
    """
    n = int(round(length / dx))
    x = np.linspace(0.0, length, n + 1)
    c = np.where(x < 1000.0, c_slug, 0.0)
    c[np.isclose(x, 1000.0)] = 0.5 * c_slug
    lo = du / dx**2 + u / (2 * dx)  # coefficient of c_{i-1}
    mid = -2 * du / dx**2
    up = du / dx**2 - u / (2 * dx)  # coefficient of c_{i+1}
    m = n - 1
    a_op = diags([np.full(m - 1, lo), np.full(m, mid), np.full(m - 1, up)], [-1, 0, 1], format="csc")
    eye = identity(m, format="csc")
    bc = np.zeros(m)
    bc[0] = lo * c_boundary  # C(length) = 0 adds nothing

    def stepper(theta, h):
        lu = splu((eye - theta * h * a_op).tocsc())
        rhs_op = (eye + (1 - theta) * h * a_op).tocsr()
        return lambda ci: lu.solve(rhs_op @ ci + h * bc)

    be = stepper(1.0, dt / 2)
    cn = stepper(0.5, dt)
    ci = c[1:-1]
    for _ in range(4):
        ci = be(ci)
    for _ in range(int(round((t_end - 2 * dt) / dt))):
        ci = cn(ci)
    c[1:-1] = ci
    c[0], c[-1] = c_boundary, 0.0
    return x, c


# (Du, length, t_end, c_slug, coarse (dx, dt), fine (dx, dt), tolerance on
# the fine-grid error). The domains end where the exact solution is < 1e-40
# (Du = 2, t = 9600: erfc(15) at x = 10000; Du = 50: erfc(10) at 20000), so
# the outlet C = 0 is exact for the half-line solution.
# Tolerances: the scheme is second order, so the fine-grid error is about a
# third of |FD_coarse - FD_fine| (Richardson). With dx = 5 m against the
# Du = 2 front width sqrt(4 Du t) = 277 m that is ~1.1e-3 (measured
# 1.08e-3); with dx = 10 m against the Du = 50 width 1386 m, ~3.5e-5
# (measured 3.47e-5). The bounds allow about twice that, and the
# coarse/fine ratio must be ~4: a wrong exact solution would stall the error
# at its own discrepancy instead.
# At t = 9600 the boundary (image) terms are below 1e-6 (u t / sqrt(4 Du t)
# >= 3.5), and for c_slug = c_boundary they nearly cancel anyway; the
# early-time case (t = 400 s, c_slug = 0.4, a jump at x = 0 in the initial
# data) is where they matter: dropping them costs 0.11 there, against a
# measured FD error of 2.7e-5 at dx = 5 m.
FD_CASES = [
    (2.0, 10000.0, T_OUT, 1.0, (10.0, 4.0), (5.0, 2.0), 2.2e-3),
    (50.0, 20000.0, T_OUT, 1.0, (20.0, 8.0), (10.0, 4.0), 7e-5),
    (50.0, 5000.0, 400.0, 0.4, (10.0, 2.0), (5.0, 1.0), 6e-5),
]


@pytest.mark.parametrize("du,length,t_end,c_slug,coarse,fine,tol", FD_CASES)
def test_unit_step_matches_fine_crank_nicolson(du, length, t_end, c_slug, coarse, fine, tol):
    errs = []
    for dx, dt in (coarse, fine):
        x, c = _crank_nicolson(du, dx, dt, length, t_end=t_end, c_slug=c_slug)
        errs.append(np.abs(c - unit_step(x, t_end, U, du, c_slug=c_slug)).max())
    e_coarse, e_fine = errs
    assert e_fine < tol, errs
    assert 3.5 < e_coarse / e_fine < 4.5, errs

"""The two exact solutions of ``pipeline.exact.sloshing`` satisfy their equations."""
import math

import numpy as np
import pytest

from pipeline.exact.sloshing import (thacker_bed, thacker_omega, thacker_planar,
                                     thacker_shorelines, wall_bore)

G = 9.81
TH = dict(h0=1.0, a=10.0, amplitude=0.5, xc=15.0)


def test_thacker_satisfies_the_shallow_water_equations():
    """Finite differences of h and h u in x and t: continuity and momentum residuals at the
    level of the differencing error, inside the wet region."""
    x = np.linspace(8.0, 22.0, 141)
    e = 1e-5
    for t in (0.3, 2.0, 5.1):
        h, u = thacker_planar(x, t, **TH)
        hp, up = thacker_planar(x, t + e, **TH)
        hm, um = thacker_planar(x, t - e, **TH)
        wet = h > 0.05
        h_t = (hp - hm) / (2 * e)
        hu_x = np.gradient(h * u, x)
        eta_x = np.gradient(h + thacker_bed(x, TH["h0"], TH["a"], TH["xc"]), x)
        u_t = (up - um) / (2 * e)
        assert np.max(np.abs(h_t + hu_x)[wet][2:-2]) < 1e-6
        assert np.max(np.abs(u_t + u * np.gradient(u, x) + G * eta_x)[wet][2:-2]) < 1e-6


def test_thacker_shorelines_are_where_the_depth_vanishes_and_volume_is_kept():
    x = np.linspace(0.0, 30.0, 300_001)
    w = thacker_omega(TH["h0"], TH["a"])
    v0 = None
    for t in np.linspace(0.0, 2 * math.pi / w, 7):
        lo, hi = thacker_shorelines(t, **TH)
        h, _ = thacker_planar(np.array([lo - 1e-6, lo + 1e-3, hi - 1e-3, hi + 1e-6]), t, **TH)
        assert h[0] == 0.0 and h[1] > 0.0 and h[2] > 0.0 and h[3] == 0.0
        hv, _ = thacker_planar(x, t, **TH)
        v = hv.sum() * (x[1] - x[0])
        v0 = v if v0 is None else v0
        assert v == pytest.approx(v0, rel=1e-6)


def test_wall_bore_conserves_mass_and_momentum():
    for h0, u0 in ((1.0, 1.0), (0.5, 3.0), (2.0, 0.1)):
        h1, s = wall_bore(h0, u0)
        assert s < 0 and h1 > h0
        assert s * (h1 - h0) == pytest.approx(-h0 * u0, rel=1e-12)
        assert s * (-h0 * u0) == pytest.approx(0.5 * G * h1 ** 2 - h0 * u0 ** 2 - 0.5 * G * h0 ** 2,
                                               rel=1e-10)
    with pytest.raises(ValueError):
        wall_bore(1.0, -1.0)


TH2 = dict(h0=0.2, a=2.0, amplitude=0.3, xc=3.0, yc=3.0)


def test_thacker_2d_satisfies_the_shallow_water_equations():
    """Centred finite differences in x, y and t of h, h u, h v on a grid inside the wet disk:
    continuity and both momentum residuals at the level of the differencing error."""
    from pipeline.exact.sloshing import thacker_paraboloid_bed, thacker_planar_2d
    s = np.linspace(1.5, 4.5, 121)
    X, Y = np.meshgrid(s, s)
    ds, e = s[1] - s[0], 1e-5
    b = thacker_paraboloid_bed(X, Y, TH2["h0"], TH2["a"], TH2["xc"], TH2["yc"])
    for t in (0.4, 2.0, 5.3):
        h, u, v = thacker_planar_2d(X, Y, t, **TH2)
        hp, up, vp = thacker_planar_2d(X, Y, t + e, **TH2)
        hm, um, vm = thacker_planar_2d(X, Y, t - e, **TH2)
        wet = h > 0.02
        wet[:2], wet[-2:], wet[:, :2], wet[:, -2:] = False, False, False, False
        assert wet.sum() > 1000
        d_y, d_x = (lambda f: np.gradient(f, ds, axis=0)), (lambda f: np.gradient(f, ds, axis=1))
        cont = (hp - hm) / (2 * e) + d_x(h * u) + d_y(h * v)
        eta = h + b
        mom_x = (up - um) / (2 * e) + u * d_x(u) + v * d_y(u) + G * d_x(eta)
        mom_y = (vp - vm) / (2 * e) + u * d_x(v) + v * d_y(v) + G * d_y(eta)
        # the scale of each term: g |grad eta| ~ 0.06 m s-2, |h_t| ~ 0.05 m s-1
        assert np.max(np.abs(cont[wet])) < 1e-6
        assert np.max(np.abs(mom_x[wet])) < 1e-6 and np.max(np.abs(mom_y[wet])) < 1e-6


def test_thacker_2d_shoreline_is_the_circle_and_volume_is_kept():
    from pipeline.exact.sloshing import (thacker_planar, thacker_planar_2d,
                                         thacker_shoreline_2d)
    w = thacker_omega(TH2["h0"], TH2["a"])
    s = np.linspace(0.0, 6.0, 1201)
    X, Y = np.meshgrid(s, s)
    v0 = None
    for t in np.linspace(0.0, 2 * math.pi / w, 7):
        cx, cy, rad = thacker_shoreline_2d(t, **TH2)
        ang = np.linspace(0.0, 2 * math.pi, 13)
        for f, hv in ((1.0 - 1e-6, True), (1.0 + 1e-6, False)):
            px, py = cx + f * rad * np.cos(ang), cy + f * rad * np.sin(ang)
            h, _, _ = thacker_planar_2d(px, py, t, **TH2)
            assert np.all(h > 0.0) if hv else np.all(h == 0.0)
        # along y = yc the 2D solution is the 1D one over the same section of the bed
        h2, u2, _ = thacker_planar_2d(s, np.full_like(s, TH2["yc"]), t, **TH2)
        h1, u1 = thacker_planar(s, t, TH2["h0"], TH2["a"], TH2["amplitude"], TH2["xc"])
        assert np.allclose(h2, h1, atol=1e-14) and np.allclose(u2, u1, atol=1e-14)
        h, _, _ = thacker_planar_2d(X, Y, t, **TH2)
        vol = h.sum() * (s[1] - s[0]) ** 2
        v0 = vol if v0 is None else v0
        assert vol == pytest.approx(v0, rel=1e-4)

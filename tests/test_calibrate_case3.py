"""Paper case 3: exact 2D disk solution and the leading-edge Du fit."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.calibrate.case3 import (
    U_CASE3,
    calibrate_case3,
    du0_differences,
    threshold_study,
)
from pipeline.exact.disk import centre_concentration, disk_concentration, leading_edge

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "data" / "observations" / "case3_leading_edge.csv"
U = U_CASE3


def test_sharp_disk_at_t0_and_du0():
    x = np.array([199.0, 201.0, 250.0, 299.0, 301.0])
    for t, Du in ((0.0, 1e5), (0.0, 0.0)):
        np.testing.assert_array_equal(disk_concentration(x, 200.0, t, U, Du),
                                      [0, 1, 1, 1, 0])
    # Du = 0, moved by u t
    assert disk_concentration(250 + U * 100 + 49.0, 200.0, 100.0, U, 0.0) == 1.0
    assert disk_concentration(250 + U * 100 + 51.0, 200.0, 100.0, U, 0.0) == 0.0


def test_centre_value_and_symmetry():
    t, Du = 50.0, 20.0
    c = disk_concentration(250 + U * t, 200.0, t, U, Du)
    assert c == pytest.approx(centre_concentration(t, Du), rel=1e-10)
    a = disk_concentration(250 + U * t + 30.0, 200.0, t, U, Du)
    b = disk_concentration(250 + U * t, 230.0, t, U, Du)
    assert a == pytest.approx(b, rel=1e-12)


@pytest.mark.parametrize("Du,t", [(5.0, 50.0), (20.0, 120.0)])
def test_mass_conserved(Du, t):
    s = math.sqrt(2 * Du * t)
    L = 50.0 + 8 * s
    h = 1.0
    g = np.arange(-L, L + h, h)
    X, Y = np.meshgrid(250 + U * t + g, 200.0 + g)
    mass = disk_concentration(X, Y, t, U, Du).sum() * h * h
    assert mass == pytest.approx(math.pi * 50.0 ** 2, rel=1e-3)


def test_leading_edge_du0():
    for t in (0.0, 50.0, 120.0, 200.0):
        for th in (1e-3, 0.5, 1.0):
            assert leading_edge(t, U, 0.0, th) == pytest.approx(250 + U * t + 50.0)


def test_leading_edge_du_positive():
    t, Du, th = 120.0, 10.0, 0.05
    xe = leading_edge(t, U, Du, th)
    assert xe > 250 + U * t + 50.0
    assert disk_concentration(xe, 200.0, t, U, Du) == pytest.approx(th, rel=1e-8)
    # the exact Du = 1e5 tracer is below 1e-3 everywhere for t >= 50 s
    assert math.isnan(leading_edge(50.0, U, 1e5, 1e-3))
    assert leading_edge(50.0, U, 1e5, 1e-5) > 1000.0   # beyond the channel


@pytest.mark.parametrize("Du_true,th", [(2e4, 1e-5), (50.0, 0.05)])
def test_recovers_synthetic_du(tmp_path, Du_true, th):
    ts = [0.0, 50.0, 120.0, 200.0]
    rows = [("1e5", t, leading_edge(t, U, Du_true, th)) for t in ts]
    csv = tmp_path / "synth.csv"
    pd.DataFrame(rows, columns=["Du_label", "t", "x_leading"]).to_csv(csv, index=False)
    res = calibrate_case3(csv, threshold=th)
    assert res.Du == pytest.approx(Du_true, rel=0.01)
    assert res.misfit_min < 1e-4 * max(r[2] for r in rows)   # xatol 1e-4 in ln Du


def test_paper_du1e5_series_finite_fit():
    res = calibrate_case3(CSV, threshold=0.01)
    lo, hi = (1.0, 1e6)
    assert lo <= res.Du <= hi and math.isfinite(res.misfit_min)
    assert res.misfit_min == pytest.approx(np.nanmin(res.curve[:, 1]))
    assert res.n_obs == 3
    # far below the paper's Du = 1e5: the exact solution and the paper disagree
    assert res.Du < 1e3


def test_threshold_study_and_du0_differences():
    study = threshold_study(CSV, thresholds=(1e-2, 0.1))
    assert set(study) == {1e-2, 0.1}
    assert all(1.0 <= r.Du <= 1e6 for r in study.values())
    d = du0_differences(CSV)
    np.testing.assert_allclose(d["x_exact"], [300.0, 446.45, 651.48, 885.8])
    np.testing.assert_allclose(d["diff"], [0.0, -0.45, 0.52, 5.2], atol=1e-9)

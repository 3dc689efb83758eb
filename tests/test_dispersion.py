"""The linear dispersion of the model (``pipeline.compare.dispersion``) against the
solver's own standing waves, and against the continuum limit of a fixed smoothing length.

The solver's wave is a closed basin's standing wave of amplitude 1e-4 m/s (nonlinear
terms 1e-5 of the speed) at CFL 0.05, where leap-frog's phase error (omega dt)^2 / 24 is
below 1e-4; its period is read from zero crossings over three periods (a few 1e-5). The
bound 1e-3 is below every effect asserted: the phase lead of 1.8-4.1 % at h = 1.3 dx, the
0.8 % of long waves along a plane lattice's axis, the 2.5 % lag at h = 1.0 dx, and the
0.17 % (sqrt of the lattice sum) by which long waves ran fast when the pressure was the
raw kernel sum's and the depth the sum over S."""
import math

import pytest

from pipeline.compare.dispersion import fastest_wave, phase_speed, standing_wave_speed

TOL = 1e-3


@pytest.mark.parametrize("h_factor, mode, dim, lead", [
    (1.3, 1, 1, 0.0003),      # long waves: sqrt(g d) (was sqrt(S) = 1.0017 with the raw force)
    (1.3, 8, 1, 0.018),       # k dx = 0.39: 1.8 % fast
    (1.3, 16, 1, 0.041),      # k dx = 0.79: 4.1 % fast
    (1.0, 16, 1, -0.025),     # h = dx: 2.5 % slow, as a fixed h would be
    (1.3, 2, 2, 0.008),       # a plane, along x: long waves 0.8 % fast
])
def test_solver_standing_waves_move_as_the_analysis_says(h_factor, mode, dim, lead):
    n_cells = 64
    k, c_run = standing_wave_speed(h_factor, mode, n_cells, dim)
    k2, c_model = phase_speed(h_factor, mode, 2 * n_cells, dim)
    assert k == pytest.approx(k2, rel=1e-12)
    assert abs(c_run - c_model) < TOL, (c_run, c_model)
    assert abs(c_model - (1.0 + lead)) < TOL, c_model


def test_long_waves_run_at_sqrt_gd_on_a_line():
    for h_factor in (1.0, 1.3, 1.5):
        _, c = phase_speed(h_factor, 1, 256, 1)     # k dx = 0.025
        assert abs(c - 1.0) < 2e-4, (h_factor, c)


@pytest.mark.parametrize("mode", [2, 4])
def test_fixed_h_tends_to_the_kernel_transform(mode):
    # h = 3 dx: the lattice sum is close to the integral; c / sqrt(g d) = sqrt(W^(k h))
    k, c = phase_speed(3.0, mode, 64, 1, fixed_h=True)
    q = 0.5 * k * 3.0
    assert c == pytest.approx((math.sin(q) / q) ** 2, rel=1e-2)
    assert c < 1.0


def test_variable_h_leads_at_the_papers_h_and_not_at_h_equal_dx():
    k_fast, c_fast = fastest_wave(1.3, 1)
    assert c_fast > 1.03 and 0.5 < k_fast < 1.1, (k_fast, c_fast)
    _, c_one = fastest_wave(1.0, 1)
    assert c_one <= 1.0 + 2e-4, c_one


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="mode"):
        phase_speed(1.3, 0)
    with pytest.raises(ValueError, match="dim"):
        phase_speed(1.3, 1, dim=3)
    with pytest.raises(ValueError, match="direction"):
        phase_speed(1.3, 1, 16, 2, direction=(0, 1))


def test_the_report_page(tmp_path):
    """``dispersion.html``, its figure and table, and SUMMARY.md's lines (the quick report
    profile leaves the page out)."""
    import pandas as pd

    from pipeline.report.dispersion_page import dispersion_page

    page, lines = dispersion_page(tmp_path, lambda s: None)
    assert page.exists() and (tmp_path / "figures" / "dispersion.png").stat().st_size > 0
    df = pd.read_csv(tmp_path / "tables" / "dispersion.csv")
    solver = df[df["source"] == "solver"]
    assert len(solver) >= 6 and "stability limit" in lines[2]
    for r in solver.itertuples():     # each solver point beside the analysis at its k
        a = df[(df["curve"] == r.curve) & (df["source"] == "analysis")]
        near = a.iloc[(a["k_dx"] - r.k_dx).abs().argmin()]
        assert abs(near["k_dx"] - r.k_dx) < 1e-9 and abs(near["c_over_sqrt_gd"] -
                                                           r.c_over_sqrt_gd) < TOL

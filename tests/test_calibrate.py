"""Du calibration against the shipped case-2 station series (true Du = 3.0 m^2/s)."""
import functools
from pathlib import Path

import numpy as np
import pytest

from pipeline.calibrate import (
    calibrate,
    forward_exact,
    forward_solver,
    load_observations,
    misfit,
    plot_misfit,
)

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "data" / "observations" / "case2_stations.csv"
SCENE = ROOT / "scenarios" / "case2_unit_step.toml"
DU_TRUE = 3.0


@pytest.fixture(scope="module")
def obs():
    return load_observations(CSV)


@pytest.fixture(scope="module")
def exact_fit(obs):
    return calibrate(obs, forward_exact)


@pytest.fixture(scope="module")
def solver_fit(obs):
    # dx = 200 m (the scenario's own resolution) fits Du ~ 3.76 (+25 %): the front
    # (width sqrt(4 Du t) ~ 270-330 m at the stations) is under-resolved; see docs/calibration.md.
    fw = functools.partial(forward_solver, SCENE, "du2", extra_overrides=("numerics.dx=100.0",))
    return calibrate(obs, fw)


def test_observations_shipped(obs):
    assert list(obs.columns) == ["t", "x", "C"]
    assert sorted(obs["x"].unique()) == [3000.0, 4500.0]
    assert len(obs) == 2 * 49
    assert "Du = 3.0" in CSV.read_text().splitlines()[0]
    np.testing.assert_allclose(obs["C"].to_numpy().reshape(2, 49),
                               forward_exact(DU_TRUE, np.arange(0, 9601, 200.0),
                                             [3000.0, 4500.0]).T, atol=1e-9)


def test_exact_forward_recovers_du(exact_fit):
    assert abs(exact_fit.Du / DU_TRUE - 1) < 0.01
    assert exact_fit.band[0] <= exact_fit.Du <= exact_fit.band[1]


def test_solver_forward_recovers_du(solver_fit):
    assert abs(solver_fit.Du / DU_TRUE - 1) < 0.05, str(solver_fit)
    lo, hi = solver_fit.band
    assert lo < solver_fit.Du < hi
    assert np.isfinite(solver_fit.sigma_logDu) and solver_fit.sigma_logDu < 0.1


def test_misfit_curve_minimum_at_fit(solver_fit, exact_fit):
    for fit in (solver_fit, exact_fit):
        cur = fit.curve
        assert np.all(np.diff(cur[:, 0]) > 0)
        k = int(np.argmin(cur[:, 1]))
        assert abs(np.log(cur[k, 0] / fit.Du)) < 0.01
        assert cur[k, 1] == pytest.approx(fit.misfit_min)
        # the coarse scan brackets it and the curve rises on both sides
        assert fit.coarse[0, 1] > 5 * fit.misfit_min and fit.coarse[-1, 1] > 5 * fit.misfit_min


def test_misfit_rms():
    assert misfit([1.0, 2.0, np.nan], [1.0, 4.0, 0.0]) == pytest.approx(np.sqrt(2.0))
    assert misfit(np.zeros((2, 2)), np.zeros((2, 2))) == 0.0


def test_plot_misfit(exact_fit, tmp_path):
    path = plot_misfit(exact_fit, tmp_path / "misfit.png")
    assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("text, missing", [
    ("t,x,conc\n0,3000,0\n", "C"),
    ("# comment\ntime,x\n0,3000\n", "t, C"),
])
def test_bad_csv_names_file_and_column(tmp_path, text, missing):
    bad = tmp_path / "bad_stations.csv"
    bad.write_text(text)
    with pytest.raises(ValueError) as err:
        load_observations(bad)
    msg = str(err.value)
    assert "bad_stations.csv" in msg and f"missing column(s) {missing}" in msg


def test_bad_csv_non_numeric(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,C\n0,3000,zero\n")
    with pytest.raises(ValueError, match=r"bad\.csv: column C has non-numeric"):
        load_observations(bad)


def test_coarse_scan_through_dask_gives_the_same_fit():
    from distributed import Client, LocalCluster

    from pipeline.calibrate import calibrate, forward_exact, load_observations

    obs = load_observations("data/observations/case2_stations.csv")
    serial = calibrate(obs, forward_exact)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        fanned = calibrate(obs, forward_exact, client=client)
    assert fanned.Du == pytest.approx(serial.Du, rel=1e-9)
    assert fanned.Du == pytest.approx(3.0, rel=0.01)

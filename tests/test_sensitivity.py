"""Station quantities of a sweep: synthetic series (exact) and the shipped Du sweep."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.compare.sensitivity import (
    leading_edge,
    sensitivity_figure,
    sensitivity_table,
    station_quantities,
    station_series,
)
from pipeline.compare.metrics import Run

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "sensitivity_unit_step.toml"


# --------------------------------------------------------------------------- synthetic

def test_ramp_up_and_down_exact():
    t = np.array([0.0, 100.0, 200.0, 300.0, 400.0, 500.0])
    c = np.array([0.0, 0.2, 0.6, 1.0, 0.6, 0.0])
    q = station_quantities(t, c, 0.4)
    # up: 0.2 -> 0.6 over [100, 200] crosses 0.4 at 150; down: 0.6 -> 0.0 over [400, 500]
    # crosses at 400 + 100 * 0.2 / 0.6
    assert q["arrival"] == pytest.approx(150.0, abs=1e-12)
    assert q["duration"] == pytest.approx(400.0 + 100.0 / 3.0 - 150.0, abs=1e-12)
    assert q["peak"] == 1.0 and q["t_peak"] == 300.0
    assert q["still_above"] is False


def test_step_never_and_already_above():
    t = np.arange(0.0, 1000.0 + 1, 200.0)
    step = np.where(t >= 600.0, 1.0, 0.0)
    c = np.column_stack([step, np.zeros_like(t), np.ones_like(t), np.full_like(t, np.nan)])
    q = station_quantities(t, c, 0.5, names=["step", "never", "always", "dry"])
    # the step 0 -> 1 between 400 and 600 is linear there: 0.5 at 500
    assert q["step"]["arrival"] == pytest.approx(500.0)
    assert q["step"]["duration"] == pytest.approx(500.0)
    assert q["step"]["still_above"] is True
    assert np.isnan(q["never"]["arrival"]) and q["never"]["duration"] == 0.0
    assert q["never"]["peak"] == 0.0
    assert q["always"]["arrival"] == 0.0 and q["always"]["duration"] == 1000.0
    assert q["dry"]["peak"] == 0.0 and np.isnan(q["dry"]["arrival"])  # NaN (dry) -> 0


def test_two_pulses_sum():
    t = np.array([0.0, 10.0, 20.0, 30.0, 40.0])
    c = np.array([1.0, 0.0, 1.0, 0.0, 0.0])
    q = station_quantities(t, c, 0.5)
    assert q["arrival"] == 0.0
    assert q["duration"] == pytest.approx(5.0 + 10.0)


def _fake_run(tmp_path):
    x = np.linspace(0.0, 100.0, 11)
    times = np.array([0.0, 10.0, 20.0])
    c = np.array([np.where(x <= 20, 1.0, 0.0), np.where(x <= 40, 1.0, 0.0),
                  np.where(x <= 60, 1.0, np.nan)])
    return Run(tmp_path, {"parameters": {"tracer": {"C": {}}}}, times,
               {"x": x, "C": c, "h": np.ones_like(c)}, {})


def test_station_series_and_leading_edge(tmp_path):
    run = _fake_run(tmp_path)
    t, c = station_series(run, {"a": 25.0, "b": 0.0})
    assert t.tolist() == [0.0, 10.0, 20.0]
    assert c.shape == (3, 2)
    np.testing.assert_allclose(c[:, 0], [0.5, 1.0, 1.0])     # halfway between 20 and 30
    np.testing.assert_allclose(leading_edge(run, 0.5), [20.0, 40.0, 60.0])
    assert np.isnan(leading_edge(run, 2.0)).all()
    with pytest.raises(ValueError, match="unknown tracer 'S'.*'C'"):
        station_series(run, [10.0], tracer="S")
    with pytest.raises(ValueError, match="unknown tracer 'h'"):
        leading_edge(run, 0.5, tracer="h")
    with pytest.raises(ValueError, match="outside the grid"):
        station_series(run, [150.0])
    with pytest.raises(ValueError, match="no stations"):
        station_series(run, [])
    with pytest.raises(ValueError, match="threshold"):
        station_quantities([0.0, 1.0], [0.0, 1.0], -1.0)


def test_table_without_completed_runs():
    table = pd.DataFrame({"scenario": ["s"], "case": ["c"], "sweep": ["x"], "key": ["k"],
                          "status": ["failed"], "error": ["max_steps = 3 reached"],
                          "wall_s": [0.1], "run_dir": ["/nonexistent"], "tracer.C.Du": [1.0]})
    with pytest.raises(ValueError, match="no completed runs.*max_steps"):
        sensitivity_table(table, [100.0])
    with pytest.raises(ValueError, match="lacks column"):
        sensitivity_table(pd.DataFrame({"a": [1]}), [100.0])


# --------------------------------------------------------------------------- real sweep

@pytest.fixture(scope="module")
def sweep_table(tmp_path_factory):
    from pipeline.sweep import run_sweep

    out = tmp_path_factory.mktemp("sens") / "runs"
    table = run_sweep(SCENARIO, "du", out_dir=out, n_workers=2, progress=False)
    assert set(table["status"]) == {"completed"}, table[["status", "error"]]
    return table


def _exact_arrival(x, du, thr, t_end=9600.0, dt=5.0):
    from pipeline.exact import unit_step

    tt = np.arange(dt, t_end + dt / 2, dt)
    c = np.array([unit_step(np.array([x]), t, 0.5, du)[0] for t in tt])
    k = int(np.argmax(c >= thr))
    assert c[k] >= thr
    return tt[k]


def test_du_sweep_arrival(sweep_table, tmp_path):
    stations = {"S3": 3000.0, "S5": 5000.0}
    hi = sensitivity_table(sweep_table, stations, threshold=0.5)
    lo = sensitivity_table(sweep_table, stations, threshold=0.05)
    assert len(hi) == 4 * 2
    assert list(hi.columns[:1]) == ["tracer.C.Du"]
    for tab in (hi, lo):
        assert set(tab["station"]) == {"S3", "S5"}
        assert tab["arrival"].notna().all()

    s3 = hi[hi["station"] == "S3"].sort_values("tracer.C.Du")
    # threshold 0.5: the mid-front advects at u = 0.5 m/s from x = 1000 m -> ~4000 s,
    # nearly independent of Du; equal to the exact solution within one output interval
    for du, arr in zip(s3["tracer.C.Du"], s3["arrival"]):
        assert abs(arr - _exact_arrival(3000.0, du, 0.5)) <= 200.0, (du, arr)
        assert abs(arr - 4000.0) <= 200.0
    assert (s3["peak"] > 0.95).all()

    # threshold 0.05: larger Du spreads the front ahead -> arrives strictly earlier
    for st in stations:
        a = lo[lo["station"] == st].sort_values("tracer.C.Du")["arrival"].to_numpy()
        assert np.all(np.diff(a) < 0), (st, a)
    # the leading edge at the low threshold runs further for larger Du
    fr = lo[lo["station"] == "S3"].sort_values("tracer.C.Du")["leading_edge_final"].to_numpy()
    assert np.all(np.diff(fr) > 0)

    # per-output-time leading edge of one run: non-decreasing, ~ 1000 + 0.5 t at C = 0.5
    run_dir = sweep_table["run_dir"].iloc[1]
    from pipeline.compare.metrics import load_run

    run = load_run(run_dir)
    front = leading_edge(run, 0.5)
    assert front.shape == run.times.shape
    assert np.all(np.diff(front) >= -1e-9)
    np.testing.assert_allclose(front[1:], 1000.0 + 0.5 * run.times[1:], atol=250.0)

    png = sensitivity_figure(lo, "tracer.C.Du", tmp_path / "fig" / "du.png")
    assert png.is_file() and png.stat().st_size > 1000
    with pytest.raises(ValueError, match="swept key 'nope'"):
        sensitivity_figure(lo, "nope", tmp_path / "x.png")
    with pytest.raises(ValueError, match="unknown tracer"):
        sensitivity_table(sweep_table, stations, tracer="S")

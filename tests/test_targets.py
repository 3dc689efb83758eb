"""SUMMARY.md's speed-accuracy targets (``pipeline.report.targets``) and the error budget
of a dam break by wave (``pipeline.compare.budget``), on curves whose answers are known."""
import math

import numpy as np
import pandas as pd
import pytest

from pipeline.compare.budget import wave_budget
from pipeline.compare.trade import time_to_reach
from pipeline.report.peers import data_file
from pipeline.report.targets import curve_target_rows, target_lines

DX = np.array([2.0, 1.0, 0.5, 0.25])


def _curve(scale=1.0):
    """A 5b-like SPH curve: error 9e-4 (dx / 2), wall 0.1 (2 / dx)^2 s, N = 2000 / dx."""
    return pd.DataFrame({
        "key": [f"k{i}" for i in range(DX.size)], "t": 50.0, "exact": "stoker",
        "L": 2000.0, "dx": DX, "l1_h_domain_mean": scale * 9e-4 * DX / 2.0,
        "wall_s": 0.1 * (2.0 / DX) ** 2, "n_particles": 2000.0 / DX,
        "steps_to_output": 500.0 * 2.0 / DX, "case": "wet_bed", "scenario": "case5_dambreak"})


def _mc_time(level):
    peers = pd.read_csv(data_file("reference", "fv_peers_dambreak.csv"))
    mc = peers[(peers["case"] == "B") & (peers["scheme"].str.startswith("classic-MC"))]
    return time_to_reach(mc["l1_h"], mc["wall_s"], level).time


def test_5b_target_ratio_is_the_two_curves_times():
    rows = curve_target_rows(_curve(), "5b here")
    assert len(rows) == 1
    r = rows[0]
    # ours: log-log between dx = 0.5 (2.25e-4, 1.6 s) and dx = 0.25 (1.125e-4, 6.4 s)
    f = math.log(2e-4 / 2.25e-4) / math.log(0.5)
    assert r["sph_s"] == pytest.approx(1.6 * 4.0 ** f, rel=1e-12)
    assert r["peer"] == "pyclaw classic-MC"
    assert r["peer_s"] == pytest.approx(_mc_time(2e-4), rel=1e-12)
    assert r["ratio"] == pytest.approx(r["sph_s"] / r["peer_s"], rel=1e-12)
    assert r["met"] is (r["ratio"] <= 10.0)
    assert r["sph_particles"] == pytest.approx(4000.0 * 2.0 ** f, rel=1e-9)


def test_a_curve_ten_times_better_meets_what_the_slow_one_misses():
    slow = curve_target_rows(_curve(), "slow")[0]
    fast = _curve()
    fast["wall_s"] = fast["wall_s"] / (2.0 * slow["ratio"] / 10.0)  # half the bound
    quick = curve_target_rows(fast, "fast")[0]
    assert not slow["met"] and quick["met"]
    assert quick["ratio"] == pytest.approx(5.0, rel=1e-9)
    text = "\n".join(target_lines({("s", "wet_bed", 1.3, 0.25): _curve()}))
    assert "not met" in text and "particles against" in text


def test_below_the_level_at_the_cheapest_run_is_a_bound():
    low = _curve(scale=0.1)          # 4.5e-5 .. 9e-5: every run already below 2e-4
    r = curve_target_rows(low, "low")[0]
    assert r["sph_status"] == "at_cheapest" and r["ratio_bound"] == "<="
    assert r["ratio"] == pytest.approx(0.1 / _mc_time(2e-4), rel=1e-12)
    assert r["met"] is True and "sph_particles" not in r


def test_no_target_no_rows():
    c = _curve()
    c["exact"] = "thacker"           # no peer entry for it
    assert curve_target_rows(c, "x") == []


def test_wave_budget_shares():
    x = np.arange(0.0, 100.0, 1.0)
    err = np.zeros_like(x)
    err[10] = 1.0                  # near the first wave
    err[52] = 3.0                  # near the second
    err[80] = 4.0                  # far from both
    b = wave_budget(x, err, {"a": 12.0, "b": 50.0}, width=5.0)
    assert b["a"] == pytest.approx(0.125) and b["b"] == pytest.approx(0.375)
    assert b["elsewhere"] == pytest.approx(0.5)
    assert b["total"] == pytest.approx(8.0)

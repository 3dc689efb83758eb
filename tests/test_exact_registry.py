"""The exact-solution registry: parameters from [case.compare] or the scene, errors that
name the key, and the two data-only scenes judged against their exact solutions."""
import json
import math
import pathlib

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.compare import run_metrics
from pipeline.exact import registry, stoker_state
from pipeline.scenario import ScenarioError, load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"


def test_registered_names():
    assert set(registry.names()) >= {"ritter", "stoker", "lake_at_rest", "tophat",
                                     "unit_step", "bump"}
    with pytest.raises(ValueError, match="registered: ") as err:
        registry.get("nope")
    # the names on a line, sorted, then those of the plane
    line, plane = str(err.value).split("registered: ")[1].split("; in the plane: ")
    line, plane = line.split(", "), plane.split(", ")
    assert line == sorted(line) and plane == sorted(plane)
    assert {"bump", "lake_at_rest", "ritter", "stoker", "thacker", "normal_flow"} <= set(line)
    assert {"ritter_2d", "stoker_2d", "thacker", "disk", "normal_flow"} <= set(plane)


def test_parameters_from_the_scene_and_given():
    s = load_scene(SCEN / "stoker_ratio.toml", "ratio_0p1")
    p = s.compare.parameters(s)
    assert (p.h_left, p.h_right, p.x0) == (2.0, 0.2, 80.0)
    assert p.C_left == {"C": 1.0} and p.C_right == {"C": 0.0}
    # a given value wins over the scene's
    q = registry.get("stoker").resolve(s, {"x0": 81.0})
    assert q.x0 == 81.0 and q.h_left == 2.0


def test_velocity_formula_does_not_break_the_parameters():
    s = load_scene(SCEN / "case1_tophat.toml", "tophat", ["water[0].velocity=0.5 + 0*x"])
    p = s.compare.parameters(s)
    assert p.u == 0.5 and p.depth == 0.5 and (p.x_lo, p.x_hi, p.c0) == (2700.0, 3300.0, 1.0)


def test_unknown_parameter_names_the_key():
    with pytest.raises(ScenarioError, match="h_lft"):
        load_scene(SCEN / "stoker_ratio.toml", "ratio_0p1", ["compare.h_lft=1.0"])
    with pytest.raises(ScenarioError, match="unknown exact solution 'stokr'"):
        load_scene(SCEN / "stoker_ratio.toml", "ratio_0p1", ['compare.exact="stokr"'])


def test_scene_without_a_dam_names_the_key():
    s = load_scene(SCEN / "case1_tophat.toml", "tophat")
    with pytest.raises(registry.ParameterError, match=r"\[case.compare\] x0"):
        registry.get("stoker").resolve(s, {})
    p = registry.get("stoker").resolve(s, {"x0": 5000.0, "h_left": 1.0, "h_right": 0.5,
                                           "C_left": {"C": 1.0}, "C_right": {"C": 0.0}})
    assert p.x0 == 5000.0


def _run(tmp_path, stem, case, overrides):
    from pipeline.runner import run_to_files

    scene = load_scene(SCEN / f"{stem}.toml", case, overrides)
    paths = run_to_files(scene, tmp_path, progress=False)
    return scene, pathlib.Path(paths["grid"]).parent


def test_stoker_ratio_coarse_against_stoker(tmp_path):
    # dx = 0.5 m (400 particles, a fraction of a second): the middle state is then 39 dx
    # wide at t = 5 s; at dx = 1 m (19.5 dx) the rarefaction tail and the shock, each
    # smeared over a few kernel widths, leave no plateau (8 % low).
    scene, d = _run(tmp_path, "stoker_ratio", "ratio_0p1", ["numerics.dx=0.5", "output.grid_dx=0.5"])
    m = run_metrics(d, scene)
    st = stoker_state(2.0, 0.2)
    assert sorted(m) == [5.0, 10.0]
    for t, r in m.items():
        assert r["exact"] == "stoker" and (r["h_left"], r["h_right"], r["x0"]) == (2.0, 0.2, 80.0)
        assert r["h_m_exact"] == pytest.approx(st["h_m"], rel=1e-12)
        # the middle state is 3.9 t m wide: a fixed 10 m band would leave nothing at t = 5 s
        assert np.isfinite(r["h_m"]) and r["h_m_samples"] >= 3
        assert abs(r["h_m_rel_err"]) < 0.01                    # plateau to 1 % (0.4 %, 7e-5)
        assert abs(r["shock_err_dx"]) < 2.0                    # shock smeared over ~2 dx
        assert abs(r["contact_err_dx"]) < 2.0
        assert 0.0 < r["l1_h"] < 0.03                        # 1.5 %, 0.8 %
        assert abs(r["mass_drift"]) < 1e-12 and r["c_min"] >= 0.0 and r["c_max"] <= 1.0
    assert (st["shock_speed"] - st["tail_speed"]) * 5.0 < 20.0


def test_ritter_deep_coarse_against_ritter(tmp_path):
    scene, d = _run(tmp_path, "ritter_deep", "deep", ["numerics.dx=1.0"])
    m = run_metrics(d, scene)
    for t, r in m.items():
        assert r["exact"] == "ritter" and r["h0"] == 2.5 and r["x0"] == 30.0
        assert r["front_exact"] == pytest.approx(30.0 + 2 * math.sqrt(9.81 * 2.5) * t)
        assert 0.0 < r["l1_h"] < 0.05
        assert abs(r["front_err_grid"]) < 3.0 * r["dx"]
        assert r["c_exact_kept"] is True and abs(r["mass_drift"]) < 1e-12


def test_compare_command_prints_the_metrics(tmp_path, capsys):
    scene, d = _run(tmp_path, "ritter_deep", "deep", ["numerics.dx=2.0", "output.times=[2.0]"])
    assert main(["compare", str(d), "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert j["exact"] == "ritter" and j["parameters"]["h_left"] == 2.5
    rec = j["records"][0]
    assert rec["l1_h"] == pytest.approx(run_metrics(d, scene)[2.0]["l1_h"], rel=1e-15)
    assert main(["compare", str(d)]) == 0
    text = capsys.readouterr().out
    assert "exact ritter" in text and "front error" in text
    assert main(["compare", str(tmp_path / "nothing")]) == 2

"""Tests of ``pipeline.compare``: error norms on synthetic runs whose "simulated" fields
are the exact solutions (errors ~ 0) or known perturbations of them, observed orders on
synthetic power laws, and one real dry-bed run."""
import json
import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from pipeline.compare import (
    convergence_table,
    fit_order,
    metrics_table,
    observed_orders,
    run_metrics,
    self_convergence,
)
from pipeline.exact import ritter, ritter_front, stoker, stoker_contact, stoker_state, stoker_tracer
from pipeline.output.writer import write_grid, write_particles
from pipeline.scenario import load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "case5_dambreak.toml"
G = 9.81


# --------------------------------------------------------------------------- synthetic runs

def _write_run(d, scene, times, grid_x, grid, particles, diagnostics=None, scenario=None):
    """A run directory like ``run_to_files`` writes, from given arrays.

    grid: name -> (n_times, n_x); particles: name -> (n_particles, n_times)."""
    d = pathlib.Path(d)
    d.mkdir(parents=True, exist_ok=True)
    times = np.asarray(times, float)
    n = next(iter(particles.values())).shape[0]
    write_grid(d / "grid.nc", time=times, x=grid_x, fields=grid)
    write_particles(d / "particles.nc", time=times, ids=np.arange(n), fields=particles)
    diag = {"steps": 10, "wall_s": 0.5, "n_particles": n,
            "solute_mass": [[1.0]] * len(times), "water_volume": [1.0] * len(times)}
    diag.update(diagnostics or {})
    summary = {
        "key": d.name, "scenario": scenario or scene.scenario, "case": scene.name,
        "status": "completed", "error": None, "parameters": json.loads(scene.canonical_json()),
        "terms": ["density_summation_variable_h", "tracer_advection"],
        "times": times.tolist(), "diagnostics": diag,
        "files": {"particles": "particles.nc", "grid": "grid.nc"},
    }
    (d / "run.json").write_text(json.dumps(summary))
    return d


def _ritter_run(d, h_fn=None, u_fn=None, c_change=None, nan_mask=None, times=(0.0, 2.0),
                scenario=None, diagnostics=None):
    scene = load_scene(SCENARIO, "dry_bed")
    x0, h0 = 20.0, 1.0
    xg = np.linspace(0.0, 50.0, 1001)
    gh, gu, gc = [], [], []
    xp0 = np.arange(0.25, 20.0, 0.5)                 # particle centres at t = 0
    px, ph, pu, pc = [], [], [], []
    for t in times:
        he, ue = ritter(xg, t, h0=h0, x0=x0)
        h = he.copy() if h_fn is None else h_fn(xg, he)
        u = ue.copy() if u_fn is None else u_fn(xg, ue, he)
        c = np.ones_like(he)
        dry = he <= 0.0
        h[dry] = np.nan
        u[dry] = np.nan
        c[dry] = np.nan
        if nan_mask is not None and t > 0:
            m = nan_mask(xg)
            h[m] = np.nan
            u[m] = np.nan
            c[m] = np.nan
        gh.append(h), gu.append(u), gc.append(c)
        # particles: spread the initial positions over the exact wetted part
        lo = x0 - math.sqrt(G * h0) * t
        hi = ritter_front(t, h0=h0, x0=x0) - 1.0
        xp = xp0.copy() if t == 0 else np.where(xp0 < lo, xp0, lo + (xp0 - lo) * (hi - lo) / (x0 - lo))
        hp, up = ritter(xp, t, h0=h0, x0=x0)
        px.append(xp), ph.append(hp), pu.append(up), pc.append(np.ones_like(xp))
    pc = np.stack(pc, axis=1)
    if c_change is not None:
        pc[c_change[0], -1] += c_change[1]
    particles = {"x": np.stack(px, 1), "h": np.stack(ph, 1), "u": np.stack(pu, 1), "C": pc}
    grid = {"h": np.array(gh), "u": np.array(gu), "C": np.array(gc)}
    return scene, _write_run(d, scene, times, xg, grid, particles, diagnostics, scenario)


def _stoker_run(d, h_fn=None, times=(0.0, 50.0), case="wet_bed"):
    scene = load_scene(SCENARIO, case)
    x0, hl, hr = 1000.0, 1.0, 0.2
    xg = np.arange(0.0, 2000.0 + 0.5, 1.0)
    xp = np.arange(0.5, 2000.0, 1.0)
    gh, gu, gc, ph, pu, pc, px = [], [], [], [], [], [], []
    for t in times:
        he, ue = stoker(xg, t, hl, hr, x0=x0)
        ce = stoker_tracer(xg, t, 0.7, 0.5, x0=x0, h_left=hl, h_right=hr)
        gh.append(he if h_fn is None else h_fn(xg, he, t))
        gu.append(ue)
        gc.append(ce)
        hp, up = stoker(xp, t, hl, hr, x0=x0)
        px.append(xp)
        ph.append(hp)
        pu.append(up)
        pc.append(stoker_tracer(xp, t, 0.7, 0.5, x0=x0, h_left=hl, h_right=hr))
    grid = {"h": np.array(gh), "u": np.array(gu), "C": np.array(gc)}
    particles = {"x": np.stack(px, 1), "h": np.stack(ph, 1), "u": np.stack(pu, 1),
                 "C": np.stack(pc, 1)}
    return scene, _write_run(d, scene, times, xg, grid, particles)


# --------------------------------------------------------------------------- ritter

def test_ritter_exact_fields_give_zero_errors(tmp_path):
    scene, d = _ritter_run(tmp_path / "r")
    m = run_metrics(d, scene)
    assert list(m) == [2.0]                       # t = 0 is not reported
    r = m[2.0]
    assert r["case"] == "dry_bed" and r["exact"] == "ritter" and r["dx"] == 0.5
    assert r["h0"] == 1.0 and r["x0"] == 20.0
    for k in ("l1_h", "l2_h", "linf_h", "l1_u", "l2_u", "linf_u", "l1_h_domain_mean"):
        assert r[k] == pytest.approx(0.0, abs=1e-14), k
    assert r["l1_c"] == 0.0
    assert r["c_exact_kept"] is True and r["exact_applies_c"] is True
    assert r["mass_drift"] == 0.0 and r["c_min"] == 1.0 and r["c_max"] == 1.0
    front = ritter_front(2.0, h0=1.0, x0=20.0)
    assert r["front_exact"] == pytest.approx(front)
    # grid front: last grid point with exact h > 1e-3 (h ~ (front - x)^2 near the front)
    xg = np.linspace(0.0, 50.0, 1001)
    he, _ = ritter(xg, 2.0, h0=1.0, x0=20.0)
    assert r["front_grid"] == xg[he > 1e-3].max()
    assert r["front_err_grid"] == pytest.approx(xg[he > 1e-3].max() - front)
    lo, hi = 20.0 - math.sqrt(G) * 2.0, front - 1.0
    xp_max = lo + (19.75 - lo) * (hi - lo) / (20.0 - lo)   # last particle, mapped as written
    assert r["front_particle"] == pytest.approx(xp_max, rel=1e-12)
    assert r["front_err_particle"] == pytest.approx(xp_max - front, rel=1e-12)
    assert r["front_err_particle_dx"] == pytest.approx((xp_max - front) / 0.5, rel=1e-12)
    assert r["n_particles"] == 40 and r["steps"] == 10 and r["wall_s"] == 0.5
    assert "tracer_advection" in r["terms"]


def test_ritter_scaled_depth_gives_analytic_norms(tmp_path):
    eps = 0.03
    scene, d = _ritter_run(tmp_path / "r", h_fn=lambda x, he: (1 + eps) * he,
                           u_fn=lambda x, ue, he: np.where(he > 0, ue + 0.1, 0.0))
    r = run_metrics(d, scene)[2.0]
    assert r["l1_h"] == pytest.approx(eps, rel=1e-12)
    assert r["l2_h"] == pytest.approx(eps, rel=1e-12)
    assert r["linf_h"] == pytest.approx(eps * 1.0, rel=1e-12)  # max h_exact = h0 = 1
    xg = np.linspace(0.0, 50.0, 1001)
    he, ue = ritter(xg, 2.0, h0=1.0, x0=20.0)
    wet = he > 0
    assert r["l1_u"] == pytest.approx(0.1 * wet.sum() / np.abs(ue[wet]).sum(), rel=1e-10)
    assert r["linf_u"] == pytest.approx(0.1, rel=1e-10)
    assert r["l1_h_domain_mean"] == pytest.approx(eps * he.sum() / he.size, rel=1e-10)


def test_ritter_dry_grid_points_count_as_zero(tmp_path):
    cut = lambda x: (x > 25.0) & (x < 28.0)   # noqa: E731 - wet in the exact solution
    scene, d = _ritter_run(tmp_path / "r", nan_mask=cut)
    r = run_metrics(d, scene)[2.0]
    xg = np.linspace(0.0, 50.0, 1001)
    he, ue = ritter(xg, 2.0, h0=1.0, x0=20.0)
    m = cut(xg)
    wet = he > 0
    assert r["l1_h"] == pytest.approx(he[m].sum() / he[wet].sum(), rel=1e-10)
    assert r["l1_u"] == pytest.approx(np.abs(ue[m]).sum() / np.abs(ue[wet]).sum(), rel=1e-10)
    assert r["linf_h"] == pytest.approx(he[m].max(), rel=1e-12)


def test_c_exact_kept_detects_one_ulp(tmp_path):
    scene, d = _ritter_run(tmp_path / "r", c_change=(5, 1e-15))
    r = run_metrics(d, scene)[2.0]
    assert r["c_exact_kept"] is False
    assert r["c_max"] == pytest.approx(1.0 + 1e-15, abs=0)


def test_mass_drift_and_times_from_run_json(tmp_path):
    diag = {"solute_mass": [[20.0], [20.0], [20.2]], "water_volume": [20.0, 20.0, 19.8]}
    scene, d = _ritter_run(tmp_path / "r", times=(0.0, 1.0, 2.0), diagnostics=diag)
    m = run_metrics(d, scene)
    assert sorted(m) == [1.0, 2.0]
    assert m[1.0]["mass_drift"] == 0.0
    assert m[2.0]["mass_drift"] == pytest.approx(0.01)
    assert m[2.0]["volume_drift"] == pytest.approx(-0.01)
    assert m[1.0]["t"] == 1.0 and m[2.0]["t"] == 2.0


def test_exact_inferred_without_scene(tmp_path):
    _, d = _ritter_run(tmp_path / "r", scenario="not_a_scenario_file")
    r = run_metrics(d)[2.0]
    assert r["exact"] == "ritter"
    assert r["l1_h"] == pytest.approx(0.0, abs=1e-14)
    # and the scenario file is found when the name matches
    _, d2 = _ritter_run(tmp_path / "r2")
    assert run_metrics(d2)[2.0]["exact"] == "ritter"
    assert run_metrics(d2, exact=None)[2.0]["exact"] is None


# --------------------------------------------------------------------------- stoker

def test_stoker_exact_fields(tmp_path):
    scene, d = _stoker_run(tmp_path / "s")
    r = run_metrics(d, scene)[50.0]
    st = stoker_state(1.0, 0.2)
    assert r["exact"] == "stoker"
    assert (r["h_left"], r["h_right"], r["x0"]) == (1.0, 0.2, 1000.0)
    assert (r["C_left"], r["C_right"]) == (0.7, 0.5)
    assert r["reach_lo"] == pytest.approx(1000 + st["head_speed"] * 50 - 20)
    assert r["reach_hi"] == pytest.approx(1000 + st["shock_speed"] * 50 + 20)
    for k in ("l1_h", "l2_h", "linf_h", "l1_u", "l2_u", "linf_u", "l1_c", "l2_c", "linf_c",
              "l1_h_domain_mean", "l1_c_domain_mean"):
        assert r[k] == pytest.approx(0.0, abs=1e-14), k
    assert r["h_m"] == pytest.approx(st["h_m"], rel=1e-12)
    assert abs(r["h_m_rel_err"]) < 1e-12
    assert r["h_m_samples"] > 10
    assert abs(r["shock_err"]) <= 1.0 and abs(r["shock_err_dx"]) <= 1.0
    assert r["contact_exact"] == pytest.approx(stoker_contact(50.0, 1.0, 0.2, x0=1000.0))
    assert abs(r["contact_err"]) <= 1.0
    assert r["exact_applies_c"] is True
    assert r["c_exact_kept"] is False   # fixed synthetic particles see C change


def test_stoker_shifted_depth(tmp_path):
    delta = 0.01
    scene, d = _stoker_run(tmp_path / "s", h_fn=lambda x, he, t: he + delta)
    r = run_metrics(d, scene)[50.0]
    xg = np.arange(0.0, 2000.5, 1.0)
    he, _ = stoker(xg, 50.0, 1.0, 0.2, x0=1000.0)
    reach = (xg >= r["reach_lo"]) & (xg <= r["reach_hi"])
    assert r["l1_h"] == pytest.approx(delta * reach.sum() / he[reach].sum(), rel=1e-10)
    assert r["linf_h"] == pytest.approx(delta, rel=1e-8)
    assert r["l1_h_domain_mean"] == pytest.approx(delta, rel=1e-8)
    assert r["l1_u"] == pytest.approx(0.0, abs=1e-14)


def test_stoker_du100_flags_exact_not_applying(tmp_path):
    scene, d = _stoker_run(tmp_path / "s", case="wet_bed_du100")
    r = run_metrics(d, scene)[50.0]
    assert r["Du"] == 100.0 and r["exact_applies_c"] is False
    assert r["l1_c"] == pytest.approx(0.0, abs=1e-14)   # the synthetic C is the Du = 0 one


def test_metrics_table_rows(tmp_path):
    _, d1 = _ritter_run(tmp_path / "r")
    _, d2 = _stoker_run(tmp_path / "s", times=(0.0, 50.0, 150.0))
    df = metrics_table([d1, d2])
    assert len(df) == 3
    assert set(df["case"]) == {"dry_bed", "wet_bed"}
    assert sorted(df["t"]) == [2.0, 50.0, 150.0]


# --------------------------------------------------------------------------- orders

@pytest.mark.parametrize("p", [0.5, 1.0, 2.0])
def test_fit_order_power_law(p):
    h = np.array([2.0, 1.0, 0.5, 0.25])
    assert fit_order(h, 3.0 * h ** p) == pytest.approx(p, rel=1e-12)


def test_fit_order_noise_and_degenerate():
    rng = np.random.default_rng(1)
    h = np.geomspace(1.0, 1e-3, 12)
    e = 0.7 * h ** 1.5 * np.exp(rng.normal(0.0, 0.02, h.size))
    assert fit_order(h, e) == pytest.approx(1.5, abs=0.05)
    assert math.isnan(fit_order([1.0], [0.1]))
    assert math.isnan(fit_order([1.0, 1.0], [0.1, 0.2]))
    assert fit_order([1.0, 0.5, 0.25], [0.1, np.nan, 0.025]) == pytest.approx(1.0)


def test_convergence_table():
    dx = [0.25, 1.0, 0.5]
    df = pd.DataFrame({"case": "c", "t": 2.0, "dx": dx, "l1_h": [d ** 1.5 for d in dx],
                       "n_particles": [80, 20, 40], "wall_s": [3.0, 1.0, 2.0]})
    other = df.assign(case="d", l1_h=[d ** 2 for d in dx])
    tab = convergence_table(pd.concat([df, other]), "l1_h")
    c = tab[tab["case"] == "c"]
    assert list(c["dx"]) == [1.0, 0.5, 0.25]
    assert math.isnan(c["observed_order"].iloc[0])
    assert list(c["observed_order"].iloc[1:]) == pytest.approx([1.5, 1.5])
    assert c["fitted_order"].iloc[0] == pytest.approx(1.5)
    assert tab[tab["case"] == "d"]["fitted_order"].iloc[0] == pytest.approx(2.0)
    assert list(c["n_particles"]) == [20, 40, 80]
    assert convergence_table(df, "missing").empty


def test_observed_orders():
    o = observed_orders([1.0, 0.5, 0.25], [1.0, 0.25, 0.0625])
    assert math.isnan(o[0]) and list(o[1:]) == pytest.approx([2.0, 2.0])


def test_self_convergence(tmp_path):
    runs = []
    for k, delta in enumerate([0.04, 0.02, 0.0]):
        scene, d = _stoker_run(tmp_path / f"s{k}", case="wet_bed_du100")
        # fake the resolution: rewrite dx in run.json
        s = json.loads((d / "run.json").read_text())
        s["parameters"]["numerics"]["dx"] = [4.0, 2.0, 1.0][k]
        (d / "run.json").write_text(json.dumps(s))
        import xarray as xr
        with xr.open_dataset(d / "grid.nc", decode_times=False) as ds:
            ds = ds.load()
        ds["C"] = ds["C"] + delta
        ds.to_netcdf(d / "grid2.nc")
        (d / "grid2.nc").replace(d / "grid.nc")
        runs.append(d)
    df = metrics_table(runs)
    sc = self_convergence(df, "C")
    assert list(sc["dx"]) == [4.0, 2.0]
    assert sc["error"].iloc[0] == pytest.approx(2 * sc["error"].iloc[1], rel=1e-9)
    assert sc["fitted_order"].iloc[0] == pytest.approx(1.0)


# --------------------------------------------------------------------------- a real run

def test_real_dry_bed_run(tmp_path):
    from pipeline.runner import run_to_files

    scene = load_scene(SCENARIO, "dry_bed")
    assert scene.numerics.dx == 0.5
    paths = run_to_files(scene, tmp_path, progress=False)
    d = pathlib.Path(paths["grid"]).parent
    m = run_metrics(d, scene)
    assert list(m) == [2.0]
    r = m[2.0]
    assert r["exact"] == "ritter" and r["status"] == "completed"
    assert 0.0 < r["l1_h"] < 0.05                  # physics expectation at dx = 0.5
    assert 0.0 < r["l2_h"] and 0.0 < r["linf_h"] < 0.5
    assert np.isfinite(r["l1_u"]) and r["l1_u"] < 0.5
    assert r["c_exact_kept"] is True and r["c_min"] == 1.0 and r["c_max"] == 1.0
    assert abs(r["mass_drift"]) < 1e-12
    assert 20.0 < r["front_particle"] <= r["front_exact"] + 1.0
    assert abs(r["front_err_grid"]) < 3.0
    assert r["n_particles"] == 40 and r["steps"] > 0 and r["wall_s"] > 0
    assert 0.0 < r["l1_h_domain_mean"] < 0.05

"""The 2D judges on synthetic run directories (``(time, y, x)`` grids, particles with x
and y): exact fields give zero errors, known perturbations the numbers they must; the
walled disk's image sum; the symmetry metric; self-convergence; a 2D page."""
import json
import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from pipeline.compare import metrics_table, run_metrics
from pipeline.compare.fields2d import centre_line, mirror_difference, successive_differences
from pipeline.exact import registry, ritter, ritter_front
from pipeline.exact.disk import (disk_concentration, fraction_between, image_centres,
                                 walled_disk_concentration, walled_leading_edge)
from pipeline.exact.judge_plane import ritter_2d_valid_until
from pipeline.output.writer import write_grid, write_particles
from pipeline.scenario import load_scene

G = 9.81

SCENES = """
title = "synthetic 2D scenes"

[[case]]
name = "dam"
[case.domain]
x = [0.0, 25.0]
y = [0.0, 5.0]
[[case.water]]
x = [0.0, 10.0]
depth = 0.7
[case.tracer.C]
[[case.tracer.C.initial]]
x = [0.0, 10.0]
value = 1.0
[case.numerics]
dx = 0.05
dt_initial = 0.005
[case.output]
times = [1.0, 2.0, 3.0]
grid_dx = 0.1
[case.compare]
exact = "ritter_2d"

[[case]]
name = "disk"
[case.domain]
x = [0.0, 1000.0]
y = [0.0, 400.0]
left = "inflow"
right = "outflow"
[case.bed]
elevation = "1.0 - 0.001*x"
manning_n = 0.0316
[case.boundary.left]
velocity = 2.929
tracer.C = 0.0
[case.boundary.right]
depth = 5.0
[[case.water]]
x = [0.0, 1000.0]
depth = 5.0
velocity = 2.929
[case.tracer.C]
Du = 0.0
[[case.tracer.C.initial]]
x = [200.0, 300.0]
y = [150.0, 250.0]
value = "where((x - 250)**2 + (y - 200)**2 <= 2500, 1.0, 0.0)"
[case.numerics]
dx = 10.0
dt_initial = 1.0
[case.output]
times = [50.0, 120.0, 200.0]
grid_dx = 5.0
[case.compare]
exact = "disk"
paper_times = [0.0, 50.0, 120.0, 200.0]
paper_leading_edge = [300.0, 446.0, 652.0, 891.0]

[[case]]
name = "mound"
[case.domain]
x = [0.0, 25.0]
y = [0.0, 5.0]
[[case.water]]
x = [0.0, 10.0]
depth = 0.7
[case.tracer.C]
Du = 0.0
[[case.tracer.C.initial]]
x = [4.0, 6.0]
y = [1.5, 3.5]
value = "where((x - 5)**2 + (y - 2.5)**2 <= 1, 1.0, 0.0)"
[case.numerics]
dx = 0.1
dt_initial = 0.005
[case.output]
times = [2.0, 4.0]
grid_dx = 0.1
[case.compare]
exact = "invariants"

[[case]]
name = "lake"
[case.domain]
x = [0.0, 10.0]
y = [0.0, 4.0]
[[case.water]]
x = [0.0, 10.0]
surface = 1.0
[case.numerics]
dx = 0.1
dt_initial = 0.005
[case.output]
times = [20.0]
grid_dx = 0.1
[case.compare]
exact = "lake_at_rest"
"""


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    path = tmp_path_factory.mktemp("scn") / "syn2d.toml"
    path.write_text(SCENES)
    return path, {c: load_scene(path, c) for c in ("dam", "disk", "mound", "lake")}


def _write_run(d, scene, times, xg, yg, grid, particles, diagnostics=None):
    d = pathlib.Path(d)
    d.mkdir(parents=True, exist_ok=True)
    times = np.asarray(times, float)
    n = next(iter(particles.values())).shape[0]
    write_grid(d / "grid.nc", time=times, x=xg, y=yg, fields=grid)
    write_particles(d / "particles.nc", time=times, ids=np.arange(n), fields=particles)
    diag = {"steps": 10, "wall_s": 0.5, "n_particles": n,
            "solute_mass": [[1.0]] * len(times), "water_volume": [1.0] * len(times)}
    diag.update(diagnostics or {})
    summary = {"key": d.name, "scenario": scene.scenario, "case": scene.name,
               "status": "completed", "error": None,
               "parameters": json.loads(scene.canonical_json()), "terms": ["x"],
               "times": times.tolist(), "diagnostics": diag,
               "files": {"particles": "particles.nc", "grid": "grid.nc"}}
    (d / "run.json").write_text(json.dumps(summary))
    return d


def _stack(rows):
    return {k: np.stack([r[k] for r in rows], axis=1) for k in rows[0]}


# --------------------------------------------------------------------------- ritter_2d

def _dam_run(d, scene, h_scale=1.0, times=(0.0, 1.0, 2.0, 3.0)):
    xg = np.arange(0.0, 25.0 + 1e-9, 0.1)
    yg = np.arange(0.05, 5.0, 0.1)                   # no grid row on y = 2.5
    grid = {k: [] for k in ("h", "u", "v", "C")}
    prow = []
    for t in times:
        he, ue = ritter(xg, t, h0=0.7, x0=10.0)
        h = np.where(he > 0, he * h_scale, np.nan)
        for k, v in (("h", h), ("u", np.where(he > 0, ue, np.nan)),
                     ("v", np.where(he > 0, 0.0, np.nan)), ("C", np.where(he > 0, 1.0, np.nan))):
            grid[k].append(np.broadcast_to(v, (yg.size, xg.size)))
        xp = np.linspace(0.0, ritter_front(t, h0=0.7, x0=10.0), 300)
        yp = np.where(np.arange(300) % 2 == 0, 2.5, 0.5)   # half on the line, half off it
        hp, up = ritter(xp, t, h0=0.7, x0=10.0)
        xp[-1] += 0.0 if t == 0 else 0.0
        yp[-1] = 2.5                                     # the foremost one on the line
        prow.append({"x": xp, "y": yp, "h": hp, "u": up, "v": 0 * xp, "C": 1 + 0 * xp})
    return _write_run(d, scene, times, xg, yg, {k: np.array(v) for k, v in grid.items()},
                      _stack(prow))


def test_ritter_2d_exact_then_scaled(tmp_path, scenes):
    _, sc = scenes
    scene = sc["dam"]
    m = run_metrics(_dam_run(tmp_path / "a", scene), scene)
    c0 = math.sqrt(G * 0.7)
    t_valid = min(10.0 / c0, 15.0 / (2 * c0))
    for t in (1.0, 2.0):
        r = m[t]
        assert r["exact"] == "ritter_2d" and r["t_valid"] == pytest.approx(t_valid)
        assert r["exact_valid"]
        assert r["l1_h"] < 1e-14 and r["l1_u"] < 1e-14 and r["l1_c"] < 1e-14
        assert r["linf_v_centre"] == 0.0
        assert r["front_err_particle"] == pytest.approx(0.0, abs=1e-12)
        # grid: last point above 1e-3 m, where the exact (2 c0 t - xi)^2 / (9 g t^2) is 1e-3
        assert r["front_err_grid"] == pytest.approx(-3 * t * math.sqrt(G * 1e-3), abs=0.1)
    assert not m[3.0]["exact_valid"] and math.isnan(m[3.0]["l1_h"])    # 3 s > t_valid
    s = run_metrics(_dam_run(tmp_path / "b", scene, h_scale=1.02), scene)[2.0]
    assert s["l1_h"] == pytest.approx(0.02, rel=1e-9)
    assert s["linf_h"] == pytest.approx(0.02 * 0.7, rel=1e-9)
    assert s["l1_u"] < 1e-14


def test_ritter_2d_narrow_column_bound(scenes):
    _, sc = scenes
    sol = registry.get("ritter_2d")
    p = sol.resolve(sc["dam"], {"column_y": (1.0, 4.0)})
    c0 = math.sqrt(G * 0.7)
    assert ritter_2d_valid_until(p) == pytest.approx(1.5 / (2 * c0))
    assert ritter_2d_valid_until(sol.resolve(sc["dam"], {"t_valid": 0.5})) == 0.5


def test_centre_line_between_rows():
    y = np.array([0.0, 1.0, 2.0])
    f = np.array([[1.0, np.nan], [3.0, np.nan], [5.0, 7.0]])
    assert np.allclose(centre_line(f, y, 1.25), [3.5, 7.0])     # NaN neighbour: the other
    assert np.array_equal(centre_line(f, y, 1.0), f[1], equal_nan=True)


# --------------------------------------------------------------------------- lake at rest

def test_lake_at_rest_2d_speed_and_surface(tmp_path, scenes):
    _, sc = scenes
    scene = sc["lake"]
    xg, yg = np.linspace(0, 10, 21), np.linspace(0, 4, 9)
    eta0 = np.ones((yg.size, xg.size))
    eta1 = eta0.copy()
    eta1[3, 7] += 1e-3
    zero = np.zeros_like(eta0)
    grid = {"h": np.array([eta0, eta0]), "u": np.array([zero, zero + 3e-5]),
            "v": np.array([zero, zero + 4e-5]), "eta": np.array([eta0, eta1])}
    n = 50
    up = np.zeros((n, 2))
    vp = np.zeros((n, 2))
    up[7, 1], vp[7, 1] = 3e-4, -4e-4
    part = {"x": np.tile(np.linspace(0, 10, n)[:, None], 2), "y": np.full((n, 2), 2.0),
            "u": up, "v": vp, "h": np.ones((n, 2)), "eta": np.ones((n, 2))}
    r = run_metrics(_write_run(tmp_path / "l", scene, [0.0, 20.0], xg, yg, grid, part),
                    scene)[20.0]
    assert r["max_u"] == pytest.approx(5e-4, rel=1e-12)
    assert r["linf_u"] == pytest.approx(5e-5, rel=1e-12)
    assert r["linf_eta"] == pytest.approx(1e-3, rel=1e-9) and r["eta_dev"] == 0.0


# --------------------------------------------------------------------------- normal flow, disk

U_N = 5.0 ** (2 / 3) * math.sqrt(0.001) / 0.0316


def _disk_run(d, scene, times=(0.0, 50.0, 120.0, 200.0), shift=0.0, h_fn=None, Du=0.0):
    xg = np.arange(0.0, 1000.0 + 1e-9, 5.0)
    yg = np.arange(0.0, 400.0 + 1e-9, 5.0)
    X, Y = np.meshgrid(xg, yg)
    lat = np.meshgrid(np.arange(5.0, 1000.0, 10.0), np.arange(5.0, 400.0, 10.0))
    grid = {k: [] for k in ("h", "u", "v", "C")}
    prow = []
    for t in times:
        grid["h"].append(np.full(X.shape, 5.0) if h_fn is None else h_fn(X, Y))
        grid["u"].append(np.full(X.shape, U_N))
        grid["v"].append(np.zeros(X.shape))
        grid["C"].append(walled_disk_concentration(X, Y, t, 2.929, Du, 0.0, 400.0))
        edge = 250.0 + 2.929 * t + 50.0
        xp = np.append(lat[0].ravel(), edge)
        yp = np.append(lat[1].ravel(), 200.0)
        cp = walled_disk_concentration(xp, yp, t, 2.929, Du, 0.0, 400.0)
        cp[-1] = 1.0
        prow.append({"x": xp + shift, "y": yp, "h": np.full(xp.shape, 5.0),
                     "u": np.full(xp.shape, U_N), "v": 0 * xp, "C": cp})
    return _write_run(d, scene, times, xg, yg, {k: np.array(v) for k, v in grid.items()},
                      _stack(prow))


def test_disk_exact_fields(tmp_path, scenes):
    _, sc = scenes
    scene = sc["disk"]
    m = run_metrics(_disk_run(tmp_path / "d", scene), scene)
    paper = {50.0: 446.0, 120.0: 652.0, 200.0: 891.0}
    for t, r in m.items():
        edge = 250.0 + 2.929 * t + 50.0
        assert r["exact"] == "disk"
        assert r["leading_edge_exact"] == pytest.approx(edge, abs=1e-9)
        assert r["leading_edge_free"] == pytest.approx(edge, abs=1e-9)
        assert r["le_err_particles"] == pytest.approx(0.0, abs=1e-9)
        assert abs(r["le_err_grid"]) <= 5.0                   # one grid spacing
        assert r["leading_edge_paper"] == paper[t]
        assert r["le_exact_minus_paper"] == pytest.approx(edge - paper[t], abs=1e-9)
        assert r["l1_c"] == 0.0 and r["c_in_range"] and r["disk_inside"]
        assert r["exact_applies_c"] and r["mass_drift"] == 0.0
        # the flow: exactly the normal flow
        assert r["u_normal"] == pytest.approx(U_N, rel=1e-12)
        assert r["h_dev_grid"] == 0.0 and r["u_dev_grid"] < 1e-15 and r["uniform"]
    assert m[200.0]["le_exact_minus_paper"] == pytest.approx(-5.2, abs=1e-9)


def test_disk_shifted_and_flow_perturbed(tmp_path, scenes):
    _, sc = scenes
    scene = sc["disk"]
    bump = lambda X, Y: np.where((X >= 400) & (X <= 500), 5.1, 5.0)     # noqa: E731
    m = run_metrics(_disk_run(tmp_path / "s", scene, shift=5.0, h_fn=bump), scene)[120.0]
    assert m["le_err_particles"] == pytest.approx(5.0, abs=1e-9)
    assert m["le_err_particles_dx"] == pytest.approx(0.5, abs=1e-9)
    assert m["h_dev_grid"] == pytest.approx(0.02, rel=1e-12) and not m["uniform"]
    assert m["h_dev_particles"] == 0.0
    near_end = lambda X, Y: np.where(X < 50, 5.5, 5.0)               # noqa: E731
    e = run_metrics(_disk_run(tmp_path / "e", scene, h_fn=near_end), scene)[50.0]
    assert e["h_dev_grid"] == 0.0 and e["uniform"]             # within the 100 m margin


def test_walled_disk_images_mass_and_walls():
    t, u, Du, W = 200.0, 2.929, 100.0, 400.0          # s = 200 m: the walls matter
    xc = 250.0 + u * t
    x = np.linspace(xc - 2500.0, xc + 2500.0, 1001)
    y = np.linspace(0.0, W, 401)
    X, Y = np.meshgrid(x, y)
    from scipy.integrate import simpson

    C = walled_disk_concentration(X, Y, t, u, Du, 0.0, W)
    mass = simpson(simpson(C, x=x, axis=1), x=y)
    assert mass == pytest.approx(math.pi * 50.0 ** 2, rel=1e-6)
    free = disk_concentration(X, Y, t, u, Du)
    assert simpson(simpson(free, x=x, axis=1), x=y) < 0.9 * mass   # without walls it leaks
    a = np.linspace(0.0, 30.0, 7)
    xs = np.full_like(a, xc + 20.0)
    for wall in (0.0, W):                                # even about both walls
        lo = walled_disk_concentration(xs, wall - a, t, u, Du, 0.0, W)
        hi = walled_disk_concentration(xs, wall + a, t, u, Du, 0.0, W)
        assert np.max(np.abs(lo - hi)) < 1e-12
        eps = 1e-3
        grad = (walled_disk_concentration(xc, wall + eps, t, u, Du, 0, W)
                - walled_disk_concentration(xc, wall - eps, t, u, Du, 0, W)) / (2 * eps)
        free_grad = (disk_concentration(xc, wall + eps, t, u, Du)
                     - disk_concentration(xc, wall - eps, t, u, Du)) / (2 * eps)
        assert abs(grad) < 1e-9 and abs(free_grad) > 1e-5
    tight = walled_disk_concentration(X[::40, ::40], Y[::40, ::40], t, u, Du, 0, W, tol=1e-16)
    assert np.max(np.abs(tight - C[::40, ::40])) < 1e-12                # the sum converged
    assert len(image_centres(200.0, 0.0, W, t, Du)) > 3
    # Du = 0: the walls change nothing inside; walls raise the diffused edge
    assert np.array_equal(walled_disk_concentration(X, Y, t, u, 0.0, 0.0, W),
                          disk_concentration(X, Y, t, u, 0.0))
    from pipeline.exact.disk import leading_edge
    assert walled_leading_edge(t, u, Du, 0.01, 0.0, W) > leading_edge(t, u, Du, 0.01) + 1.0
    assert fraction_between(-1e9, 1e9, t, u, Du) == pytest.approx(1.0, abs=1e-12)
    assert fraction_between(250.0, 1e9, 0.0, u, 0.0) == pytest.approx(0.5, abs=1e-15)


# --------------------------------------------------------------------------- invariants

def _mound_run(d, scene, dx=0.1, extra=None, c_max=1.0, volume=(1.0, 1.0, 1.0),
               y_step=None, h_lin=None):
    g = dx if y_step is None else y_step
    xg = np.arange(0.0, 25.0 + 1e-9, dx)
    yg = np.arange(0.0, 5.0 + 1e-9, g)
    X, Y = np.meshgrid(xg, yg)
    times = (0.0, 2.0, 4.0)
    h = 0.7 * np.exp(-((X - 8) ** 2 + (Y - 2.5) ** 2)) if h_lin is None else h_lin(X, Y)
    if extra is not None:
        h = h + extra(X, Y)
    grid = {"h": np.array([h] * 3), "u": np.array([np.exp(-(Y - 2.5) ** 2)] * 3),
            "v": np.array([(Y - 2.5) * np.exp(-X)] * 3), "C": np.array([np.exp(-(X - 5) ** 2
                                                                         - (Y - 2.5) ** 2)] * 3)}
    n = 40
    cp = np.tile(np.linspace(0.0, 1.0, n)[:, None], 3)
    cp[-1, -1] = c_max
    part = {"x": np.tile(np.linspace(1, 9, n)[:, None], 3), "y": np.full((n, 3), 2.5),
            "h": np.full((n, 3), 0.5), "C": cp}
    return _write_run(d, scene, times, xg, yg, grid, part,
                      {"water_volume": list(volume), "solute_mass": [[2.0]] * 3})


def test_invariants_symmetric_then_not(tmp_path, scenes):
    _, sc = scenes
    scene = sc["mound"]
    m = run_metrics(_mound_run(tmp_path / "s", scene, volume=(1.0, 1.0, 1.0 + 1e-11)), scene)
    r = m[2.0]
    # the test grid's y (np.arange) is symmetric to round-off only
    assert max(r[f"symmetry_{v}"] for v in "huvc") < 1e-14
    assert r["symmetry_judged"] and not m[4.0]["symmetry_judged"]
    assert r["c_in_range"] and r["positive"] and r["c_max_initial"] == 1.0
    assert m[4.0]["volume_drift"] == pytest.approx(1e-11, rel=1e-4)
    bump = lambda X, Y: 1e-3 * np.exp(-((X - 12) ** 2 + (Y - 1.0) ** 2) / 0.1)   # noqa: E731
    a = run_metrics(_mound_run(tmp_path / "a", scene, extra=bump, c_max=1.0 + 1e-9), scene)
    assert a[2.0]["symmetry_h"] == pytest.approx(1e-3, rel=1e-9)
    assert a[2.0]["c_in_range"] and not a[4.0]["c_in_range"]      # 1e-9 over, at 4 s
    # a grid not symmetric about y = 2.5: the mirror is interpolated
    y = np.arange(0.0, 4.95, 0.1)
    f = np.exp(-(y[:, None] - 2.5) ** 2) * np.ones((1, 5))
    assert mirror_difference(f, y, 2.5) < 5e-3
    f[10] += 0.01                                        # y = 1.0 only
    assert mirror_difference(f, y, 2.5) >= 0.01 - 5e-3


def test_self_convergence_successive_differences(tmp_path, scenes):
    _, sc = scenes
    scene = sc["mound"]
    lin = lambda X, Y: 0.5 + 0.01 * X + 0.02 * Y                            # noqa: E731
    dirs, by_dir = [], {}
    for k, dx in enumerate((0.2, 0.1, 0.05)):
        ov = scene.with_overrides({"numerics.dx": dx})
        dirs.append(_mound_run(tmp_path / f"r{k}", ov, dx=dx,
                               h_lin=lambda X, Y, dx=dx: lin(X, Y) + 3.0 * dx ** 2))
        by_dir[dirs[-1]] = ov
    df = metrics_table(dirs, by_dir)
    assert set(df["exact"]) == {"invariants"}
    sd = successive_differences(df[df["t"] == 4.0], "h")
    assert list(sd["dx"]) == [0.2, 0.1]
    xc, yc = np.arange(0, 25 + 1e-9, 0.2), np.arange(0, 5 + 1e-9, 0.2)
    X, Y = np.meshgrid(xc, yc)
    den = np.sum(lin(X, Y) + 3.0 * 0.05 ** 2)
    assert sd["diff_l1"].iloc[0] == pytest.approx(3 * (0.04 - 0.01) * X.size / den, rel=1e-9)
    assert sd["ratio"].iloc[1] == pytest.approx(4.0, rel=1e-9)
    assert sd["observed_order"].iloc[1] == pytest.approx(2.0, rel=1e-9)


# --------------------------------------------------------------------------- report

def test_2d_case_and_sweep_pages(tmp_path, scenes):
    from pipeline.report.case_page import case_page
    from pipeline.report.measured import Measured
    from pipeline.report.runs import Job
    from pipeline.report.summary import case_lines, sweep_lines
    from pipeline.report.sweep_page import sweep_page

    path, sc = scenes
    d = _disk_run(tmp_path / "runs" / "disk", sc["disk"])
    rows = pd.DataFrame([{"scenario": "syn2d", "case": "disk", "sweep": "", "key": "disk",
                          "status": "completed", "error": "", "wall_s": 0.5,
                          "run_dir": str(d)}])
    job = Job("case", "syn2d", path, "disk", cases=["disk"], rows=rows)
    measured = Measured(lambda s: None)
    df = measured.measure(job)
    out = tmp_path / "reports"
    page, head = case_page(job, df, out, "test", measured, lambda s: None)
    text = page.read_text()
    assert "Leading edge" in text and "Maps" in text and "Centre-line" in text
    figs = sorted((out / "syn2d" / "figures").glob("*.png"))
    names = {f.name for f in figs}
    assert {"disk_map_h.png", "disk_map_C.png"} <= names
    assert sum(n.startswith("disk_centre_t") for n in names) == 3
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in figs)
    md = "\n".join(case_lines(head))
    assert "leading edge" in md and "paper 446" in md

    lin = lambda X, Y: 0.5 + 0.01 * X + 0.02 * Y                            # noqa: E731
    srows = []
    for k, dx in enumerate((0.2, 0.1, 0.05)):
        ov = sc["mound"].with_overrides({"numerics.dx": dx})
        r = _mound_run(tmp_path / "runs" / f"m{k}", ov, dx=dx,
                       h_lin=lambda X, Y, dx=dx: lin(X, Y) + 3.0 * dx ** 2)
        srows.append({"scenario": "syn2d", "case": "mound", "sweep": "dx", "key": f"m{k}",
                      "status": "completed", "error": "", "wall_s": 0.5, "run_dir": str(r),
                      "numerics.dx": dx})
    sjob = Job("sweep", "syn2d", path, "dx", rows=pd.DataFrame(srows))
    sdf = measured.measure(sjob)
    spage, summ = sweep_page(sjob, sdf, out, pd.DataFrame(), out / "peers.csv", lambda s: None)
    stext = spage.read_text()
    assert "Self-convergence" in stext
    assert (out / "syn2d" / "figures" / "sweep_dx_mound_self_convergence.png").is_file()
    lines = "\n".join(sweep_lines(summ, out, lambda s: None))
    assert "differences between successive resolutions" in lines and "order 2.00" in lines

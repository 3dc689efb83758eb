"""The solver in the plane: the same terms as on a line through the plane geometry, walls
along the sides of a box, the bed from a lattice of bottom particles, 2D output.

Judged by invariants and exact answers: a closed box keeps every particle inside, volume
and solute mass are conserved to round-off, a scene symmetric about its centre line stays
symmetric, the result does not depend on the thread count beyond round-off, still water
over a flat bed stays still, a plane bed's gradient is exact, and the rectangular dam
break converges toward Ritter along its centre line.
"""
import numba
import numpy as np
import pytest
import xarray as xr

from pipeline.output import read_particles
from pipeline.output.checks import cf_findings
from pipeline.runner import run_scene, run_to_files
from pipeline.scenario import Scene, load_scene
from pipeline.simulation import Simulation
from pipeline.simulation.model import build_model

CASE6 = "scenarios/case6_mound.toml"
DAM2D = "scenarios/dambreak_2d.toml"


def _box(**over):
    spec = {"name": "box", "domain": {"x": [0.0, 2.0], "y": [0.0, 1.0]},
            "water": [{"x": [0.0, 2.0], "surface": "0.5 + 0.2 * (x - 1.0)"}],
            "tracer": {"C": {"initial": [{"x": [0.0, 1.0], "value": 1.0}]}},
            "numerics": {"dx": 0.1}, "output": {"times": [1.0], "grid_dx": 0.05}}
    spec.update(over)
    return Scene.model_validate(spec)


def test_closed_box_keeps_every_particle_for_10000_steps():
    """Sloshing in a closed box (a tilted surface let go): the particle count never changes
    and no particle is ever outside the box; volume and solute mass stay exact."""
    sim = Simulation(_box(), progress=False)
    m = sim.model
    m.update()
    n0 = m.n_fluid()
    v0 = m.water_volume()
    c0 = m.solute_mass()
    dt = m.stable_dt(sim.cfl)
    for step in range(10_000):
        sim.advance(dt)
        dt = m.stable_dt(sim.cfl)
        if step % 500 == 0 or step == 9_999:
            x = m.p.x[: m.p.n]
            assert m.n_fluid() == n0
            assert x[:, 0].min() >= 0.0 and x[:, 0].max() <= 2.0
            assert x[:, 1].min() >= 0.0 and x[:, 1].max() <= 1.0
            assert np.isfinite(m.p.v[: m.p.n]).all() and (m.p.rho[: m.p.n] > 0).all()
    assert sim.time > 5.0                        # several sloshing periods
    assert m.water_volume() == pytest.approx(v0, rel=1e-13)
    np.testing.assert_allclose(m.solute_mass(), c0, rtol=1e-13)


def test_still_water_over_a_flat_bed_stays_still():
    r = run_scene(_box(water=[{"x": [0.0, 2.0], "depth": 0.5}]), progress=False)
    speed = np.hypot(r.particle_array("u"), r.particle_array("v"))
    assert np.nanmax(speed) < 1e-12
    np.testing.assert_allclose(r.particle_array("h")[:, -1], 0.5, rtol=1e-12)


def test_square_lattice_is_stable_at_the_plane_default_h():
    """Still water over a flat bed, positions perturbed by 1e-5 dx: at the plane's default
    h = 1.2 dx the perturbation decays (measured max |v| 1.7e-5 at 2 s, 4e-6 m/s at 8 s);
    at the paper's 1.3 the square lattice is unstable (4.9e-2 m/s at 8 s), which is why a
    plane scene defaults to 1.2 (``Scene._plane_defaults``)."""
    def max_speed(over):
        spec = {"name": "still", "domain": {"x": [0.0, 5.0], "y": [0.0, 5.0]},
                "water": [{"x": [0.0, 5.0], "depth": 1.0}],
                "numerics": {"dx": 0.1, **over}, "output": {"times": [8.0]}}
        sim = Simulation(Scene.model_validate(spec), progress=False)
        m = sim.model
        n = m.p.n
        m.p.x[:n] += 1e-5 * np.random.default_rng(0).standard_normal((n, 2))
        sim.run()
        return float(np.hypot(m.p.v[:n, 0], m.p.v[:n, 1]).max()), sim.model.scene

    v12, scene = max_speed({})
    assert scene.numerics.h_factor == 1.2
    assert v12 < 2e-5                            # decays from ~1e-4 m/s in the first steps
    v13, _ = max_speed({"h_factor": 1.3})
    assert v13 > 100 * v12


def test_plane_floor_on_h_keeps_the_next_row():
    """A plane's default h_min_factor is 0.6 (0.2 on a line; a scene's own value is kept):
    0.6 h0 = 0.72 dx keeps the next row of a lattice squeezed along x in the support, where
    0.42 h0 would not (the extremes matrix's 2D bore over h_r / h_l = 0.05 is the check)."""
    spec = {"name": "s", "domain": {"x": [0.0, 5.0], "y": [0.0, 1.0]},
            "water": [{"x": [0.0, 5.0], "depth": 1.0}], "numerics": {"dx": 0.1},
            "output": {"times": [1.0]}}
    num = Scene.model_validate(spec).numerics
    assert num.h_min_factor == 0.6 and 2.0 * num.h_min_factor * num.h_factor > 1.0
    spec["numerics"]["h_min_factor"] = 0.3
    assert Scene.model_validate(spec).numerics.h_min_factor == 0.3
    del spec["domain"]["y"], spec["numerics"]["h_min_factor"]
    assert Scene.model_validate(spec).numerics.h_min_factor == 0.2


def test_plane_bed_gradient_is_exact():
    m = build_model(_box(bed={"elevation": "0.03 * x - 0.02 * y"},
                         water=[{"x": [0.0, 2.0], "surface": 1.0}]))
    n = m.p.n
    np.testing.assert_allclose(m.p.grad_b[:n, 0], 0.03, atol=1e-13)
    np.testing.assert_allclose(m.p.grad_b[:n, 1], -0.02, atol=1e-13)
    np.testing.assert_allclose(m.p.b[:n], 0.03 * m.p.x[:n, 0] - 0.02 * m.p.x[:n, 1], atol=1e-13)


@pytest.fixture(scope="module")
def mound():
    """Case 6 coarse (dx = 0.2 m) to t = 2 s: the dam break reaches the cone."""
    scene = load_scene(CASE6, "du0", ["numerics.dx=0.2", "output.times=[1.0, 2.0]",
                                      "output.grid_dx=0.2"])
    return scene, run_scene(scene, progress=False)


def test_mound_conserves_volume_and_solute_and_keeps_bounds(mound):
    scene, r = mound
    d = r.diagnostics
    vol = np.array(d["water_volume"])
    mass = np.array(d["solute_mass"])[:, 0]
    assert np.abs(vol / vol[0] - 1.0).max() < 1e-12
    assert np.abs(mass / mass[0] - 1.0).max() < 1e-12
    assert min(c[0] for c in d["c_min"]) >= 0.0 and max(c[0] for c in d["c_max"]) <= 1.0
    assert np.nanmin(r.particle_array("h")) > 0.0
    assert r.terms.count("bed_slope_bottom_particles") == 1


def test_mound_stays_symmetric_about_its_centre_line(mound):
    """The scene is symmetric about y = 2.5 m; the bed lattice is centred on the domain, so
    only round-off (amplified by the dam-break front) breaks it."""
    scene, r = mound
    h = r.grid_array("h")
    assert r.grid_y[0] + r.grid_y[-1] == pytest.approx(5.0)
    for k in range(h.shape[0]):
        assert np.nanmax(np.abs(h[k] - h[k, ::-1])) < 1e-6
        np.testing.assert_array_equal(np.isnan(h[k]), np.isnan(h[k, ::-1]))


def test_thread_count_changes_nothing_beyond_round_off():
    scene = load_scene(CASE6, "du0", ["numerics.dx=0.1", "output.times=[0.3]"])
    limit = numba.config.NUMBA_NUM_THREADS
    if limit < 2:
        pytest.skip("needs 2 numba threads")
    out = []
    for threads in (1, 2):
        sim = Simulation(scene, progress=False)
        assert sim.model.p.n >= 4000                  # above SERIAL_BELOW: threads are used
        import pipeline.simulation.run as run_mod
        old = run_mod.SERIAL_BELOW
        try:
            numba.set_num_threads(threads)
            run_mod.SERIAL_BELOW = 0 if threads > 1 else 10 ** 9
            sim.run()
        finally:
            run_mod.SERIAL_BELOW = old
            numba.set_num_threads(limit)
        p = sim.model.p
        out.append((p.x[: p.n].copy(), p.rho[: p.n].copy()))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-10)


def test_a_run_uses_no_more_threads_than_its_caller_allows(monkeypatch):
    """A sweep's task sets its share of the cores (``numba.set_num_threads``) before it
    runs a scene: the step loop keeps to it above SERIAL_BELOW (it used to switch to the
    process's whole pool, NUMBA_NUM_THREADS), uses one thread below, and gives the caller
    back its setting."""
    import pipeline.simulation.run as run_mod
    from pipeline.simulation.run import Callback
    from pipeline.simulation.schedules import IterationInterval

    limit = numba.config.NUMBA_NUM_THREADS
    if limit < 2:
        pytest.skip("needs 2 numba threads")
    scene = load_scene("scenarios/case5_dambreak.toml", "dry_bed",
                       ["numerics.dx=0.5", "output.times=[0.2]"])
    for serial_below, allowed, used in ((0, 1, 1), (0, limit, limit), (10 ** 9, limit, 1)):
        monkeypatch.setattr(run_mod, "SERIAL_BELOW", serial_below)
        seen = []
        sim = Simulation(scene, progress=False)
        sim.callbacks["threads"] = Callback(lambda s: seen.append(numba.get_num_threads()),
                                            IterationInterval(1))
        try:
            numba.set_num_threads(allowed)
            sim.run()
            assert numba.get_num_threads() == allowed
        finally:
            numba.set_num_threads(limit)
        assert len(seen) >= sim.step > 1 and set(seen) == {used}


def test_2d_files_are_cf_clean_and_read_back(tmp_path, mound):
    scene, mem = mound
    paths = run_to_files(scene, tmp_path, progress=False)
    for kind in ("particles", "grid"):
        f = cf_findings(paths[kind])
        assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]
    with xr.open_dataset(paths["grid"], decode_times=False) as ds:
        assert ds["h"].dims == ("time", "y", "x")
        np.testing.assert_array_equal(ds["h"].values, mem.grid_array("h"))
        np.testing.assert_array_equal(ds["v"].values, mem.grid_array("v"))
    # the mound's front particles split, so the file is a ragged array of trajectories
    with xr.open_dataset(paths["particles"], decode_times=False) as raw:
        assert raw.attrs["featureType"] == "trajectory" and "obs" in raw.dims
    ds = read_particles(paths["particles"], decode_times=False)
    assert ds["mass"].attrs["units"] == "kg"
    np.testing.assert_array_equal(ds["y"].values, mem.particle_array("y"))


def _centre_line(dx, split, t=0.5):
    """The ritter_2d judge's record at t of the 2D dam break at spacing dx (grid centre line)."""
    import tempfile

    from pipeline.compare import run_metrics

    scene = load_scene(DAM2D, "dry_bed", [f"numerics.dx={dx}", f"output.times=[{t}]",
                                          f"numerics.split={split}"])
    with tempfile.TemporaryDirectory() as d:
        paths = run_to_files(scene, d, progress=False)
        return run_metrics(paths["summary"].parent, scene)[t], paths


def test_rectangular_dam_break_converges_to_ritter():
    """Free-slip side walls keep the flow uniform across the box, so until the rarefaction
    reflected from the back wall returns (0.76 s) the exact depth is Ritter's. Measured
    (rel. L1 of depth on the grid's centre line over the exact wetted part, t = 0.5 s):
    with splitting 2.70 % (dx = 0.1 m), 1.65 % (0.05), 0.91 % (0.025); without, 6.0, 5.5,
    5.4 %: the front particles stretch along the flow only, lose their neighbours along it
    and stall, and refinement does not help (PySPH: 1.25 % at 0.05, 0.79 % at 0.025). The
    issue's 1 % at dx = 0.05 m is not met; at 0.025 m it is."""
    r1, _ = _centre_line(0.1, 1.5)
    r2, _ = _centre_line(0.05, 1.5)
    assert r2["l1_h"] < 0.02
    assert r2["l1_h"] < 0.75 * r1["l1_h"]        # converging (order ~0.7)
    off, _ = _centre_line(0.05, 0.0)
    assert r2["l1_h"] < 0.5 * off["l1_h"]        # splitting is what makes it converge
    assert abs(r2["front_err_grid_dx"]) < abs(off["front_err_grid_dx"])


def test_splitting_keeps_volume_solute_and_momentum_and_is_recorded():
    """Each split replaces a particle by seven with its velocity and concentration and
    masses summing to its own: volume and solute mass exact, the run lists the term and
    counts the splits."""
    scene = load_scene(DAM2D, "dry_bed", ["numerics.dx=0.1", "output.times=[0.25, 0.5]"])
    sim = Simulation(scene, progress=False)
    m = sim.model
    v0, c0 = m.water_volume(), m.solute_mass()
    sim.run()
    assert sim.diagnostics["split_particles"] > 0
    assert "particle_splitting" in sim.terms
    assert m.n_fluid() == 200 + 6 * sim.diagnostics["split_particles"]
    assert m.water_volume() == pytest.approx(v0, rel=1e-13)
    np.testing.assert_allclose(m.solute_mass(), c0, rtol=1e-13)
    n = m.p.n
    assert m.p.x[:n, 1].min() >= 0.0 and m.p.x[:n, 1].max() <= 1.0


def test_case3_normal_flow_through_open_sections_carries_the_disk():
    """Case 3 with Du = 0 at dx = 10 m: inflow and outflow sections across the channel keep
    the normal flow (u = d^(2/3) S^(1/2) / n = 2.926 m/s at d = 5 m) uniform on the grid to
    1 % (the issue's band) over [100, 900] m, and the disk's leading edge moves with it:
    within one spacing of the exact edge, its mass unchanged, C in [0, 1]."""
    from pipeline.compare import run_metrics

    scene = load_scene("scenarios/case3_disk.toml", "du0",
                       ["output.times=[50.0, 120.0, 200.0]"])
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        paths = run_to_files(scene, d, progress=False)
        rec = run_metrics(paths["summary"].parent, scene)
    for t in (50.0, 120.0, 200.0):
        r = rec[t]
        assert r["h_dev_grid"] < 0.01 and r["u_dev_grid"] < 0.01, r
        assert abs(r["leading_edge_grid"] - r["leading_edge_exact"]) <= 10.0
        assert r["mass_drift"] == pytest.approx(0.0, abs=1e-12)
        assert r["c_min"] >= 0.0 and r["c_max"] <= 1.0


def test_dry_front_around_an_island_splits_outside_it_and_grids_no_water_inside():
    """A dam break over a dry bed runs at an island: particles split at the front, but
    none whose daughters would land in the island; no particle ever inside it, no grid
    value inside it, the volume exact."""
    spec = {"name": "isl", "domain": {"x": [0.0, 3.0], "y": [0.0, 1.0]},
            "walls": [{"polygon": [[1.6, 0.4], [2.0, 0.4], [2.0, 0.6], [1.6, 0.6]]}],
            "water": [{"x": [0.0, 1.0], "depth": 0.5}], "numerics": {"dx": 0.05},
            "output": {"times": [0.4, 0.8], "grid_dx": 0.05}}
    r = run_scene(Scene.model_validate(spec), progress=False)
    assert r.diagnostics["split_particles"] > 0
    x, y = r.particle_array("x"), r.particle_array("y")
    inside = (x > 1.6) & (x < 2.0) & (y > 0.4) & (y < 0.6)
    assert not inside.any()
    gx, gy = np.meshgrid(r.grid_x, r.grid_y)
    solid = (gx > 1.6) & (gx < 2.0) & (gy > 0.4) & (gy < 0.6)
    for name in ("h", "u", "v"):
        assert np.isnan(r.grid_array(name)[:, solid]).all()
    assert np.isfinite(r.grid_array("h")[-1][~solid]).sum() > 0.8 * (~solid).sum()
    np.testing.assert_allclose(r.diagnostics["water_volume"], 0.5, rtol=1e-13)

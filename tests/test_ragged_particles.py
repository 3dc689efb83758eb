"""Particle files where particles enter and leave through open sections (issue 8): an
indexed ragged array of trajectories, streamed, CF-clean, read by ``read_particles`` into
the same values as the in-memory run; fixed particle sets keep the (trajectory, time) array.
"""
import warnings

import numpy as np
import pytest
import xarray as xr

from pipeline.output import attrs_for, particle_layout, particle_records, read_particles
from pipeline.output.checks import cf_findings, ragged_findings
from pipeline.output.streaming import ParticleWriter
from pipeline.runner import run_scene, run_to_files
from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
from test_streaming import interrupt_run_to_files

CHANNEL_1D = """\
title = "Open channel, 1D (test)"
[defaults.domain]
x = [0.0, 2000.0]
left = "inflow"
right = "outflow"
[defaults.bed]
elevation = "0.5 - 0.0001 * x"
manning_n = 0.01
[[defaults.water]]
x = [0.0, 2000.0]
depth = 0.5
velocity = 0.5
[defaults.boundary.left]
velocity = 0.5
tracer.C = 1.0
[defaults.boundary.right]
depth = 0.5
[defaults.tracer.C]
Du = 1.0
initial = [{x = [500.0, 800.0], value = 1.0}]
[defaults.numerics]
dx = 50.0
[defaults.output]
times = [400.0, 800.0, 1200.0, 1600.0]
grid_dx = 25.0
[[case]]
name = "open"
"""

# a tiny case 3: a tracer disk carried through a channel with inflow and outflow sections
CHANNEL_2D = """\
title = "Open channel, 2D (tiny case 3, test)"
[defaults.domain]
x = [0.0, 200.0]
y = [0.0, 40.0]
left = "inflow"
right = "outflow"
[defaults.bed]
elevation = "1.0 - 0.001 * x"
manning_n = 0.0316
[[defaults.water]]
x = [0.0, 200.0]
depth = 5.0
velocity = 2.929
[defaults.boundary.left]
velocity = 2.929
tracer.C = 0.0
[defaults.boundary.right]
depth = 5.0
[defaults.tracer.C]
initial = [{x = [40.0, 80.0], y = [0.0, 40.0], value = "where((x - 60.0)**2 + (y - 20.0)**2 <= 400.0, 1.0, 0.0)"}]
[defaults.numerics]
dx = 10.0
[defaults.output]
times = [10.0, 20.0, 30.0]
grid_dx = 10.0
[[case]]
name = "open"
"""

SCENES = {"1d": CHANNEL_1D, "2d": CHANNEL_2D}


@pytest.fixture(scope="module", params=sorted(SCENES))
def run(request, tmp_path_factory):
    """The scene, its in-memory run and the files of the same run with both particle
    layouts (``ragged``: the default for open sections; ``array``: forced)."""
    d = tmp_path_factory.mktemp(f"ragged{request.param}")
    (d / "scene.toml").write_text(SCENES[request.param])
    scene = load_scene(d / "scene.toml", "open")
    mem = run_scene(scene, progress=False)
    sim = Simulation(scene, progress=False)
    writers = {"ragged": ParticleWriter(d / "ragged.nc", sim.output_schedule),
               "array": ParticleWriter(d / "array.nc", sim.output_schedule, layout="array")}
    sim.output_writers.update(writers)
    sim.run()
    files = {k: w.written for k, w in writers.items()}
    files["run"] = run_to_files(scene, d / "runs", progress=False)["particles"]
    assert not list(d.rglob("*.part*"))          # nothing left of the streaming
    return scene, mem, files


def test_open_sections_make_particles_enter_and_leave(run):
    _, mem, _ = run
    first, last = set(mem.record_ids[0]), set(mem.record_ids[-1])
    assert last - first and first - last


def test_ragged_file_is_cf_clean(run):
    _, _, files = run
    for kind in ("ragged", "run"):
        f = cf_findings(files[kind])
        assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]
        assert f["skipped"] == ["check_domain_variables"]   # crashes on ragged files
        assert ragged_findings(files[kind]) == []
    f = cf_findings(files["array"])
    assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]
    assert f["skipped"] == []


def test_ragged_findings_catch_a_broken_structure(run, tmp_path):
    import netCDF4
    import shutil

    _, _, files = run
    bad = tmp_path / "bad.nc"
    shutil.copy(files["ragged"], bad)
    with netCDF4.Dataset(bad, "a") as nc:
        nc["trajectory_index"].instance_dimension = "obs"
        nc["trajectory_index"][0] = len(nc.dimensions["trajectory"])
    found = " ".join(ragged_findings(bad))
    assert "instance_dimension" in found and "outside" in found
    assert cf_findings(bad)["high"] >= 2


def test_ragged_layout_on_disk(run):
    scene, mem, files = run
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with xr.open_dataset(files["run"]) as ds:
            assert ds.attrs["featureType"] == "trajectory"
            assert particle_layout(ds) == "ragged"
            assert set(ds["h"].dims) == {"obs"} and ds["x"].dims == ("obs",)
            assert ds["trajectory_id"].dims == ("trajectory",)
            assert ds["trajectory_id"].attrs["cf_role"] == "trajectory_id"
            assert ds["trajectory_index"].attrs["instance_dimension"] == "trajectory"
            assert ds["h"].encoding["coordinates"] == ("time x y" if scene.ndim == 2 else "time x")
            # no padding: one observation per particle present at each output time
            assert ds.sizes["obs"] == sum(ids.size for ids in mem.record_ids)
            assert ds.sizes["trajectory"] == mem.all_ids.size
            assert ds.sizes["output"] == len(mem.times)
            assert ds.sizes["obs"] < mem.all_ids.size * len(mem.times)
            t = (ds["output_time"].values - np.datetime64("2000-01-01")) / np.timedelta64(1, "s")
            np.testing.assert_allclose(t, mem.times, rtol=0, atol=1e-6)
            for name in ds.variables:
                if name in ("time", "output_time"):      # units decoded into encoding
                    continue
                expected = attrs_for("trajectory" if name == "trajectory_id" else name)
                expected.pop("axis", None)
                if scene.ndim == 2 and name == "mass":
                    expected["units"] = "kg"
                got = {k: v for k, v in ds[name].attrs.items() if k in expected}
                assert got == expected, name


def test_read_particles_gives_the_in_memory_run(run):
    scene, mem, files = run
    for kind in ("ragged", "array", "run"):
        ds = read_particles(files[kind], decode_times=False)
        assert ds["h"].dims == ("trajectory", "time")
        np.testing.assert_array_equal(ds["trajectory"].values, mem.all_ids)
        np.testing.assert_array_equal(ds["time"].values, mem.times)
        for name in mem.particles:
            np.testing.assert_allclose(ds[name].values, mem.particle_array(name),
                                       rtol=1e-15, atol=0, equal_nan=True, err_msg=name)
    # both layouts read alike, attributes included
    a = read_particles(files["array"])
    r = read_particles(files["ragged"])
    assert a["time"].dtype == r["time"].dtype and (a["time"].values == r["time"].values).all()
    for name in a.variables:
        assert r[name].attrs == a[name].attrs, name
        np.testing.assert_array_equal(r[name].values, a[name].values)
    assert r["h"].encoding["coordinates"] == a["h"].encoding["coordinates"]


def test_particle_records_one_output_time_at_a_time(run):
    _, mem, files = run
    for kind in ("ragged", "array"):
        recs = list(particle_records(files[kind]))
        assert [t for t, _, _ in recs] == mem.times
        for j, (_, ids, fields) in enumerate(recs):
            order = np.argsort(mem.record_ids[j])
            np.testing.assert_array_equal(np.sort(ids), mem.record_ids[j][order])
            mine = np.argsort(ids)
            for name in mem.particles:
                np.testing.assert_allclose(fields[name][mine], mem.particles[name][j][order],
                                           rtol=1e-15, atol=0, err_msg=name)


def test_the_ragged_file_is_smaller_than_the_padded_array(run):
    """Not a CF rule: what the layout is for. Padding compresses well, so this holds only
    roughly in bytes; the observation count above is the exact statement."""
    _, mem, files = run
    present = sum(ids.size for ids in mem.record_ids)
    padded = mem.all_ids.size * len(mem.times)
    assert present < padded
    assert files["ragged"].stat().st_size < files["array"].stat().st_size * 1.5


def test_interrupted_run_leaves_a_readable_ragged_file(run, tmp_path):
    scene, mem, _ = run
    d = interrupt_run_to_files(scene, tmp_path, mem.times[2])
    part = d / "particles.partial.nc"
    assert part.exists() and not (d / "particles.nc").exists()
    ds = read_particles(part, decode_times=False)
    assert ds.attrs["status"] == "interrupted"
    k = ds.sizes["time"]
    assert 2 <= k <= 3
    np.testing.assert_array_equal(ds["time"].values, mem.times[:k])
    ids = np.unique(np.concatenate(mem.record_ids[:k]))
    np.testing.assert_array_equal(ds["trajectory"].values, ids)
    for name in mem.particles:
        expected = mem.particle_array(name)[np.searchsorted(mem.all_ids, ids), :k]
        np.testing.assert_allclose(ds[name].values, expected, rtol=1e-15, atol=0,
                                   equal_nan=True, err_msg=name)
    f = cf_findings(part)
    assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]


def test_closed_domain_keeps_the_trajectory_time_array(tmp_path):
    scene = load_scene("scenarios/case5_dambreak.toml", "dry_bed",
                       ["numerics.dx=1.0", "output.times=[1.0, 2.0]"])
    mem = run_scene(scene, progress=False)
    path = run_to_files(scene, tmp_path, progress=False)["particles"]
    with xr.open_dataset(path, decode_times=False) as ds:
        assert particle_layout(ds) == "array"
        assert ds["h"].dims == ("trajectory", "time")
        raw = ds.load()
    got = read_particles(path, decode_times=False)
    assert got.identical(raw)
    np.testing.assert_array_equal(got["h"].values, mem.particle_array("h"))

"""Output writers that stream to netCDF while the run goes, callbacks on schedules.

The streamed files must hold exactly what the in-memory records hold (particles entering
and leaving through open sections included), pass compliance-checker, and survive an
interrupted run as readable partial files.
"""
import json

import numpy as np
import pytest
import xarray as xr

from pipeline.output import read_particles
from pipeline.output.checks import cf_findings
from pipeline.runner import file_writers, run_scene, run_to_files
from pipeline.scenario import load_scene
from pipeline.simulation import Callback, IterationInterval, Simulation, TimeInterval

CASE1 = "scenarios/case1_tophat.toml"
CASE5 = "scenarios/case5_dambreak.toml"


def _open_scene():
    """Top hat through open sections, coarse: particles enter and leave between outputs."""
    return load_scene(CASE1, "tophat", ["numerics.dx=250.0",
                                        "output.times=[2000.0, 4000.0, 6000.0, 8000.0]"])


def test_streamed_files_hold_the_in_memory_records_and_pass_cf():
    scene = _open_scene()
    mem = run_scene(scene, progress=False)
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        paths = run_to_files(scene, d, progress=False)
        for kind in ("particles", "grid"):
            f = cf_findings(paths[kind])
            assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]
        with xr.open_dataset(paths["particles"], decode_times=False) as ds:
            assert ds["trajectory_index"].attrs["instance_dimension"] == "trajectory"
        ds = read_particles(paths["particles"], decode_times=False)
        ids = ds["trajectory"].values
        assert np.all(np.diff(ids) > 0)
        np.testing.assert_array_equal(ids, mem.all_ids)
        for name in ("x", "u", "h", "C", "mass", "sml"):
            np.testing.assert_array_equal(ds[name].values, mem.particle_array(name))
        np.testing.assert_array_equal(ds["time"].values, mem.times)
        with xr.open_dataset(paths["grid"], decode_times=False) as ds:
            np.testing.assert_array_equal(ds["x"].values, mem.grid_x)
            for name in ("h", "u", "b", "eta", "C"):
                np.testing.assert_array_equal(ds[name].values, mem.grid_array(name))
    # particles did enter: ids beyond the initial ones appear at later outputs
    n0 = np.isfinite(mem.particle_array("x")[:, 0]).sum()
    assert mem.all_ids.size > n0


def interrupt_run_to_files(scene, out_dir, at):
    """``run_to_files`` interrupted (KeyboardInterrupt) at the first output time >= ``at``;
    returns the run directory."""
    def stop(sim):
        if sim.time >= at:
            raise KeyboardInterrupt

    orig = Simulation.__init__

    def init(self, *a, **k):
        orig(self, *a, **k)
        self.callbacks["stop"] = Callback(stop, self.output_schedule)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Simulation, "__init__", init)
        with pytest.raises(KeyboardInterrupt):
            run_to_files(scene, out_dir, progress=False)
    return out_dir / scene.key()


def test_interrupted_run_leaves_readable_partial_files(tmp_path):
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0",
                                         "output.times=[0.5, 1.0, 1.5, 2.0]"])
    d = interrupt_run_to_files(scene, tmp_path, 1.0)
    summary = json.loads((d / "run.json").read_text())
    assert summary["status"] == "interrupted"
    assert not (d / "grid.nc").exists() and not (d / "particles.nc").exists()
    for name in ("grid.partial.nc", "particles.partial.nc"):
        with xr.open_dataset(d / name, decode_times=False) as ds:
            assert ds.attrs["status"] == "interrupted"
            np.testing.assert_array_equal(ds["time"].values, [0.0, 0.5, 1.0][: ds.sizes["time"]])
            assert ds.sizes["time"] >= 2
    ds = read_particles(d / "particles.partial.nc", decode_times=False)
    assert ds.attrs["status"] == "interrupted" and ds.sizes["time"] >= 2
    # and it is redone, not skipped, next time
    res = run_to_files(scene, tmp_path, progress=False)
    assert not res["skipped"] and (d / "grid.nc").exists()


def test_schedules_in_steps_and_in_model_time(tmp_path):
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0", "output.times=[2.0]"])
    sim = Simulation(scene, progress=False)
    steps, times = [], []
    sim.callbacks["every_3"] = Callback(lambda s: steps.append(s.step), IterationInterval(3))
    sim.callbacks["every_0.3s"] = Callback(lambda s: times.append(s.time), TimeInterval(0.3))
    w = file_writers(sim, tmp_path)["grid"]
    w.schedule = TimeInterval(0.25)
    sim.output_writers["grid"] = w
    sim.run()
    assert steps[0] == 0 and all(s % 3 == 0 for s in steps[1:-1]) and steps[-1] == sim.step
    assert len(steps) == 1 + sim.step // 3 + (sim.step % 3 != 0)
    np.testing.assert_allclose(times, [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8, 2.0], atol=1e-12)
    with xr.open_dataset(w.written, decode_times=False) as ds:
        np.testing.assert_allclose(ds["time"].values, np.arange(9) * 0.25, atol=1e-12)
    assert sim.times == [0.0, 2.0]          # the scene's own output times

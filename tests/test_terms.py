"""'Model only what a scene requires': the terms are chosen from the scene and recorded."""
import numpy as np
import pytest
import xarray as xr

import pipeline.simulation.diffusion as diffusion_mod
import pipeline.simulation.model as model_mod
from pipeline.output.checks import cf_findings
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene
from pipeline.runner import run_scene

CASE5 = "scenarios/case5_dambreak.toml"
GUARDED = ("bed_at_particles", "add_bed_slope", "kick_with_friction", "diffusion_rate",
           "kick_scalar")


def _forbid(monkeypatch, names):
    calls = []

    def make(name):
        def boom(*a, **k):
            calls.append(name)
            raise AssertionError(f"kernel {name} called by a scene that does not need it")
        return boom

    for name in names:
        where = [mod for mod in (model_mod, diffusion_mod) if hasattr(mod, name)]
        assert where, f"kernel {name} is called from neither module: the guard would miss it"
        for mod in where:
            monkeypatch.setattr(mod, name, make(name))
    return calls


def test_flat_frictionless_du0_never_calls_bed_friction_or_diffusion(monkeypatch):
    calls = _forbid(monkeypatch, GUARDED)
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0"])
    r = run_scene(scene, progress=False)
    assert calls == []
    assert r.terms == ["density_summation_variable_h", "pressure_variational",
                       "artificial_viscosity", "tracer_advection", "wall_mirror_particles"]


def test_guard_is_effective_when_the_scene_needs_the_terms(monkeypatch):
    """The same guard trips on a scene with a bed, friction and diffusion."""
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0", "bed.elevation=\"0.01*x\"",
                                          "bed.manning_n=0.03", "tracer.C.Du=0.01"])
    r = run_scene(scene, progress=False)
    assert {"bed_slope_bottom_particles", "manning_friction_semi_implicit",
            "tracer_diffusion:C"} <= set(r.terms)
    calls = _forbid(monkeypatch, GUARDED)
    with pytest.raises(AssertionError):
        run_scene(scene, progress=False)
    assert calls


def test_no_tracer_no_transport():
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0"])
    scene = scene.model_copy(update={"tracer": {}})
    r = run_scene(scene, progress=False)
    assert not any(t.startswith("tracer") for t in r.terms)
    assert "C" not in r.grid


def test_real_run_files_pass_cf_checker_and_record_terms(tmp_path):
    scene = load_scene(CASE5, "dry_bed", ["numerics.dx=1.0"])
    paths = run_to_files(scene, tmp_path)
    for kind in ("particles", "grid"):
        f = cf_findings(paths[kind])
        assert f["high"] == 0 and f["medium"] == 0 and f["errors"] == 0, f["messages"]
        with xr.open_dataset(paths[kind]) as ds:
            assert ds.attrs["terms"].split(", ") == run_scene(scene, progress=False).terms
            assert ds.attrs["run_key"] == scene.key()
            assert ds["h"].attrs["units"] == "m"
            t = (ds["time"].values - np.datetime64("2000-01-01")) / np.timedelta64(1, "s")
            assert list(t) == [0.0, 2.0]
    with xr.open_dataset(paths["grid"]) as ds:
        h = ds["h"].isel(time=-1).values
        x = ds["x"].values
        assert np.isnan(h[x > 40.0]).all()      # dry: missing, not zero
        assert np.isfinite(h[x < 20.0]).all()
    assert not list(tmp_path.rglob("*.part"))

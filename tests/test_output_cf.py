"""CF-1.11 output: compliance-checker, xarray round trip, atomic writes."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import xarray as xr

import pipeline
from pipeline.output import (
    VARIABLES,
    attrs_for,
    netcdf_attr_value,
    tracer_attrs,
    write_grid,
    write_particles,
)
from pipeline.output.checks import cf_findings, format_findings

T = np.array([0.0, 0.25, 0.5, 1.0, 2.0])
IDS = np.array([7, 2, 5, 11])  # deliberately not sorted
PARAMS = {"g": 9.81, "Du": 1e-3, "scheme": "wendland"}
ATTRS = {
    "scenario_id": "dam-break-wet",
    "case": "dambreak",
    "run_key": "0123abcd",
    "parameters": json.dumps(PARAMS, sort_keys=True),
    "terms": ["advection", "diffusion"],
    "adaptive_dt": True,
    "unused": None,
}


def _particle_fields(two_d: bool = False) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    shape = (IDS.size, T.size)
    x = np.cumsum(rng.uniform(0.1, 0.2, shape), axis=1) + np.arange(IDS.size)[:, None]
    fields = {
        "x": x,
        "h": rng.uniform(0.1, 1.0, shape),
        "u": rng.normal(size=shape),
        "mass": np.full(shape, 2.5),
        "rho": rng.uniform(100, 1000, shape),
        "sml": np.full(shape, 0.05),
        "C": rng.uniform(0, 1, shape),
    }
    if two_d:
        fields["y"] = rng.uniform(0, 1, shape)
        fields["v"] = rng.normal(size=shape)
    # particle 2 leaves after t=0.5; particle 11 enters at t=0.5
    absent = np.zeros(shape, bool)
    absent[1, 3:] = True
    absent[3, :2] = True
    for arr in fields.values():
        arr[absent] = np.nan
    return fields


def _grid_fields(ny: int | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    x = np.linspace(0.0, 10.0, 11)
    shape = (T.size, x.size) if ny is None else (T.size, ny, x.size)
    b = np.zeros(shape)
    h = np.ones(shape)
    h[..., -3:] = np.nan  # dry points
    fields = {
        "h": h,
        "u": np.full(shape, 0.3),
        "b": b,
        "eta": h + b,
        "manning_n": np.full(shape, 0.03),
        "C": np.where(np.isnan(h), np.nan, 0.5),
    }
    if ny is not None:
        fields["v"] = np.zeros(shape)
    return x, fields


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cf")
    out = {}
    out["particles"] = write_particles(
        d / "run" / "particles.nc", time=T, ids=IDS, fields=_particle_fields(), attrs=ATTRS
    )
    out["particles2d"] = write_particles(
        d / "particles2d.nc",
        time=T,
        ids=IDS,
        fields=_particle_fields(two_d=True),
        attrs=ATTRS,
        field_attrs={"mass": {"units": "kg", "comment": None}},
    )
    x, fields = _grid_fields()
    out["grid"] = write_grid(d / "grid.nc", time=T, x=x, fields=fields, attrs=ATTRS)
    x, fields = _grid_fields(ny=3)
    out["grid2d"] = write_grid(
        d / "grid2d.nc", time=T, x=x, y=np.array([0.0, 0.5, 1.0]), fields=fields, attrs=ATTRS
    )
    return out


# --------------------------------------------------------------------------
# compliance
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["particles", "particles2d", "grid", "grid2d"])
def test_cf_compliance(files, kind):
    findings = cf_findings(files[kind])
    report = format_findings(findings)
    print(f"{kind}: {report}")
    assert findings["errors"] == 0, report
    assert findings["high"] == 0, report
    assert findings["medium"] == 0, report


def test_cf_findings_catches_problems(tmp_path):
    """The helper really reports failures (xarray's defaults break CF)."""
    ds = xr.Dataset(
        {"h": (("time", "x"), np.ones((2, 3)))},
        coords={"time": [0.0, 1.0], "x": [0.0, 1.0, 2.0]},
        attrs={"Conventions": "CF-1.11"},
    )
    ds.to_netcdf(tmp_path / "bad.nc")
    findings = cf_findings(tmp_path / "bad.nc")
    assert findings["high"] > 0
    assert any("_FillValue" in m for m in findings["messages"])


# --------------------------------------------------------------------------
# xarray round trip
# --------------------------------------------------------------------------
def _open(path) -> xr.Dataset:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return xr.open_dataset(path).load()


def test_particles_round_trip(files):
    ds = _open(files["particles"])
    expected_t = np.datetime64("2000-01-01T00:00:00", "ns") + (T * 1e9).astype("timedelta64[ns]")
    np.testing.assert_array_equal(ds["time"].values, expected_t)
    assert ds["time"].encoding["units"] == "seconds since 2000-01-01 00:00:00"
    assert ds["time"].encoding["calendar"] == "proleptic_gregorian"
    assert ds["time"].attrs["units_metadata"] == "leap_seconds: none"

    order = np.argsort(IDS)
    np.testing.assert_array_equal(ds["trajectory"].values, IDS[order])
    assert ds["trajectory"].attrs["cf_role"] == "trajectory_id"
    assert ds.attrs["featureType"] == "trajectory"
    assert "x" in ds.coords and ds["x"].dims == ("trajectory", "time")

    fields = _particle_fields()
    for name, arr in fields.items():
        np.testing.assert_array_equal(ds[name].values, arr[order], err_msg=name)
        expected = attrs_for(name)
        expected.pop("axis", None)
        for key, value in expected.items():
            assert ds[name].attrs[key] == value, (name, key)
    assert ds["h"].encoding["coordinates"] == "time x"
    # a particle absent at some times is NaN there, present elsewhere
    assert np.isnan(ds["h"].sel(trajectory=2).values[3:]).all()
    assert np.isfinite(ds["h"].sel(trajectory=2).values[:3]).all()
    assert ds["C"].attrs["units"] == "kg m-3"


def test_particles_2d_overrides(files):
    ds = _open(files["particles2d"])
    assert ds["mass"].attrs["units"] == "kg"
    assert "comment" not in ds["mass"].attrs
    assert ds["h"].encoding["coordinates"] == "time x y"
    assert VARIABLES["mass"]["units"] == "kg m-1"  # registry untouched


def test_grid_round_trip(files):
    ds = _open(files["grid"])
    assert ds["h"].dims == ("time", "x")
    assert ds["x"].attrs == dict(attrs_for("x"))
    assert "_FillValue" not in ds["x"].encoding or ds["x"].encoding["_FillValue"] is None
    np.testing.assert_array_equal(
        ds["time"].values - np.datetime64("2000-01-01", "ns"),
        (T * 1e9).astype("timedelta64[ns]"),
    )
    _, fields = _grid_fields()
    for name, arr in fields.items():
        np.testing.assert_array_equal(ds[name].values, arr, err_msg=name)
    assert "units" not in ds["manning_n"].attrs and "comment" in ds["manning_n"].attrs
    assert ds["h"].attrs["standard_name"] == "sea_floor_depth_below_sea_surface"
    assert ds["eta"].attrs["units"] == "m"

    ds2 = _open(files["grid2d"])
    assert ds2["h"].dims == ("time", "y", "x")
    assert ds2["y"].attrs["axis"] == "Y"


def test_global_attributes(files):
    ds = _open(files["particles"])
    a = ds.attrs
    assert a["Conventions"] == "CF-1.11"
    assert a["source"] == f"pipeline {pipeline.__version__}"
    assert "created by pipeline" in a["history"]
    assert a["title"] and a["references"]
    assert a["scenario_id"] == "dam-break-wet"
    assert a["run_key"] == "0123abcd"
    assert json.loads(a["parameters"]) == PARAMS
    assert a["terms"] == "advection, diffusion"
    assert int(a["adaptive_dt"]) == 1
    assert "unused" not in a
    assert "featureType" not in _open(files["grid"]).attrs


def test_netcdf_attr_value_rules():
    assert netcdf_attr_value(None) is None
    assert netcdf_attr_value(False) == 0
    assert netcdf_attr_value(np.float32(0.5)) == 0.5
    assert netcdf_attr_value(["a", "b"]) == "a, b"
    assert netcdf_attr_value([]) == ""
    np.testing.assert_array_equal(netcdf_attr_value([1, 2]), [1, 2])
    assert netcdf_attr_value([1, 2.5]).dtype == np.float64
    assert json.loads(netcdf_attr_value({"b": 1, "a": [1, "x"]})) == {"a": [1, "x"], "b": 1}


def test_variables_registry():
    assert attrs_for("C") == tracer_attrs("C")
    assert attrs_for("salt")["long_name"] == "depth-averaged concentration of tracer salt"
    a = attrs_for("h")
    a["units"] = "changed"
    assert VARIABLES["h"]["units"] == "m"
    for name, attrs in VARIABLES.items():
        assert "long_name" in attrs, name
    assert "units" not in VARIABLES["manning_n"]
    assert "standard_name" not in VARIABLES["b"]


# --------------------------------------------------------------------------
# atomic writes and validation
# --------------------------------------------------------------------------
def test_atomic_write_leaves_no_part(files):
    for path in files.values():
        assert path.exists()
        assert not path.with_name(path.name + ".part").exists()
        assert list(path.parent.glob("*.part")) == []


@pytest.mark.parametrize("existing", [False, True])
def test_failed_write_leaves_no_file(tmp_path, monkeypatch, existing):
    target = tmp_path / "out" / "p.nc"
    if existing:
        target.parent.mkdir()
        target.write_bytes(b"old")
    real = xr.Dataset.to_netcdf

    def half_write(self, path, *args, **kwargs):
        real(self, path, *args, **kwargs)  # the .part is complete on disk ...
        raise OSError("disk full")  # ... then the write "fails"

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_write)
    with pytest.raises(OSError, match="disk full"):
        write_particles(target, time=T, ids=IDS, fields=_particle_fields())
    assert list(target.parent.glob("*.part")) == []
    if existing:
        assert target.read_bytes() == b"old"
    else:
        assert not target.exists()


def test_validation(tmp_path):
    f = _particle_fields()
    with pytest.raises(ValueError, match="'x'"):
        write_particles(tmp_path / "a.nc", time=T, ids=IDS, fields={"h": f["h"]})
    with pytest.raises(ValueError, match="shape"):
        write_particles(tmp_path / "a.nc", time=T[:-1], ids=IDS, fields=f)
    with pytest.raises(ValueError, match="unique"):
        write_particles(tmp_path / "a.nc", time=T, ids=[1, 1, 2, 3], fields=f)
    with pytest.raises(ValueError, match="monotonic"):
        write_grid(tmp_path / "g.nc", time=[0.0, 1.0, 1.0], x=[0, 1], fields={})
    with pytest.raises(ValueError, match="missing"):
        write_grid(tmp_path / "g.nc", time=T, x=[0, np.nan], fields={})
    with pytest.raises(ValueError, match="coordinate"):
        write_grid(tmp_path / "g.nc", time=T, x=[0, 1], fields={"x": np.zeros((T.size, 2))})
    assert list(tmp_path.iterdir()) == []

"""CF-1.11 netCDF writers that know no physics.

Two file kinds, both written atomically (``<name>.part`` in the same directory,
then :func:`os.replace`), so a file under its final name is always complete:

``write_particles``
    SPH particles as a discrete-sampling-geometry trajectory file
    (``featureType = "trajectory"``), multidimensional array layout with a
    time coordinate common to all particles::

        dimensions: trajectory, time
        trajectory(trajectory)  int64  cf_role = "trajectory_id"
        time(time)              float64 seconds since 2000-01-01 (no fill)
        x(trajectory, time)     float64 auxiliary coordinate, _FillValue
        [y(trajectory, time)]   likewise, if given
        h(trajectory, time) ... data, _FillValue, coordinates = "x [y]"

    A NaN entry means "particle absent at that time" (it left through an open
    boundary or has not entered yet) and is written as the fill value, in the
    positions as in the data.

``write_grid``
    Fields on a regular grid: dims ``(time, x)``, or ``(time, y, x)`` when
    ``y`` is given. ``x``/``y``/``time`` are coordinate variables without fill
    values; NaN in a field (a dry point, say) is written as the fill value.

Global attributes: ``Conventions``, ``title``, ``institution`` (if given),
``source``, ``history``, ``references``, then everything in ``attrs``. Values
of ``attrs`` are converted to what netCDF attributes can hold
(see :func:`netcdf_attr_value`).
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import pathlib
from typing import Any, Mapping

import numpy as np
import xarray as xr

import pipeline
from pipeline.output.variables import attrs_for

__all__ = [
    "write_particles",
    "write_grid",
    "global_attrs",
    "netcdf_attr_value",
    "FILL_VALUE",
    "LIST_SEPARATOR",
]

#: Fill value of float data variables (the netCDF default for doubles).
FILL_VALUE = 9.969209968386869e36
#: Separator used to store a list of strings as one attribute string.
LIST_SEPARATOR = ", "
_COMPRESSION = {"zlib": True, "complevel": 4}
_DEFAULT_REFERENCES = (
    "Smoothed particle hydrodynamics for the shallow-water equations "
    "coupled to advection-diffusion; see the pipeline documentation."
)
# Attributes fixed by the file kind; ``attrs`` cannot change them.
_FIXED_GLOBALS = ("Conventions", "featureType")


# --------------------------------------------------------------------------
# attributes
# --------------------------------------------------------------------------
def netcdf_attr_value(value: Any) -> Any:
    """Convert ``value`` to something netCDF can store as an attribute.

    Rules (returns ``None`` for "drop this attribute"):

    * ``None`` -> dropped;
    * ``bool`` / ``numpy.bool_`` -> ``int`` (1 or 0);
    * ``str``, ``int``, ``float`` and numpy scalars -> themselves (numpy
      scalars as Python numbers);
    * ``pathlib.Path`` -> ``str``;
    * a list/tuple of strings -> one string, items joined by ``", "``
      (:data:`LIST_SEPARATOR`); an empty list -> ``""``;
    * a list/tuple/1D array of numbers (bools count as numbers) -> 1D numpy
      array (int64 or float64);
    * anything else (dicts, nested or mixed lists) -> its JSON text
      (``sort_keys=True``). Pass parameters as a JSON string yourself if you
      want control over the format.
    """
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, pathlib.PurePath):
        return str(value)
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return netcdf_attr_value(value.item())
        if value.ndim > 1:
            return json.dumps(value.tolist())
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            return ""
        if all(isinstance(v, (str, np.str_)) for v in value):
            return LIST_SEPARATOR.join(str(v) for v in value)
        ints = (bool, np.bool_, int, np.integer)
        if all(isinstance(v, ints) for v in value):
            return np.asarray(value, dtype=np.int64)
        if all(isinstance(v, (*ints, float, np.floating)) for v in value):
            return np.asarray(value, dtype=np.float64)
    try:
        return json.dumps(value, sort_keys=True, default=str)
    except (TypeError, ValueError):
        return str(value)


def global_attrs(
    attrs: Mapping[str, Any] | None,
    *,
    title: str,
    writer: str,
    feature_type: str | None = None,
) -> dict[str, Any]:
    """Global attributes of a file: the CF/provenance set, then ``attrs``.

    ``attrs`` may override ``title``, ``institution``, ``references`` and
    ``source``; ``history`` given in ``attrs`` is kept and the creation line
    is prepended (newest first, as CF recommends). ``Conventions`` and
    ``featureType`` belong to the file kind and are not overridable.
    """
    now = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    created = f"{now} created by pipeline {pipeline.__version__} ({writer})"
    out: dict[str, Any] = {
        "Conventions": "CF-1.11",
        "title": title,
        "source": f"pipeline {pipeline.__version__}",
        "history": created,
        "references": _DEFAULT_REFERENCES,
    }
    if feature_type is not None:
        out["featureType"] = feature_type
    for key, value in (attrs or {}).items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"attribute names must be non-empty strings, got {key!r}")
        if key in _FIXED_GLOBALS:
            continue
        value = netcdf_attr_value(value)
        if value is None:
            continue
        if key == "history":
            if value:
                out["history"] = f"{created}\n{value}"
            continue
        out[key] = value
    return out


def _field_attrs(name: str, overrides: Mapping[str, Mapping[str, Any]] | None) -> dict[str, Any]:
    """Registry attributes of ``name`` with per-file overrides (None deletes)."""
    attrs = attrs_for(name)
    for key, value in ((overrides or {}).get(name) or {}).items():
        if value is None:
            attrs.pop(key, None)
        else:
            attrs[key] = netcdf_attr_value(value)
    return attrs


# --------------------------------------------------------------------------
# array checks
# --------------------------------------------------------------------------
def _as_1d(name: str, values: Any, dtype=np.float64) -> np.ndarray:
    arr = np.asarray(values, dtype=dtype)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1D, got shape {arr.shape}")
    return arr


def _coordinate(name: str, values: Any) -> np.ndarray:
    """A 1D coordinate: finite, strictly monotonic (CF 5: no missing values)."""
    arr = _as_1d(name, values)
    if arr.size == 0:
        raise ValueError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite: coordinates cannot have missing values")
    if arr.size > 1:
        d = np.diff(arr)
        if not (np.all(d > 0) or np.all(d < 0)):
            raise ValueError(f"{name} must be strictly monotonic")
    return arr


def _field(name: str, values: Any, shape: tuple[int, ...], dims: tuple[str, ...]) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(
            f"field {name!r} has shape {arr.shape}, expected {shape} for dims {dims}"
        )
    if np.isinf(arr).any():
        raise ValueError(f"field {name!r} contains infinite values")
    return arr


def _check_name(name: Any, reserved: tuple[str, ...]) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"field names must be non-empty strings, got {name!r}")
    if name in reserved:
        raise ValueError(f"{name!r} is a coordinate of this file and cannot be a field")
    return name


# --------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------
def _data_encoding() -> dict[str, Any]:
    return {"dtype": "float64", "_FillValue": FILL_VALUE, **_COMPRESSION}


def _atomic_to_netcdf(ds: xr.Dataset, path: str | os.PathLike, encoding: dict) -> pathlib.Path:
    """Write ``ds`` to ``path`` through ``path.part``; never leave a partial file."""
    final = pathlib.Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(final.name + ".part")
    try:
        ds.to_netcdf(tmp, mode="w", format="NETCDF4", engine="netcdf4", encoding=encoding)
        os.replace(tmp, final)
    except BaseException:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        raise
    return final


def write_particles(
    path: str | os.PathLike,
    *,
    time: Any,
    ids: Any,
    fields: Mapping[str, Any],
    attrs: Mapping[str, Any] | None = None,
    field_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    title: str = "SPH particle trajectories",
) -> pathlib.Path:
    """Write particle trajectories as a CF DSG file; return the final path.

    Parameters
    ----------
    time : (ntime,) model times in seconds, finite, strictly monotonic.
    ids : (ntraj,) integer particle ids, unique. Rows are reordered by id when
        the ids are not increasing (the trajectory coordinate is then
        monotonic, which CF wants of a coordinate variable).
    fields : name -> (ntraj, ntime) array. Must contain ``"x"``; ``"y"`` is
        optional. ``x``/``y`` become auxiliary coordinates, every other entry a
        data variable with attributes from :mod:`pipeline.output.variables`
        (unknown names are tracers). NaN means the particle is absent at that
        time.
    attrs : extra global attributes (scenario id, run key, parameters JSON,
        ...), converted by :func:`netcdf_attr_value`.
    field_attrs : per-variable attribute overrides, e.g.
        ``{"mass": {"units": "kg"}}``; a value of None removes the attribute.
    """
    t = _coordinate("time", time)
    raw_ids = np.asarray(ids)
    if raw_ids.ndim != 1 or raw_ids.size == 0:
        raise ValueError(f"ids must be a non-empty 1D array, got shape {raw_ids.shape}")
    if not np.issubdtype(raw_ids.dtype, np.integer):
        if not np.all(np.isfinite(raw_ids.astype(float))) or np.any(raw_ids != np.round(raw_ids)):
            raise ValueError("ids must be integers")
    pid = raw_ids.astype(np.int64)
    if np.unique(pid).size != pid.size:
        raise ValueError("ids must be unique")
    order = np.argsort(pid, kind="stable")
    pid = pid[order]

    if "x" not in fields:
        raise ValueError("fields must contain the particle positions 'x'")
    shape = (pid.size, t.size)
    dims = ("trajectory", "time")
    reserved = ("time", "trajectory")
    position_names = [n for n in ("x", "y") if n in fields]

    coords: dict[str, Any] = {
        "trajectory": ("trajectory", pid, _field_attrs("trajectory", field_attrs)),
        "time": ("time", t, _field_attrs("time", field_attrs)),
    }
    encoding: dict[str, dict[str, Any]] = {
        "trajectory": {"dtype": "int64", "_FillValue": None},
        "time": {"dtype": "float64", "_FillValue": None},
    }
    data_vars: dict[str, Any] = {}
    for name, values in fields.items():
        _check_name(name, reserved)
        arr = _field(name, values, shape, dims)[order]
        var_attrs = _field_attrs(name, field_attrs)
        if name in position_names:
            var_attrs.pop("axis", None)  # axis is for coordinate variables
            coords[name] = (dims, arr, var_attrs)
        else:
            data_vars[name] = (dims, arr, var_attrs)
        encoding[name] = _data_encoding()

    ds = xr.Dataset(
        data_vars,
        coords=coords,
        attrs=global_attrs(
            attrs, title=title, writer="pipeline.output.write_particles",
            feature_type="trajectory",
        ),
    )
    for name in data_vars:
        # CF DSG: data variables name their space-time coordinates. xarray
        # writes the ``coordinates`` attribute from the variable's encoding.
        ds[name].encoding["coordinates"] = " ".join(["time", *position_names])
    return _atomic_to_netcdf(ds, path, encoding)


def write_grid(
    path: str | os.PathLike,
    *,
    time: Any,
    x: Any,
    fields: Mapping[str, Any],
    y: Any = None,
    attrs: Mapping[str, Any] | None = None,
    field_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    title: str = "SPH fields interpolated to a regular grid",
) -> pathlib.Path:
    """Write gridded fields; return the final path.

    Parameters
    ----------
    time : (ntime,) model times in seconds, finite, strictly monotonic.
    x : (nx,) cell-centre x positions in m, strictly monotonic, finite.
    y : optional (ny,) y positions; fields are then (ntime, ny, nx).
    fields : name -> (ntime, nx) array (or (ntime, ny, nx) with ``y``);
        attributes from :mod:`pipeline.output.variables` (unknown names are
        tracers). NaN means missing (e.g. a dry point).
    attrs, field_attrs : as for :func:`write_particles`.
    """
    t = _coordinate("time", time)
    xs = _coordinate("x", x)
    coords: dict[str, Any] = {
        "time": ("time", t, _field_attrs("time", field_attrs)),
        "x": ("x", xs, _field_attrs("x", field_attrs)),
    }
    encoding: dict[str, dict[str, Any]] = {
        "time": {"dtype": "float64", "_FillValue": None},
        "x": {"dtype": "float64", "_FillValue": None},
    }
    if y is None:
        dims: tuple[str, ...] = ("time", "x")
        shape: tuple[int, ...] = (t.size, xs.size)
    else:
        ys = _coordinate("y", y)
        coords["y"] = ("y", ys, _field_attrs("y", field_attrs))
        encoding["y"] = {"dtype": "float64", "_FillValue": None}
        dims = ("time", "y", "x")
        shape = (t.size, ys.size, xs.size)
    reserved = tuple(coords)

    data_vars: dict[str, Any] = {}
    for name, values in fields.items():
        _check_name(name, reserved)
        data_vars[name] = (dims, _field(name, values, shape, dims), _field_attrs(name, field_attrs))
        encoding[name] = _data_encoding()

    ds = xr.Dataset(
        data_vars,
        coords=coords,
        attrs=global_attrs(attrs, title=title, writer="pipeline.output.write_grid"),
    )
    return _atomic_to_netcdf(ds, path, encoding)

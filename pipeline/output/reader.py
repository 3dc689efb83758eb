"""Reading particle files of either layout (no physics).

A particle file (``particles.nc``, or ``particles.partial.nc`` of an interrupted or failed
run) is a CF trajectory file in one of two layouts (``ParticleWriter``):

"array"
    incomplete multidimensional array: ``trajectory(trajectory)`` ids, ``time(time)``,
    ``x(trajectory, time)`` ... (runs whose particle set is fixed: closed domains);
"ragged"
    indexed ragged array (CF 1.11 section 9.3.4, appendix H.4.4): ``trajectory_id
    (trajectory)``, ``trajectory_index(obs)`` (``instance_dimension = "trajectory"``),
    ``time(obs)``, ``x(obs)`` ... and ``output_time(output)``, every output time including
    those at which no particle was present (runs with open sections: particles enter and
    leave).

:func:`read_particles` returns both as the same in-memory ``(trajectory, time)`` view;
:func:`particle_records` gives one output time at a time without building it.
"""
from __future__ import annotations

import os

import numpy as np

__all__ = ["particle_layout", "read_particles", "particle_records"]


def particle_layout(ds) -> str:
    """"ragged" where ``ds`` (an open xarray or netCDF4 dataset) holds an index variable
    (an ``instance_dimension`` attribute), else "array"."""
    for name in ds.variables:
        var = ds.variables[name]
        attrs = var.attrs if hasattr(var, "attrs") else {a: var.getncattr(a) for a in var.ncattrs()}
        if "instance_dimension" in attrs:
            return "ragged"
    return "array"


def _output_times(raw) -> np.ndarray:
    if "output_time" in raw.variables:
        return np.asarray(raw["output_time"].values, float)
    return np.unique(np.asarray(raw["time"].values, float))


def _ragged_to_array(raw):
    """The (trajectory, time) view of an (undecoded) indexed ragged dataset, in memory."""
    import xarray as xr

    ids = np.asarray(raw["trajectory_id"].values, np.int64)
    times = _output_times(raw)
    t_obs = np.asarray(raw["time"].values, float)
    col = np.searchsorted(times, t_obs)
    if t_obs.size and (col.max() >= times.size or np.any(times[col] != t_obs)):
        raise ValueError("an observation's time is not one of the output times")
    row_obs = np.asarray(raw["trajectory_index"].values, np.int64)
    order = np.argsort(ids, kind="stable")           # rows by increasing id
    new_row = np.empty_like(order)
    new_row[order] = np.arange(order.size)
    r = new_row[row_obs]
    if np.unique(r * max(times.size, 1) + col).size != r.size:
        raise ValueError("a particle has two observations at one output time")
    shape = (ids.size, times.size)
    dims = ("trajectory", "time")
    coords = {"trajectory": ("trajectory", ids[order], dict(raw["trajectory_id"].attrs)),
              "time": ("time", times, dict(raw["time"].attrs))}
    data_vars = {}
    skip = {"trajectory_id", "trajectory_index", "time", "output_time"}
    for name in raw.variables:
        if name in skip or raw[name].dims != ("obs",):
            continue
        out = np.full(shape, np.nan)
        out[r, col] = np.asarray(raw[name].values, float)
        attrs = dict(raw[name].attrs)
        if name in raw.coords:
            coords[name] = (dims, out, attrs)
        else:
            data_vars[name] = (dims, out, attrs)
    ds = xr.Dataset(data_vars, coords=coords, attrs=dict(raw.attrs))
    for name in ds.data_vars:
        ds[name].encoding["coordinates"] = raw[name].encoding.get("coordinates")
    return ds


def read_particles(path: str | os.PathLike, decode_times: bool = True):
    """A particle file of either layout as an xarray Dataset in memory, dims
    ``(trajectory, time)``: ``trajectory`` the particle ids (increasing), ``time`` the output
    times (model seconds when ``decode_times`` is False, else datetimes as xarray decodes
    CF times), ``x`` (and ``y``) as coordinates and every field as a data variable, NaN
    where a particle was absent at an output time; the file's variable and global
    attributes. A ragged file is expanded to this view in memory (its size is then
    particles ever present x output times); use :func:`particle_records` to go through a
    long run's file one output time at a time."""
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as raw:
        if particle_layout(raw) == "ragged":
            ds = _ragged_to_array(raw.load())
            if decode_times:
                ds = xr.decode_cf(ds, decode_times=True, mask_and_scale=False,
                                  decode_coords=False)
            return ds
    with xr.open_dataset(path, decode_times=decode_times) as raw:
        return raw.load()


def particle_records(path: str | os.PathLike):
    """Yield ``(time, ids, fields)`` for each output time of a particle file of either
    layout: model seconds, the ids of the particles present then and name -> values of
    ``x`` (``y``) and every field, in the same order; only one output time is read at a
    time."""
    import netCDF4

    def floats(var, *index):
        return np.ma.filled(np.ma.asarray(var[index], dtype=float), np.nan)

    skip = {"trajectory", "trajectory_id", "trajectory_index", "time", "output_time"}
    with netCDF4.Dataset(path, "r") as nc:
        if particle_layout(nc) == "ragged":
            names = [n for n, v in nc.variables.items()
                     if n not in skip and v.dimensions == ("obs",)]
            ids_all = np.asarray(nc["trajectory_id"][:], np.int64)
            t_obs = np.asarray(nc["time"][:], float)
            for t in np.asarray(nc["output_time"][:], float):
                o0, o1 = (int(np.searchsorted(t_obs, t, side=s)) for s in ("left", "right"))
                rows = np.asarray(nc["trajectory_index"][o0:o1], np.int64)
                yield float(t), ids_all[rows], {n: floats(nc[n], slice(o0, o1)) for n in names}
        else:
            names = [n for n, v in nc.variables.items()
                     if n not in skip and v.dimensions == ("trajectory", "time")]
            ids_all = np.asarray(nc["trajectory"][:], np.int64)
            for k, t in enumerate(np.asarray(nc["time"][:], float)):
                vals = {n: floats(nc[n], slice(None), k) for n in names}
                ok = np.isfinite(vals["x"]) if "x" in vals else np.ones(ids_all.size, bool)
                yield float(t), ids_all[ok], {n: v[ok] for n, v in vals.items()}

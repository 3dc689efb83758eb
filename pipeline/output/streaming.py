"""Output writers that append to CF netCDF files while a run goes (no physics).

Each writer is an object with a ``schedule`` (``pipeline.simulation.schedules``),
``__call__(sim)`` (append the state at ``sim.time``) and ``close(sim)``. It writes to
``<name>.part`` beside its final name, synchronised after every record, so an interrupted
run leaves a readable file; ``close`` renames it to the final name when ``sim.status`` is
"completed" and to ``<stem>.partial.nc`` otherwise. Memory does not grow with the number
of output times: a record is written and forgotten.

``ParticleWriter``
    CF trajectory file (``featureType = "trajectory"``), dims ``(trajectory, time)``,
    both unlimited: the rows are particles in the order they first appear at an output
    time (their ids, increasing, in ``trajectory``), so particles that enter later through
    an open section add rows; NaN (the fill value) where a particle is absent.
``GridWriter``
    Fields on the output grid, dims ``(time, x)`` or ``(time, y, x)``, time unlimited; dry
    points missing.

Attributes come from ``pipeline.output.variables`` and ``writer.global_attrs``, as for
the one-shot writers in ``pipeline.output.writer``.
"""
from __future__ import annotations

import contextlib
import os
import pathlib

import netCDF4
import numpy as np

from .grid import grid_record
from .writer import FILL_VALUE, _field_attrs, global_attrs, netcdf_attr_value

_COMPRESSION = {"zlib": True, "complevel": 4}
_ROW_CHUNK = 4096
#: Chunk cache of each streamed variable. netCDF-C's default (64 MiB per variable) holds on
#: to every chunk written: with ten variables a long run's writer grew by hundreds of MiB.
#: A record is written once and never read back, so the cache need hold only one.
_CHUNK_CACHE = (1 << 20, 16, 1.0)


@contextlib.contextmanager
def _small_chunk_cache():
    """Variables created inside get ``_CHUNK_CACHE``; the process default is restored."""
    before = netCDF4.get_chunk_cache()
    netCDF4.set_chunk_cache(*_CHUNK_CACHE)
    try:
        yield
    finally:
        netCDF4.set_chunk_cache(*before)


def partial_name(path):
    """``grid.nc`` -> ``grid.partial.nc``: where a failed run's file ends up."""
    p = pathlib.Path(path)
    return p.with_name(p.stem + ".partial" + p.suffix)


class _StreamingFile:
    """Open on first record, append, sync; rename on close."""

    title = ""
    writer = ""
    feature_type = None

    def __init__(self, path, schedule, attrs=None, field_attrs=None):
        self.path = pathlib.Path(path)
        self.tmp = self.path.with_name(self.path.name + ".part")
        self.schedule = schedule
        self.attrs = dict(attrs or {})
        self.field_attrs = field_attrs
        self.ds = None
        self.written = None          # the final path once closed
        for stale in (self.tmp, self.path, partial_name(self.path)):
            stale.unlink(missing_ok=True)

    def _dataset(self, **dims):
        """A new file at ``self.tmp`` with the global attributes, the dimensions ``dims``
        (name -> size, None for unlimited) and the time coordinate."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        ds = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        ds.setncatts(global_attrs(self.attrs, title=self.title, writer=self.writer,
                                  feature_type=self.feature_type))
        for name, size in dims.items():
            ds.createDimension(name, size)
        t = ds.createVariable("time", "f8", ("time",), fill_value=False)
        t.setncatts(_field_attrs("time", self.field_attrs))
        return ds

    def _var(self, ds, name, dims, chunks, coordinates=None, axis=True):
        v = ds.createVariable(name, "f8", dims, fill_value=FILL_VALUE, chunksizes=chunks,
                              **_COMPRESSION)
        a = _field_attrs(name, self.field_attrs)
        if not axis:
            a.pop("axis", None)
        if coordinates:
            a["coordinates"] = coordinates
        v.setncatts(a)
        return v

    def close(self, sim):
        if self.ds is None:
            return None
        status = sim.status
        self.ds.setncattr("status", status)
        terms = netcdf_attr_value(list(sim.terms))
        if terms is not None:
            self.ds.setncattr("terms", terms)
        self.ds.close()
        self.ds = None
        final = self.path if status == "completed" else partial_name(self.path)
        os.replace(self.tmp, final)
        self.written = final
        return final


class ParticleWriter(_StreamingFile):
    """Particle trajectories at the schedule's times (see the module docstring)."""

    title = "SPH particle trajectories"
    writer = "pipeline.output.ParticleWriter"
    feature_type = "trajectory"

    def __init__(self, path, schedule, attrs=None, field_attrs=None):
        super().__init__(path, schedule, attrs, field_attrs)
        self.row_of = np.full(0, -1, np.int64)     # particle id -> row
        self.rows = 0

    def _open(self, names):
        ds = self._dataset(trajectory=None, time=None)
        tr = ds.createVariable("trajectory", "i8", ("trajectory",), fill_value=False)
        tr.setncatts(_field_attrs("trajectory", self.field_attrs))
        positions = [n for n in ("x", "y") if n in names]
        coords = " ".join(["time", *positions])
        for name in names:
            if name in positions:
                self._var(ds, name, ("trajectory", "time"), (_ROW_CHUNK, 1), axis=False)
            else:
                self._var(ds, name, ("trajectory", "time"), (_ROW_CHUNK, 1), coordinates=coords)
        self.ds = ds

    def _rows(self, ids):
        """Rows of these particle ids; ids seen for the first time get new rows (in id
        order, so the trajectory coordinate stays increasing)."""
        top = int(ids.max()) + 1 if ids.size else 0
        if top > self.row_of.size:
            self.row_of = np.concatenate([self.row_of, np.full(top - self.row_of.size, -1, np.int64)])
        rows = self.row_of[ids]
        new = np.sort(ids[rows < 0])
        if new.size:
            self.row_of[new] = self.rows + np.arange(new.size)
            self.ds["trajectory"][self.rows:self.rows + new.size] = new
            self.rows += new.size
            rows = self.row_of[ids]
        return rows

    def __call__(self, sim):
        ids, rec = sim.particle_record()
        if self.ds is None:
            with _small_chunk_cache():
                self._open(list(rec))
        k = len(self.ds.dimensions["time"])
        self.ds["time"][k] = sim.time
        if ids.size:
            rows = self._rows(np.asarray(ids, np.int64))
            order = np.argsort(rows, kind="stable")
            r = rows[order]
            r0, r1 = int(r[0]), int(r[-1]) + 1
            block = np.full(r1 - r0, np.nan)
            for name, val in rec.items():
                block[:] = np.nan
                block[r - r0] = np.asarray(val, float)[order]
                self.ds[name][r0:r1, k] = np.ma.masked_invalid(block)
        self.ds.sync()


class GridWriter(_StreamingFile):
    """Particle fields interpolated to the grid ``x`` at the schedule's times."""

    title = "SPH fields interpolated to a regular grid"
    writer = "pipeline.output.GridWriter"

    def __init__(self, path, schedule, x, methods=None, attrs=None, field_attrs=None, y=None):
        super().__init__(path, schedule, attrs, field_attrs)
        self.x = np.asarray(x, float)
        self.y = None if y is None else np.asarray(y, float)
        self.methods = methods

    def _open(self, names):
        axes = {"x": self.x} if self.y is None else {"y": self.y, "x": self.x}
        ds = self._dataset(time=None, **{k: a.size for k, a in axes.items()})
        for k, a in axes.items():
            av = ds.createVariable(k, "f8", (k,), fill_value=False)
            av.setncatts(_field_attrs(k, self.field_attrs))
            av[:] = a
        dims = ("time", *axes)
        for name in names:
            self._var(ds, name, dims, (1, *(a.size for a in axes.values())))
        self.ds = ds

    def __call__(self, sim):
        grid = grid_record(sim, self.x, self.methods, self.y)
        if self.ds is None:
            with _small_chunk_cache():
                self._open(list(grid))
        k = len(self.ds.dimensions["time"])
        self.ds["time"][k] = sim.time
        for name, val in grid.items():
            self.ds[name][k, ...] = np.ma.masked_invalid(np.asarray(val, float))
        self.ds.sync()

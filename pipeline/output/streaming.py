"""Output writers that append to CF netCDF files while a run goes (no physics).

Each writer is an object with a ``schedule`` (``pipeline.simulation.schedules``),
``__call__(sim)`` (append the state at ``sim.time``) and ``close(sim)``. It writes to
``<name>.part`` beside its final name, synchronised after every record, so an interrupted
run leaves a readable file; ``close`` renames it to the final name when ``sim.status`` is
"completed" and to ``<stem>.partial.nc`` otherwise. Memory does not grow with the number
of output times: a record is written and forgotten.

``ParticleWriter``
    CF trajectory file (``featureType = "trajectory"``) in one of two layouts, chosen at the
    first record (``layout``; by default from ``sim.model.open``):

    * a fixed particle set (no open sections): incomplete multidimensional array, dims
      ``(trajectory, time)``, both unlimited, ``trajectory(trajectory)`` the ids (rows in
      the order particles first appear, ids increasing); NaN (the fill value) where a
      particle is absent;
    * particles enter and leave (open sections): indexed ragged array (CF 1.11 section
      9.3.4, appendix H.4.4), dims ``trajectory``, ``obs`` and ``output``, all unlimited
      (format NETCDF4): ``trajectory_id(trajectory)`` (``cf_role = "trajectory_id"``),
      ``trajectory_index(obs)`` (``instance_dimension = "trajectory"``), ``time(obs)``,
      ``x(obs)`` [``y(obs)``] and the fields on ``obs``, and ``output_time(output)``. Each
      output time appends one observation per particle present (by row), nothing for the
      absent ones, so the file grows with the observations actually made.

    Both take every variable's attributes from ``pipeline.output.variables``;
    ``pipeline.output.read_particles`` reads either as the same ``(trajectory, time)`` view.
``GridWriter``
    Fields on the output grid, dims ``(time, x)`` or ``(time, y, x)``, time unlimited; dry
    points missing; ``wall_time(time)``: the run's wall time up to each output time (the
    ``wall_s_at_output`` of run.json where the diagnostics recorded this time).

Attributes come from ``pipeline.output.variables`` and ``writer.global_attrs``, as for
the one-shot writers in ``pipeline.output.writer``.
"""
from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import time as _time

import netCDF4
import numpy as np

from .grid import grid_record
from .writer import FILL_VALUE, _field_attrs, global_attrs, netcdf_attr_value

_COMPRESSION = {"zlib": True, "complevel": 4}
_ROW_CHUNK = 4096
#: Chunk of the observation dimension of ragged particle files (32 KiB of doubles). Each
#: record rewrites the last, partly filled chunk, and HDF5 does not give back the space of
#: a compressed chunk it rewrites larger, so smaller chunks waste less while streaming, and
#: too small ones compress worse (case 4 at dx = 0.05 m, 40 outputs: 4096 did best of 1024,
#: 4096 and 16384).
_OBS_CHUNK = 4096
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


def _copy_netcdf(src_path, dst_path, rows=1 << 20):
    """Copy a netCDF4 file variable by variable (``rows`` at a time along the first
    dimension), keeping dimensions, attributes, chunking, compression and raw values."""
    with netCDF4.Dataset(src_path, "r") as src, \
            netCDF4.Dataset(dst_path, "w", format=src.data_model) as dst:
        dst.setncatts({a: src.getncattr(a) for a in src.ncattrs()})
        for name, dim in src.dimensions.items():
            dst.createDimension(name, None if dim.isunlimited() else len(dim))
        for name, var in src.variables.items():
            attrs = {a: var.getncattr(a) for a in var.ncattrs()}
            filters = var.filters() or {}
            chunks = var.chunking()
            out = dst.createVariable(
                name, var.dtype, var.dimensions, fill_value=attrs.pop("_FillValue", False),
                chunksizes=None if chunks == "contiguous" else chunks,
                zlib=bool(filters.get("zlib")), complevel=filters.get("complevel") or 4,
                shuffle=bool(filters.get("shuffle")))
            out.setncatts(attrs)
            var.set_auto_maskandscale(False)
            out.set_auto_maskandscale(False)
            n = var.shape[0] if var.ndim else 0
            if var.ndim == 0:
                out.assignValue(var.getValue())
            for i in range(0, n, rows):
                block = var[i:i + rows]
                out[i:i + len(block)] = block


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
        packed = self.tmp.with_name(self.tmp.name + ".packed")
        for stale in (self.tmp, packed, self.path, partial_name(self.path)):
            stale.unlink(missing_ok=True)

    def _dataset(self, time_dim="time", time_chunk=None, **dims):
        """A new file at ``self.tmp`` with the global attributes, the dimensions ``dims``
        (name -> size, None for unlimited) and the time variable along ``time_dim``
        (compressed in chunks of ``time_chunk`` if given)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        ds = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        ds.setncatts(global_attrs(self.attrs, title=self.title, writer=self.writer,
                                  feature_type=self.feature_type))
        for name, size in dims.items():
            ds.createDimension(name, size)
        packing = {} if time_chunk is None else {"chunksizes": (time_chunk,), **_COMPRESSION}
        t = ds.createVariable("time", "f8", (time_dim,), fill_value=False, **packing)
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

    # ---- checkpoints (pipeline.simulation.checkpoint) ---------------------------------
    _OWN_PATHS = ("path", "tmp", "written", "ds")

    def checkpoint(self, directory, name):
        """The writer's state for a checkpoint in ``directory``: its attributes, and its
        file as it stands copied to ``<directory>/<name>.nc`` (synchronised first)."""
        if self.ds is not None:
            self.ds.sync()
            shutil.copyfile(self.tmp, pathlib.Path(directory) / f"{name}.nc")
        return {k: v for k, v in self.__dict__.items() if k not in self._OWN_PATHS}

    def restore(self, directory, name, state):
        """Back to the state of a checkpoint: the attributes, and the file copied back to
        ``self.tmp`` and reopened for appending (where the writer had opened one)."""
        if state is None:
            return
        self.__dict__.update(state)
        saved = pathlib.Path(directory) / f"{name}.nc"
        if saved.is_file():
            shutil.copyfile(saved, self.tmp)
            with _small_chunk_cache():
                self.ds = netCDF4.Dataset(self.tmp, "a")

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
        os.replace(self._finish(self.tmp), final)
        self.written = final
        return final

    def _finish(self, tmp):
        """The closed file to rename to the final name (``tmp`` itself here)."""
        return tmp


class ParticleWriter(_StreamingFile):
    """Particle trajectories at the schedule's times (see the module docstring).

    ``layout``: "array" (dims ``(trajectory, time)``), "ragged" (indexed ragged array) or
    None, the default: "ragged" where the simulation's model has open sections
    (``sim.model.open``), so that particles can enter and leave, else "array". It is
    decided at the first record.
    """

    title = "SPH particle trajectories"
    writer = "pipeline.output.ParticleWriter"
    feature_type = "trajectory"

    def __init__(self, path, schedule, attrs=None, field_attrs=None, layout=None):
        super().__init__(path, schedule, attrs, field_attrs)
        if layout not in (None, "array", "ragged"):
            raise ValueError(f"layout must be 'array', 'ragged' or None, got {layout!r}")
        self.layout = layout
        self.row_of = np.full(0, -1, np.int64)     # particle id -> row
        self.rows = 0

    @staticmethod
    def layout_for(sim):
        """"ragged" where the particle set can change (the model has open sections, or
        the simulation splits or merges particles)."""
        model = getattr(sim, "model", None)
        changes = (getattr(model, "open", None) or getattr(sim, "splitting", None) is not None
                   or getattr(sim, "merging", None) is not None)
        return "ragged" if changes else "array"

    def _finish(self, tmp):
        """A ragged file is copied once into a fresh file: streaming rewrites the last
        compressed chunk of every variable at each record, and HDF5 leaves the space of the
        earlier, shorter versions in the file (the copy is 8-9 % smaller: case 3 with 21
        outputs 3.55 -> 3.26 MB, case 4 at dx = 0.05 m with 40 outputs 583 -> 532 kB).
        Should the copy fail, the streamed file is kept as it is."""
        if self.layout != "ragged":
            return tmp
        packed = tmp.with_name(tmp.name + ".packed")
        try:
            _copy_netcdf(tmp, packed)
        except Exception:
            packed.unlink(missing_ok=True)
            return tmp
        tmp.unlink()
        return packed

    def _fields(self, ds, names, dims, chunks):
        """The particle variables over ``dims``, attributes from the registry: ``x`` (and
        ``y``) auxiliary coordinates, every other one naming them in ``coordinates``."""
        positions = [n for n in ("x", "y") if n in names]
        coords = " ".join(["time", *positions])
        for name in names:
            if name in positions:
                self._var(ds, name, dims, chunks, axis=False)
            else:
                self._var(ds, name, dims, chunks, coordinates=coords)

    def _open(self, names):
        if self.layout == "ragged":
            ds = self._dataset(time_dim="obs", time_chunk=_OBS_CHUNK, trajectory=None, obs=None,
                               output=None)
            ot = ds.createVariable("output_time", "f8", ("output",), fill_value=False)
            ot.setncatts(_field_attrs("output_time", self.field_attrs))
            self._id_var = "trajectory_id"
            tr = ds.createVariable("trajectory_id", "i8", ("trajectory",), fill_value=False,
                                   chunksizes=(_ROW_CHUNK,), **_COMPRESSION)
            ti = ds.createVariable("trajectory_index", "i8", ("obs",), fill_value=False,
                                   chunksizes=(_OBS_CHUNK,), **_COMPRESSION)
            ti.setncatts(_field_attrs("trajectory_index", self.field_attrs))
            self._fields(ds, names, ("obs",), (_OBS_CHUNK,))
        else:
            ds = self._dataset(trajectory=None, time=None)
            self._id_var = "trajectory"
            tr = ds.createVariable("trajectory", "i8", ("trajectory",), fill_value=False)
            self._fields(ds, names, ("trajectory", "time"), (_ROW_CHUNK, 1))
        tr.setncatts(_field_attrs("trajectory", self.field_attrs))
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
            self.ds[self._id_var][self.rows:self.rows + new.size] = new
            self.rows += new.size
            rows = self.row_of[ids]
        return rows

    def __call__(self, sim):
        ids, rec = sim.particle_record()
        if self.ds is None:
            if self.layout is None:
                self.layout = self.layout_for(sim)
            with _small_chunk_cache():
                self._open(list(rec))
        ids = np.asarray(ids, np.int64)
        if self.layout == "ragged":
            self._append_obs(sim.time, ids, rec)
        else:
            self._append_column(sim.time, ids, rec)
        self.ds.sync()

    def _append_column(self, time, ids, rec):
        """One output time as a column of the (trajectory, time) arrays."""
        k = len(self.ds.dimensions["time"])
        self.ds["time"][k] = time
        if ids.size:
            rows = self._rows(ids)
            order = np.argsort(rows, kind="stable")
            r = rows[order]
            r0, r1 = int(r[0]), int(r[-1]) + 1
            block = np.full(r1 - r0, np.nan)
            for name, val in rec.items():
                block[:] = np.nan
                block[r - r0] = np.asarray(val, float)[order]
                self.ds[name][r0:r1, k] = np.ma.masked_invalid(block)

    def _append_obs(self, time, ids, rec):
        """One output time as the observations of the particles present, by row."""
        k = len(self.ds.dimensions["output"])
        self.ds["output_time"][k] = time
        if not ids.size:
            return
        rows = self._rows(ids)
        order = np.argsort(rows, kind="stable")
        o0 = len(self.ds.dimensions["obs"])
        o1 = o0 + ids.size
        self.ds["time"][o0:o1] = np.full(ids.size, float(time))
        self.ds["trajectory_index"][o0:o1] = rows[order]
        for name, val in rec.items():
            self.ds[name][o0:o1] = np.ma.masked_invalid(np.asarray(val, float)[order])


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
        w = ds.createVariable("wall_time", "f8", ("time",), fill_value=FILL_VALUE)
        w.setncatts(WALL_TIME_ATTRS)
        self.ds = ds

    def __call__(self, sim):
        grid = grid_record(sim, self.x, self.methods, self.y)
        if self.ds is None:
            with _small_chunk_cache():
                self._open(list(grid))
        k = len(self.ds.dimensions["time"])
        self.ds["time"][k] = sim.time
        self.ds["wall_time"][k] = wall_time_now(sim)
        for name, val in grid.items():
            self.ds[name][k, ...] = np.ma.masked_invalid(np.asarray(val, float))
        self.ds.sync()


#: Attributes of the grid file's ``wall_time(time)``.
WALL_TIME_ATTRS = {
    "long_name": "wall-clock time of the run up to this output time",
    "units": "s",
    "comment": "seconds since Simulation.run began (after the particles were built): the "
               "initial relaxation and every step to this output time; numba compilation "
               "only for kernels not yet loaded in the process (sweeps and reports load "
               "them in every worker first). Not a model time.",
}


def wall_time_now(sim) -> float:
    """The run's wall time at this output: the diagnostics' ``wall_s_at_output`` where
    they recorded this output time (they fire before the writers), else the clock now."""
    w = (getattr(sim, "diagnostics", None) or {}).get("wall_s_at_output") or []
    times = getattr(sim, "times", None) or []
    if w and len(w) == len(times) and times[-1] == sim.time:
        return float(w[-1])
    wall0 = getattr(sim, "wall0", None)
    return float(_time.perf_counter() - wall0) if wall0 is not None else float("nan")

"""Reading a finished run: ``load_run(run_dir)`` -> :class:`Run`.

One run is a directory ``OUT/<key>/`` with ``grid.nc`` (dims ``time, x``, or ``time, y,
x`` in the plane; dry points NaN), ``particles.nc`` (either layout, read by
``pipeline.output.read_particles`` as dims ``trajectory, time``, NaN where a particle is
absent; ``x`` and in the plane ``y`` as coordinates) and ``run.json``. The grid file's
``wall_time(time)`` (the run's wall time at each output) is read as ``Run.wall_time``,
not as a field. A failed or
interrupted run's ``*.partial.nc`` files are read the same way (run.json names them).
"""
from __future__ import annotations

import json
import pathlib

import numpy as np

from ..output.reader import read_particles

__all__ = ["Run", "load_run"]


class Run:
    """A run directory read into memory: ``summary`` (run.json), ``times`` (model s),
    ``grid`` (dict name -> (n_times, n_x) array, plus ``x``; in the plane (n_times, n_y,
    n_x), plus ``x`` and ``y``) and ``particles`` (dict name -> (n_particles, n_times)
    array)."""

    def __init__(self, path, summary, times, grid, particles, wall_time=None):
        self.path = pathlib.Path(path)
        self.summary = summary
        self.times = times
        self.grid = grid
        self.particles = particles
        self._wall_time = wall_time

    @property
    def wall_time(self) -> np.ndarray | None:
        """The run's wall time (s) at each output time: run.json's ``wall_s_at_output``,
        else the grid file's ``wall_time``; None where neither has one per output (runs
        made before they were recorded)."""
        d = (self.summary.get("diagnostics") or {}).get("wall_s_at_output")
        for w in (d, self._wall_time):
            if w is not None and len(w) == len(self.times):
                return np.asarray(w, dtype=float)
        return None

    @property
    def files_wall_time(self) -> np.ndarray | None:
        """Of ``wall_time``, the seconds spent writing files before each output time
        (run.json's ``files_wall_s_at_output``: the writers of the earlier outputs and
        the checkpoints); None for runs made before it was recorded."""
        f = (self.summary.get("diagnostics") or {}).get("files_wall_s_at_output")
        if f is not None and len(f) == len(self.times):
            return np.asarray(f, dtype=float)
        return None

    @property
    def parameters(self) -> dict:
        return self.summary.get("parameters", {})

    @property
    def ndim(self) -> int:
        """2 where the grid has a ``y`` axis (fields ``(time, y, x)``), else 1."""
        return 2 if "y" in self.grid else 1

    @property
    def tracer_names(self) -> list[str]:
        return list(self.parameters.get("tracer", {}))

    @property
    def compare(self) -> dict | None:
        """The ``[case.compare]`` table the run was made with (run.json), or None."""
        return self.summary.get("compare")

    def scene(self):
        """The validated Scene of the run's parameters (``compare`` left at default)."""
        from ..scenario import Scene

        return Scene.model_validate(self.parameters)


def _arrays(ds) -> tuple[np.ndarray, dict]:
    out = {k: np.asarray(ds[k].values, dtype=float) for k in ds.data_vars}
    for c in ds.coords:
        if c != "time":
            out[c] = np.asarray(ds[c].values, dtype=float)
    return np.asarray(ds["time"].values, dtype=float), out


def _read_nc(path) -> tuple[np.ndarray, dict]:
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as ds:
        return _arrays(ds)


def load_run(run_dir) -> Run:
    """Read ``run.json``, ``grid.nc`` and ``particles.nc`` of one run directory.

    Times are model seconds from ``run.json["times"]`` (the files' CF times are read
    undecoded and must agree with them)."""
    d = pathlib.Path(run_dir)
    f = d / "run.json"
    if not f.exists():
        raise FileNotFoundError(f"{d}: no run.json (unfinished run?)")
    summary = json.loads(f.read_text())
    files = summary.get("files") or {}
    gpath = d / files.get("grid", "grid.nc")
    ppath = d / files.get("particles", "particles.nc")
    for p in (gpath, ppath):
        if not p.exists():
            raise FileNotFoundError(f"{d}: missing {p.name} (status {summary.get('status')!r})")
    tg, grid = _read_nc(gpath)
    wall = grid.pop("wall_time", None)
    tp, particles = _arrays(read_particles(ppath, decode_times=False))
    times = np.asarray(summary.get("times") or tg, dtype=float)
    if len(times) != len(tg) or len(times) != len(tp):
        raise ValueError(f"{d}: run.json has {len(times)} times, grid.nc {len(tg)}, "
                         f"particles.nc {len(tp)}")
    # grid fields are (time, x) or (time, y, x); particle fields (trajectory, time)
    return Run(d, summary, times, grid, particles, wall)

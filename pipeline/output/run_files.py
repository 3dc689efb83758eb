"""A finished (or failed) run to its files: particles and grid netCDF, plus ``run.json``.

Layout: ``OUT/<key>/particles.nc``, ``OUT/<key>/grid.nc`` and ``OUT/<key>/run.json`` where
``key = scene.key()`` hashes the validated parameters and the package version. ``run.json``
is written last (atomically): a run directory without it is unfinished.
A failed run keeps what it had recorded as ``particles.partial.nc``/``grid.partial.nc``.
"""
import json
import os
import pathlib

import numpy as np

from .writer import write_grid, write_particles

TERMS_ATTR = "terms"


def run_dir(out_dir, scene):
    return pathlib.Path(out_dir) / scene.key()


def _attrs(result, extra=None):
    scene = result.scene
    attrs = {
        "title": f"{scene.title or scene.scenario}: case {scene.name}",
        "references": scene.references or None,
        "scenario": scene.scenario,
        "case": scene.name,
        "run_key": scene.key(),
        "parameters": scene.canonical_json(),
        TERMS_ATTR: list(result.terms),
        "status": result.status,
        "comment": "h on the grid: Shepard-normalised where the kernel support is full, the SPH "
                   "depth summation where it is truncated (fronts); u, b and tracers are "
                   "Shepard-normalised; dry grid points are missing.",
    }
    attrs.update(extra or {})
    return attrs


def write_result(result, out_dir, error=None):
    """Write a RunResult's files; returns dict of paths. ``error``: message of a failure."""
    scene = result.scene
    d = run_dir(out_dir, scene)
    d.mkdir(parents=True, exist_ok=True)
    suffix = ".partial.nc" if error else ".nc"
    paths = {}
    times = np.asarray(result.times, float)
    attrs = _attrs(result, {"error": error} if error else None)
    if len(times):
        pf = {k: result.particle_array(k) for k in result.particles}
        paths["particles"] = write_particles(d / f"particles{suffix}", time=times, ids=result.all_ids,
                                             fields=pf, attrs=attrs)
        gf = {k: result.grid_array(k) for k in result.grid}
        paths["grid"] = write_grid(d / f"grid{suffix}", time=times, x=result.grid_x, fields=gf,
                                   attrs=attrs)
    summary = {
        "key": scene.key(), "scenario": scene.scenario, "case": scene.name,
        "status": "failed" if error else result.status, "error": error,
        "parameters": json.loads(scene.canonical_json()), "terms": list(result.terms),
        "compare": scene.compare.model_dump(mode="json"),
        "times": times.tolist(), "diagnostics": result.diagnostics,
        "files": {k: str(pathlib.Path(v).name) for k, v in paths.items()},
    }
    tmp = d / "run.json.part"
    tmp.write_text(json.dumps(summary, indent=1, default=float))
    os.replace(tmp, d / "run.json")
    paths["summary"] = d / "run.json"
    return paths


def read_summary(out_dir, scene):
    """The ``run.json`` of a finished run, or None."""
    f = run_dir(out_dir, scene) / "run.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())

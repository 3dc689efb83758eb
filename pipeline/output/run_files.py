"""A run's files: ``OUT/<key>/particles.nc``, ``OUT/<key>/grid.nc`` (streamed while the run
goes, ``streaming``) and ``OUT/<key>/run.json``, where ``key = scene.key()`` hashes the
validated parameters and the package version. ``run.json`` is written last (atomically): a
run directory without it is unfinished. A failed or interrupted run keeps what it had
written as ``particles.partial.nc``/``grid.partial.nc``.
"""
import json
import os
import pathlib

TERMS_ATTR = "terms"


def run_dir(out_dir, scene):
    return pathlib.Path(out_dir) / scene.key()


def run_attrs(scene):
    """Global attributes of a run's files (``status`` and ``terms`` are added on close)."""
    return {
        "title": f"{scene.title or scene.scenario}: case {scene.name}",
        "references": scene.references or None,
        "scenario": scene.scenario,
        "case": scene.name,
        "run_key": scene.key(),
        "parameters": scene.canonical_json(),
        "comment": "h on the grid: Shepard-normalised where the kernel support is full, the SPH "
                   "depth summation where it is truncated (fronts); u, b and tracers are "
                   "Shepard-normalised; dry grid points are missing.",
    }


def write_summary(sim, out_dir, files, error=None):
    """``run.json`` of a finished (or failed) Simulation: parameters, terms, times,
    diagnostics, the status and the names of its files; returns its path."""
    scene = sim.scene
    d = run_dir(out_dir, scene)
    d.mkdir(parents=True, exist_ok=True)
    summary = {
        "key": scene.key(), "scenario": scene.scenario, "case": scene.name,
        "status": sim.status, "error": error,
        "parameters": json.loads(scene.canonical_json()), "terms": list(sim.terms),
        "compare": scene.compare.model_dump(mode="json"),
        "times": [float(t) for t in sim.times], "diagnostics": sim.diagnostics,
        "files": {k: pathlib.Path(v).name for k, v in files.items() if v is not None},
    }
    tmp = d / "run.json.part"
    tmp.write_text(json.dumps(summary, indent=1, default=float))
    os.replace(tmp, d / "run.json")
    return d / "run.json"


def read_summary(out_dir, scene):
    """The ``run.json`` of a finished run, or None."""
    f = run_dir(out_dir, scene) / "run.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())

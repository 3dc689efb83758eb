"""The fields every metric record has, whatever the exact solution (see
:mod:`pipeline.compare.judge` for the list)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .runs import Run

__all__ = ["common_record", "wall_at_output"]


def _length(p: dict) -> float:
    try:
        a, b = p["domain"]["x"]
        return float(b) - float(a)
    except (KeyError, TypeError, ValueError):
        return math.nan


def wall_at_output(run: Run, i: int) -> dict:
    """``wall_s``: the solve time the run took to reach output ``i``: from the start of
    ``Simulation.run`` (relaxation and steps to that time) less the time spent writing
    files on the way (run.json's ``files_wall_s_at_output``: the earlier outputs'
    writers, checkpoints), which is how the finite-volume peers' ``wall_s`` is measured
    (solve time only, ``data/reference/README.md``); ``wall_s_files``: that file time;
    ``wall_s_source``: where ``wall_s`` comes from. A run made before the file time was
    recorded is charged it (``"to output time, files included"``); one made before the
    per-output clock, its whole run (``"whole run"``), an upper bound."""
    w = run.wall_time
    if w is not None and np.isfinite(w[i]):
        f = run.files_wall_time
        if f is not None and np.isfinite(f[i]):
            return {"wall_s": float(w[i] - f[i]), "wall_s_files": float(f[i]),
                    "wall_s_source": "to output time"}
        return {"wall_s": float(w[i]), "wall_s_files": math.nan,
                "wall_s_source": "to output time, files included"}
    total = (run.summary.get("diagnostics") or {}).get("wall_s")
    return {"wall_s": total, "wall_s_files": math.nan, "wall_s_source": "whole run"}


def _steps_to_output(diag, i, n_times):
    at = diag.get("steps_at_output")
    if at is not None and len(at) == n_times:
        return int(at[i])
    last = i == n_times - 1 and diag.get("steps") is not None
    return int(diag["steps"]) if last else math.nan


def common_record(run: Run, i: int, t: float, exact) -> dict:
    """Identity, cost, mass and C-range fields of output ``i`` (time ``t``) of ``run``."""
    s = run.summary
    p = run.parameters
    diag = s.get("diagnostics") or {}
    rec: dict[str, Any] = {
        "scenario": s.get("scenario", p.get("scenario", "")),
        "case": s.get("case", p.get("name", "")),
        "key": s.get("key", run.path.name),
        "status": s.get("status"),
        "exact": exact,
        "t": float(t),
        "dx": float(p.get("numerics", {}).get("dx", math.nan)),
        # the numerics a resolution curve holds fixed (time to accuracy keeps curves of
        # other smoothing lengths and step sizes apart)
        "h_factor": float(p.get("numerics", {}).get("h_factor", math.nan)),
        "cfl": float(p.get("numerics", {}).get("cfl", math.nan)),
        "grid_dx": float(p.get("output", {}).get("grid_dx", math.nan)),
        "L": _length(p),
        "n_particles": diag.get("n_particles"),
        "steps": diag.get("steps"),
        # steps taken to this output time (runs made before they were recorded: the whole
        # run's where it has one output, else NaN)
        "steps_to_output": _steps_to_output(diag, i, len(run.times)),
        "wall_s_run": diag.get("wall_s"),
        "terms": ", ".join(s.get("terms") or []),
    }
    rec.update(wall_at_output(run, i))
    part = run.particles
    h = part.get("h")
    rec["h_min"] = float(np.nanmin(h[:, i])) if h is not None and np.isfinite(h[:, i]).any() \
        else math.nan
    vol = diag.get("water_volume")
    rec["volume_drift"] = (float((vol[i] - vol[0]) / vol[0]) if vol and len(vol) > i and vol[0]
                           else math.nan)
    masses = diag.get("solute_mass") or []
    first = True
    kept_all = True
    for k, name in enumerate(run.tracer_names):
        du = float(p["tracer"][name].get("Du", 0.0))
        rec[f"Du_{name}"] = du
        drift = math.nan
        if len(masses) > i and len(masses[0]) > k:
            m0, mt = float(masses[0][k]), float(masses[i][k])
            drift = (mt - m0) / m0 if m0 != 0.0 else (mt - m0)
        rec[f"mass_drift_{name}"] = drift
        c = part.get(name)
        if c is not None and np.isfinite(c[:, i]).any():
            ci = c[:, i]
            rec[f"c_min_{name}"] = float(np.nanmin(ci))
            rec[f"c_max_{name}"] = float(np.nanmax(ci))
            present = np.isfinite(ci) & np.isfinite(c[:, 0])
            kept = bool(np.all(ci[present] == c[present, 0]))
        else:
            cmin = diag.get("c_min") or []
            cmax = diag.get("c_max") or []
            rec[f"c_min_{name}"] = float(cmin[i][k]) if len(cmin) > i else math.nan
            rec[f"c_max_{name}"] = float(cmax[i][k]) if len(cmax) > i else math.nan
            kept = False
        rec[f"c_exact_kept_{name}"] = kept
        kept_all = kept_all and kept
        if first:
            for f in ("Du", "mass_drift", "c_min", "c_max", "c_exact_kept"):
                rec[f] = rec[f"{f}_{name}"]
            first = False
    if run.tracer_names:
        rec["c_exact_kept"] = kept_all
    return rec

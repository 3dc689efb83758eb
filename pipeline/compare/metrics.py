"""Error norms of finished runs against the analytic dam-break solutions.

One run is a directory ``OUT/<key>/`` with ``grid.nc`` (dims ``time, x``; dry points
NaN), ``particles.nc`` (dims ``trajectory, time``) and ``run.json``.
:func:`run_metrics` reads it and returns, per output time ``t > 0``, one flat record
(a dict of scalars); :func:`metrics_table` stacks the records of many runs into a
:class:`pandas.DataFrame` (one row per run and time). :func:`fit_order` and
:func:`convergence_table` turn a resolution study into observed orders.

Which exact solution applies comes from the scene's ``[case.compare]`` table
(``exact`` in {"ritter", "stoker", "lake_at_rest", None}, ``reach_margin``). That table
is not part of the run parameters, so :func:`run_metrics` takes it from the ``scene``
argument, else from the scenario file ``scenarios/<scenario>.toml`` (looked up in the
working directory and next to the package), else infers it from the initial state
(one water column against a dry bed: Ritter; two still depths: Stoker).

Record fields (``<n>`` = tracer name; the unsuffixed ``Du``, ``mass_drift``, ``c_min``,
``c_max``, ``c_exact_kept``, ``l1_c`` ... refer to the first tracer):

always
    scenario, case, key, status, exact, t, dx, grid_dx, n_particles, steps, wall_s,
    terms (comma separated), ``Du_<n>``, ``mass_drift_<n>`` = (M(t) - M(0)) / M(0),
    ``c_min_<n>``, ``c_max_<n>`` over the particles, ``c_exact_kept_<n>`` (every
    particle's C equals its own initial value exactly), h_min (particles),
    volume_drift (water volume), ``l1_h_domain_mean`` = (1/L) sum |h - h_exact| dx
    over the whole grid with dry = 0 (the finite-volume peers' measure).

ritter
    h0, x0; l1_h, l2_h, linf_h, l1_u, l2_u, linf_u over the exact wetted region;
    ``l1_c`` ... over grid points wet in both; front_particle, front_grid (h > 1e-3),
    front_exact, front_err_particle, front_err_grid (m), c_exact_kept.

stoker
    h_left, h_right, C_left, C_right, x0, reach_lo, reach_hi; the six h/u norms over the
    disturbed reach; h_m_exact, h_m, h_m_rel_err; shock_x, shock_exact, shock_err,
    shock_err_dx; contact_x, contact_exact, contact_err, contact_err_dx; l1_c (relative,
    on the grid over the reach), l2_c, linf_c, l1_c_domain_mean and l1_c_rel_domain
    (whole channel, the peers' measures);
    exact_applies_c (False where Du > 0: the contact is diffused and the Du = 0
    solution is only a guide).
"""
from __future__ import annotations

import json
import math
import pathlib
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd

from ..exact import ritter, ritter_front, stoker, stoker_contact, stoker_state, stoker_tracer

__all__ = [
    "FRONT_THRESHOLD",
    "MIDDLE_BAND",
    "load_run",
    "run_metrics",
    "metrics_table",
    "fit_order",
    "observed_orders",
    "convergence_table",
    "self_convergence",
    "dambreak_parameters",
    "exact_profiles",
    "norms",
]

#: Depth (m) above which a grid point counts as wet when locating the front.
FRONT_THRESHOLD = 1e-3
#: Distance (m) kept from the fan tail and from the shock when measuring the middle state.
MIDDLE_BAND = 10.0

_RUN_FILES = ("run.json", "grid.nc", "particles.nc")


# --------------------------------------------------------------------------- reading

class Run:
    """A run directory read into memory: ``summary`` (run.json), ``times`` (model s),
    ``grid`` (dict name -> (n_times, n_x) array, plus ``x``) and ``particles`` (dict
    name -> (n_particles, n_times) array)."""

    def __init__(self, path, summary, times, grid, particles):
        self.path = pathlib.Path(path)
        self.summary = summary
        self.times = times
        self.grid = grid
        self.particles = particles

    @property
    def parameters(self) -> dict:
        return self.summary.get("parameters", {})

    @property
    def tracer_names(self) -> list[str]:
        return list(self.parameters.get("tracer", {}))

    def scene(self):
        """The validated Scene of the run's parameters (``compare`` left at default)."""
        from ..scenario import Scene

        return Scene.model_validate(self.parameters)


def _read_nc(path) -> tuple[np.ndarray, dict]:
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as ds:
        out = {k: np.asarray(ds[k].values, dtype=float) for k in ds.data_vars}
        for c in ds.coords:
            if c != "time":
                out[c] = np.asarray(ds[c].values, dtype=float)
        t = np.asarray(ds["time"].values, dtype=float)
    return t, out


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
    tp, particles = _read_nc(ppath)
    times = np.asarray(summary.get("times") or tg, dtype=float)
    if len(times) != len(tg) or len(times) != len(tp):
        raise ValueError(f"{d}: run.json has {len(times)} times, grid.nc {len(tg)}, "
                         f"particles.nc {len(tp)}")
    # grid fields are (time, x); particle fields (trajectory, time)
    return Run(d, summary, times, grid, particles)


# --------------------------------------------------------------------------- compare info

def _scenario_candidates(scenario: str) -> list[pathlib.Path]:
    here = pathlib.Path(__file__).resolve().parents[2]
    return [pathlib.Path.cwd() / "scenarios" / f"{scenario}.toml",
            here / "scenarios" / f"{scenario}.toml"]


def _compare_from_file(scenario: str, case: str):
    """``(exact, reach_margin)`` from the scenario file, or None if not found."""
    if not scenario or not case:
        return None
    from ..scenario import load_scene

    for p in _scenario_candidates(scenario):
        if p.exists():
            try:
                sc = load_scene(p, case)
            except Exception:  # the file changed under us: infer instead
                continue
            return sc.compare.exact, float(sc.compare.reach_margin)
    return None


def _initial(scene, x) -> tuple[np.ndarray, dict]:
    from ..scenario import initial_tracer, initial_water

    depth, _vel, _wet = initial_water(scene, x)
    conc = {name: initial_tracer(scene, name, x) for name in scene.tracer_names}
    return depth, conc


def dambreak_parameters(scene) -> dict:
    """Riemann data of a 1D dam-break scene read from its initial state.

    The dam is the water-region end point in the domain's interior where the initial
    depth jumps the most. Returns ``x0``, ``h_left``, ``h_right`` and per tracer
    ``C_left``/``C_right`` (dict name -> value), evaluated just either side of ``x0``.
    """
    a, b = (float(v) for v in scene.domain.x)
    length = b - a
    eps = 1e-7 * max(length, 1.0)
    ends = sorted({float(e) for w in scene.water for e in w.x if a + eps < float(e) < b - eps})
    if not ends:
        raise ValueError(f"case {scene.name!r}: no dam (no water region ends inside the domain)")
    xs = np.array(ends)
    left, cl = _initial(scene, xs - eps)
    right, cr = _initial(scene, xs + eps)
    i = int(np.argmax(np.abs(left - right)))
    return {
        "x0": float(xs[i]),
        "h_left": float(left[i]),
        "h_right": float(right[i]),
        "C_left": {k: float(v[i]) for k, v in cl.items()},
        "C_right": {k: float(v[i]) for k, v in cr.items()},
    }


def _infer_exact(scene) -> str | None:
    try:
        p = dambreak_parameters(scene)
    except ValueError:
        return None
    if p["h_left"] > 0.0 and p["h_right"] == 0.0:
        return "ritter"
    if p["h_left"] > p["h_right"] > 0.0:
        return "stoker"
    return None


# --------------------------------------------------------------------------- norms

def norms(sim, ref, mask=None) -> dict:
    """``l1`` = sum|s - r| / sum|r|, ``l2`` = sqrt(sum (s - r)^2 / sum r^2) and
    ``linf`` = max|s - r| over ``mask``; NaN in ``sim`` counts as 0 (dry). Relative
    norms are NaN where the reference vanishes on the mask."""
    s = np.nan_to_num(np.asarray(sim, float), nan=0.0)
    r = np.asarray(ref, float)
    if mask is not None:
        s, r = s[mask], r[mask]
    if s.size == 0:
        return {"l1": math.nan, "l2": math.nan, "linf": math.nan}
    e = s - r
    d1 = float(np.sum(np.abs(r)))
    d2 = float(np.sum(r * r))
    return {
        "l1": float(np.sum(np.abs(e)) / d1) if d1 > 0 else math.nan,
        "l2": float(math.sqrt(np.sum(e * e) / d2)) if d2 > 0 else math.nan,
        "linf": float(np.max(np.abs(e))),
    }


def _put(rec: dict, name: str, n: dict) -> None:
    for k, v in n.items():
        rec[f"{k}_{name}"] = v


def _crossing(x: np.ndarray, f: np.ndarray, level: float, start: int = 0,
              falling: bool = True) -> float:
    """First x (linearly interpolated) at index >= ``start`` where ``f`` crosses
    ``level`` downwards (``falling``) or upwards; NaN if it never does."""
    below = f < level if falling else f > level
    idx = np.nonzero(below[start:])[0]
    if idx.size == 0:
        return math.nan
    j = start + int(idx[0])
    if j == 0 or j == start:
        return float(x[j])
    f0, f1 = f[j - 1], f[j]
    if not (np.isfinite(f0) and np.isfinite(f1)) or f0 == f1:
        return float(x[j])
    w = (f0 - level) / (f0 - f1)
    return float(x[j - 1] + w * (x[j] - x[j - 1]))


def exact_profiles(exact: str, params: dict, x, t: float, g: float, tracer: str | None = None):
    """``(h, u, C)`` of the exact solution at ``x``, time ``t`` (``C`` None without a
    tracer). ``params`` as returned by :func:`dambreak_parameters`."""
    x = np.asarray(x, float)
    x0, hl, hr = params["x0"], params["h_left"], params["h_right"]
    if exact == "ritter":
        h, u = ritter(x, t, h0=hl, x0=x0, g=g)
        c = None
        if tracer is not None:
            c = np.where(h > 0.0, params["C_left"][tracer], np.nan)
        return h, u, c
    if exact == "stoker":
        h, u = stoker(x, t, hl, hr, x0=x0, g=g)
        c = None
        if tracer is not None:
            c = stoker_tracer(x, t, params["C_left"][tracer], params["C_right"][tracer], x0=x0,
                              h_left=hl, h_right=hr, g=g)
        return h, u, c
    if exact == "lake_at_rest":
        raise NotImplementedError("lake_at_rest profiles need the bed; not a dam break")
    raise ValueError(f"unknown exact solution {exact!r}")


# --------------------------------------------------------------------------- one run

def _length(p: dict) -> float:
    try:
        a, b = p["domain"]["x"]
        return float(b) - float(a)
    except (KeyError, TypeError, ValueError):
        return math.nan


def _common(run: Run, i: int, t: float, exact) -> dict:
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
        "grid_dx": float(p.get("output", {}).get("grid_dx", math.nan)),
        "L": _length(p),
        "n_particles": diag.get("n_particles"),
        "steps": diag.get("steps"),
        "wall_s": diag.get("wall_s"),
        "terms": ", ".join(s.get("terms") or []),
    }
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


def _ritter_metrics(rec, run, i, t, params, g):
    xg = run.grid["x"]
    hg = run.grid["h"][i]
    ug = run.grid["u"][i]
    he, ue, _ = exact_profiles("ritter", params, xg, t, g)
    wet = he > 0.0
    rec["h0"] = params["h_left"]
    rec["x0"] = params["x0"]
    _put(rec, "h", norms(hg, he, wet))
    _put(rec, "u", norms(ug, ue, wet))
    rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
    xp = run.particles["x"][:, i]
    front_exact = ritter_front(t, h0=params["h_left"], x0=params["x0"], g=g)
    rec["front_exact"] = front_exact
    rec["front_particle"] = float(np.nanmax(xp)) if np.isfinite(xp).any() else math.nan
    wet_grid = np.nan_to_num(hg, nan=0.0) > FRONT_THRESHOLD
    rec["front_grid"] = float(xg[wet_grid].max()) if wet_grid.any() else math.nan
    rec["front_err_particle"] = rec["front_particle"] - front_exact
    rec["front_err_grid"] = rec["front_grid"] - front_exact
    dx = rec["dx"]
    rec["front_err_particle_dx"] = rec["front_err_particle"] / dx
    rec["front_err_grid_dx"] = rec["front_err_grid"] / dx
    first = True
    for name in run.tracer_names:
        cg = run.grid.get(name)
        if cg is None:
            continue
        _, _, ce = exact_profiles("ritter", params, xg, t, g, tracer=name)
        both = wet & np.isfinite(cg[i])
        n = norms(cg[i], np.nan_to_num(ce, nan=0.0), both)
        _put(rec, f"c_{name}", n)
        rec[f"exact_applies_c_{name}"] = rec[f"Du_{name}"] == 0.0
        if first:
            _put(rec, "c", n)
            rec["exact_applies_c"] = rec[f"exact_applies_c_{name}"]
            first = False


def _stoker_metrics(rec, run, i, t, params, g, margin):
    hl, hr, x0 = params["h_left"], params["h_right"], params["x0"]
    st = stoker_state(hl, hr, g)
    xg = run.grid["x"]
    hg = run.grid["h"][i]
    ug = run.grid["u"][i]
    he, ue, _ = exact_profiles("stoker", params, xg, t, g)
    lo = x0 + st["head_speed"] * t - margin
    hi = x0 + st["shock_speed"] * t + margin
    reach = (xg >= lo) & (xg <= hi)
    rec.update(h_left=hl, h_right=hr, x0=x0, reach_lo=lo, reach_hi=hi, reach_margin=margin)
    _put(rec, "h", norms(hg, he, reach))
    _put(rec, "u", norms(ug, ue, reach))
    rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
    dx = rec["dx"]

    # middle state from the particles
    tail = x0 + st["tail_speed"] * t
    shock = x0 + st["shock_speed"] * t
    xp = run.particles["x"][:, i]
    hp = run.particles["h"][:, i]
    band = (xp >= tail + MIDDLE_BAND) & (xp <= shock - MIDDLE_BAND) & np.isfinite(hp)
    rec["h_m_exact"] = st["h_m"]
    rec["u_m_exact"] = st["u_m"]
    rec["h_m"] = float(np.median(hp[band])) if band.any() else math.nan
    rec["h_m_rel_err"] = (rec["h_m"] - st["h_m"]) / st["h_m"]
    rec["h_m_samples"] = int(band.sum())

    # shock: first grid point past the fan tail below (h_m + h_R)/2 (interpolated)
    level = 0.5 * (st["h_m"] + hr)
    start = int(np.searchsorted(xg, tail, side="right"))
    hfill = np.nan_to_num(hg, nan=0.0)
    rec["shock_exact"] = shock
    rec["shock_x"] = _crossing(xg, hfill, level, start=start) if start < xg.size else math.nan
    rec["shock_err"] = rec["shock_x"] - shock
    rec["shock_err_dx"] = rec["shock_err"] / dx

    # contact: the particles' C (sorted by x) first crossing (C_L + C_R)/2
    order = np.argsort(np.where(np.isfinite(xp), xp, np.inf))
    xs = xp[order]
    contact_exact = stoker_contact(t, hl, hr, x0=x0, g=g)
    rec["contact_exact"] = contact_exact
    first = True
    for name in run.tracer_names:
        cl, cr = params["C_left"][name], params["C_right"][name]
        cp = run.particles.get(name)
        cx = math.nan
        if cp is not None and cl != cr:
            cs = cp[order, i]
            ok = np.isfinite(xs) & np.isfinite(cs)
            cx = _crossing(xs[ok], cs[ok], 0.5 * (cl + cr), falling=cl > cr)
        out = {"contact_x": cx, "contact_err": cx - contact_exact,
               "contact_err_dx": (cx - contact_exact) / dx}
        cg = run.grid.get(name)
        if cg is not None:
            ce = stoker_tracer(xg, t, cl, cr, x0=x0, h_left=hl, h_right=hr, g=g)
            n = norms(cg[i], ce, reach)
            cfill = np.nan_to_num(cg[i], nan=0.0)
            extra = {
                "l1_c_domain_mean": float(np.mean(np.abs(cfill - ce))),
                "l1_c_rel_domain": float(np.sum(np.abs(cfill - ce)) / np.sum(np.abs(ce)))
                if np.sum(np.abs(ce)) > 0 else math.nan,
            }
        else:
            n, extra = {}, {}
        applies = rec[f"Du_{name}"] == 0.0
        for k, v in out.items():
            rec[f"{k}_{name}"] = v
        for k, v in n.items():
            rec[f"{k}_c_{name}"] = v
        for k, v in extra.items():
            rec[f"{k}_{name}"] = v
        rec[f"exact_applies_c_{name}"] = applies
        rec[f"C_left_{name}"], rec[f"C_right_{name}"] = cl, cr
        if first:
            rec.update(out)
            for k, v in n.items():
                rec[f"{k}_c"] = v
            rec.update(extra)
            rec["exact_applies_c"] = applies
            rec["C_left"], rec["C_right"] = cl, cr
            first = False


def run_metrics(run_dir, scene=None, *, exact=..., reach_margin=None) -> dict:
    """Metrics of one finished run, ``{t: record}`` for every output time ``t > 0``.

    ``scene`` (optional) supplies ``compare.exact`` and ``compare.reach_margin``;
    ``exact``/``reach_margin`` given here win over it. Without either, the scenario
    file is looked up and, failing that, the exact solution is inferred from the
    initial state. The flow parameters (h0, x0, ...) always come from the run's own
    ``run.json`` parameters.
    """
    run = load_run(run_dir)
    s = run.summary
    run_scene = run.scene()
    margin = reach_margin
    found = None
    if scene is not None:
        found = (scene.compare.exact, float(scene.compare.reach_margin))
    elif exact is ... or margin is None:
        found = _compare_from_file(s.get("scenario", ""), s.get("case", ""))
    if exact is ...:
        exact = found[0] if found is not None else _infer_exact(run_scene)
    if margin is None:
        margin = found[1] if found is not None else float(run_scene.compare.reach_margin)
    g = float(run_scene.physics.g)
    params = dambreak_parameters(run_scene) if exact in ("ritter", "stoker") else None

    out: dict[float, dict] = {}
    for i, t in enumerate(run.times):
        if t <= 0.0:
            continue
        rec = _common(run, i, float(t), exact)
        if exact == "ritter":
            _ritter_metrics(rec, run, i, float(t), params, g)
        elif exact == "stoker":
            _stoker_metrics(rec, run, i, float(t), params, g, margin)
        elif exact == "lake_at_rest":
            _lake_metrics(rec, run, i)
        elif exact in ("tophat", "unit_step"):
            _advection_metrics(rec, run, i, float(t), exact, g)
        elif exact == "bump":
            _bump_metrics(rec, run, i, float(t), g)
        rec["run_dir"] = str(run.path)
        out[float(t)] = rec
    return out


def advection_exact_profiles(exact: str, parameters: dict, x, t: float, g: float,
                             tracer: str | None = None):
    """``(h, u, C)`` of the exact solution of cases 1, 2 and 4 at ``x`` and time ``t``,
    with its parameters read from a run's ``parameters`` (the uniform flow and the initial
    tracer region for "tophat"/"unit_step"; the imposed discharge and outflow depth for
    "bump"). ``C`` is None without a tracer. One place for the metrics and the figures."""
    from ..exact import (goutal_maurel, pulsed_tracer, tophat, travel_time, unit_step)

    x = np.asarray(x, float)
    p = parameters
    if exact == "bump":
        q = float(p["boundary"]["left"]["discharge"])
        h_out = float(p["boundary"]["right"]["depth"])
        h, u = goutal_maurel(x, q=q, h_out=h_out, g=g)
        c = None if tracer is None else pulsed_tracer(
            x, t, lambda xx: travel_time(xx, q=q, h_out=h_out, g=g))
        return h, u, c
    w = p["water"][0]
    u0, d0 = float(w["velocity"]), float(w["depth"])
    c = None
    if tracer is not None:
        reg = p["tracer"][tracer]["initial"][0]
        (a, b), c0 = reg["x"], float(reg["value"])
        du = float(p["tracer"][tracer].get("Du", 0.0))
        if exact == "tophat":
            c = tophat(x, t, u0, a, b, c_in=c0, Du=du)
        else:
            c_b = float(p["boundary"]["left"]["tracer"][tracer])
            c = unit_step(x, t, u0, du, c_boundary=c_b, slug=(a, b), c_slug=c0)
    return np.full_like(x, d0), np.full_like(x, u0), c


def _advection_metrics(rec: dict, run: Run, i: int, t: float, exact: str, g: float) -> None:
    """Cases 1 and 2: C against the top hat / the unit step, at the particles (exact
    evaluated at each particle) and on the grid; flow uniformity; grid Peclet number."""
    name = run.tracer_names[0]
    w = run.parameters["water"][0]
    u, d = float(w["velocity"]), float(w["depth"])
    du = float(run.parameters["tracer"][name].get("Du", 0.0))

    def ex(x):
        return advection_exact_profiles(exact, run.parameters, x, t, g, tracer=name)[2]
    xp = run.particles["x"][:, i]
    ok = np.isfinite(xp)
    cp = run.particles[name][ok, i]
    _put(rec, "c_particles", norms(cp, ex(xp[ok])))
    xg = run.grid["x"]
    _put(rec, "c", norms(run.grid[name][i], ex(xg)))
    rec["c_peak_grid"] = float(np.nanmax(run.grid[name][i]))
    hp, up = run.particles["h"][ok, i], run.particles["u"][ok, i]
    rec["h_uniformity"] = float(np.max(np.abs(hp - d)) / d)
    rec["u_uniformity"] = float(np.max(np.abs(up - u)) / abs(u))
    rec["peclet"] = float(u * rec["dx"] / du) if du > 0 else math.inf
    res = (run.summary.get("diagnostics") or {}).get("solute_balance_residual")
    if res and len(res) > i:
        m0 = (run.summary["diagnostics"]["solute_mass"][0] or [math.nan])[0]
        rec["balance_residual"] = float(res[i][0] / m0) if m0 else float(res[i][0])


def _bump_metrics(rec: dict, run: Run, i: int, t: float, g: float) -> None:
    """Case 4: steady depth against Goutal-Maurel, jump position, discharge uniformity away
    from the jump, and C against C_in(t - tau(x)) at the particles."""
    from ..exact import goutal_maurel, goutal_maurel_jump

    p = run.parameters
    q = float(p["boundary"]["left"]["discharge"])
    h_out = float(p["boundary"]["right"]["depth"])
    xg = run.grid["x"]
    hg, ug = run.grid["h"][i], run.grid["u"][i]
    he, ue, _ = advection_exact_profiles("bump", p, xg, t, g)
    _put(rec, "h", norms(hg, he))
    _put(rec, "u", norms(ug, ue))
    rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
    xs = goutal_maurel_jump(q=q, h_out=h_out, g=g)
    mid = 0.5 * (float(goutal_maurel(xs - 1e-6, q=q, h_out=h_out, g=g)[0])
                 + float(goutal_maurel(xs + 1e-6, q=q, h_out=h_out, g=g)[0]))
    sel = (xg > 10.5) & np.isfinite(hg)
    rec["jump_exact"] = xs
    rec["jump_x"] = _crossing(xg[sel], hg[sel], mid, falling=False)
    rec["jump_err"] = rec["jump_x"] - xs
    away = np.abs(xg - xs) > 0.5
    rec["q_uniformity"] = float(np.nanmax(np.abs(hg[away] * ug[away] / q - 1.0)))
    name = run.tracer_names[0] if run.tracer_names else None
    if name is not None:
        xp = run.particles["x"][:, i]
        ok = np.isfinite(xp)
        ce = advection_exact_profiles("bump", p, xp[ok], t, g, tracer=name)[2]
        _put(rec, "c_particles", norms(run.particles[name][ok, i], ce))
        rec["c_min"] = float(np.nanmin(run.particles[name][ok, i]))
        rec["c_max"] = float(np.nanmax(run.particles[name][ok, i]))


def _lake_metrics(rec: dict, run: Run, i: int) -> None:
    """Lake at rest: the exact solution is the initial state (u = 0, eta = eta at t = 0).
    ``max_u`` (m/s) over the particles, ``eta_dev`` the largest change of the particles'
    free surface since t = 0 (m), ``linf_u`` / ``linf_eta`` the same on the grid."""
    part, grid = run.particles, run.grid
    rec["max_u"] = float(np.nanmax(np.abs(part["u"][:, i])))
    rec["eta_dev"] = float(np.nanmax(np.abs(part["eta"][:, i] - part["eta"][:, 0])))
    rec["linf_u"] = float(np.nanmax(np.abs(grid["u"][i])))
    rec["linf_eta"] = float(np.nanmax(np.abs(grid["eta"][i] - grid["eta"][0])))


def metrics_table(run_dirs: Iterable, scenes: Mapping | None = None) -> pd.DataFrame:
    """One row per (run, output time t > 0) of :func:`run_metrics`.

    ``run_dirs``: run directories (a run that cannot be read is skipped with a
    warning row ``status = 'unreadable'``). ``scenes``: optional mapping run dir ->
    Scene (for the compare settings)."""
    rows = []
    for d in run_dirs:
        sc = None
        if scenes is not None:
            sc = scenes.get(d, scenes.get(str(d)))
        try:
            rows.extend(run_metrics(d, sc).values())
        except (FileNotFoundError, ValueError, OSError) as exc:
            rows.append({"run_dir": str(d), "status": "unreadable", "error": str(exc)})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- convergence

def fit_order(h_values, errors) -> float:
    """Least-squares slope of log(error) against log(h) (the observed order).

    Non-finite or non-positive pairs are dropped; NaN with fewer than two left or
    a single distinct h."""
    h = np.asarray(h_values, float).ravel()
    e = np.asarray(errors, float).ravel()
    ok = np.isfinite(h) & np.isfinite(e) & (h > 0) & (e > 0)
    h, e = h[ok], e[ok]
    if h.size < 2 or np.unique(h).size < 2:
        return math.nan
    lh, le = np.log(h), np.log(e)
    lh0 = lh - lh.mean()
    return float(np.sum(lh0 * (le - le.mean())) / np.sum(lh0 * lh0))


def observed_orders(h_values, errors) -> np.ndarray:
    """Order between successive resolutions, ``log(e_i-1 / e_i) / log(h_i-1 / h_i)``
    (input order kept; the first entry is NaN)."""
    h = np.asarray(h_values, float)
    e = np.asarray(errors, float)
    out = np.full(h.shape, math.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(1, h.size):
            if h[i] > 0 and h[i - 1] > 0 and e[i] > 0 and e[i - 1] > 0 and h[i] != h[i - 1]:
                out[i] = math.log(e[i - 1] / e[i]) / math.log(h[i - 1] / h[i])
    return out


def convergence_table(metrics_df: pd.DataFrame, quantity: str = "l1_h",
                      by: tuple[str, ...] = ("case", "t")) -> pd.DataFrame:
    """Resolution study of ``quantity``: one row per (case, t, dx), coarse to fine,
    with ``error``, ``observed_order`` (against the next coarser dx) and
    ``fitted_order`` (:func:`fit_order` over the group). Repeated dx keep the first
    row; rows without the quantity are left out."""
    cols = ["case", "t", "dx", "quantity", "error", "observed_order", "fitted_order",
            "n_particles", "wall_s"]
    if metrics_df is None or metrics_df.empty or quantity not in metrics_df:
        return pd.DataFrame(columns=cols)
    df = metrics_df[np.isfinite(pd.to_numeric(metrics_df[quantity], errors="coerce"))]
    parts = []
    for keys, grp in df.groupby(list(by), sort=True):
        grp = grp.sort_values("dx", ascending=False).drop_duplicates("dx")
        err = grp[quantity].to_numpy(float)
        dx = grp["dx"].to_numpy(float)
        part = pd.DataFrame({
            "case": grp["case"].to_numpy(),
            "t": grp["t"].to_numpy(float),
            "dx": dx,
            "quantity": quantity,
            "error": err,
            "observed_order": observed_orders(dx, err),
            "fitted_order": fit_order(dx, err),
            "n_particles": grp["n_particles"].to_numpy() if "n_particles" in grp else np.nan,
            "wall_s": grp["wall_s"].to_numpy() if "wall_s" in grp else np.nan,
        })
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=cols)
    return pd.concat(parts, ignore_index=True)[cols]


def self_convergence(metrics_df: pd.DataFrame, variable: str = "C",
                     by: tuple[str, ...] = ("case", "t")) -> pd.DataFrame:
    """Errors against the finest run of each (case, t) group, where no exact solution
    covers ``variable`` (the Du > 0 tracer, say): the finest grid field is interpolated
    linearly onto each coarser run's grid and ``sum|q - q_ref| / sum|q_ref|`` is taken
    over the run's reach (``reach_lo``..``reach_hi`` where the record has them, else the
    whole channel); NaN (dry) counts as 0. Columns: case, t, dx, ref_dx, variable,
    error (relative L1), observed_order, fitted_order (the finest run itself left out)."""
    cols = ["case", "t", "dx", "ref_dx", "variable", "error", "observed_order",
            "fitted_order"]
    if metrics_df is None or metrics_df.empty or "run_dir" not in metrics_df:
        return pd.DataFrame(columns=cols)
    cache: dict[str, Run] = {}

    def get(d):
        if d not in cache:
            cache[d] = load_run(d)
        return cache[d]

    parts = []
    for _, grp in metrics_df.groupby(list(by), sort=True):
        grp = grp.sort_values("dx", ascending=False).drop_duplicates("dx")
        if len(grp) < 2:
            continue
        ref_row = grp.iloc[-1]
        ref = get(ref_row["run_dir"])
        if variable not in ref.grid:
            continue
        it = int(np.argmin(np.abs(ref.times - float(ref_row["t"]))))
        xr_, qr = ref.grid["x"], np.nan_to_num(ref.grid[variable][it], nan=0.0)
        rows = []
        for _, r in grp.iloc[:-1].iterrows():
            run = get(r["run_dir"])
            i = int(np.argmin(np.abs(run.times - float(r["t"]))))
            x = run.grid["x"]
            q = np.nan_to_num(run.grid[variable][i], nan=0.0)
            qref = np.interp(x, xr_, qr)
            lo = r.get("reach_lo", math.nan)
            hi = r.get("reach_hi", math.nan)
            mask = (x >= lo) & (x <= hi) if np.isfinite(lo) and np.isfinite(hi) \
                else np.ones(x.shape, bool)
            den = float(np.sum(np.abs(qref[mask])))
            err = float(np.sum(np.abs(q[mask] - qref[mask])) / den) if den > 0 else math.nan
            rows.append({"case": r["case"], "t": float(r["t"]), "dx": float(r["dx"]),
                         "ref_dx": float(ref_row["dx"]), "variable": variable, "error": err})
        part = pd.DataFrame(rows)
        part["observed_order"] = observed_orders(part["dx"].to_numpy(), part["error"].to_numpy())
        part["fitted_order"] = fit_order(part["dx"], part["error"])
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=cols)
    return pd.concat(parts, ignore_index=True)[cols]

"""Spills in uniform flow as a registered exact solution (``exact = "spill"``): the scene's
releases of one tracer in a uniform channel, by :mod:`pipeline.exact.release`.

Parameters default to the scene: the tracer (the first one released), the uniform
initial depth and velocity, the channel width (``domain.width``), the tracer's ``Du`` and
``decay``, and its ``limit`` as the receptor threshold (``threshold``; without a limit half
of the exact peak at each receptor). The releases are always the scene's.

Record fields: l1_c, l2_c, linf_c (grid against the exact profile), c_peak_grid; per
receptor ``<name>``: ``arrival_<name>``, ``arrival_exact_<name>`` (s), ``travel_err_<name>``
(the arrival error relative to the exact travel time from the first release's start),
``peak_<name>``, ``peak_exact_<name>`` (kg m-3), ``peak_err_<name>`` (relative); the worst
of them ``travel_err_max``, ``peak_err_max``; ``balance_residual`` (the solute balance
residual over the mass released so far).
"""
from __future__ import annotations

import functools
import math
from typing import Optional

import numpy as np
from pydantic import Field

from .detect import facts
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, register, \
    uniform_flow_getters
from .release import Continuous, Flow, Instantaneous, concentration, series_quantities

__all__ = ["Spill", "scene_flow", "scene_releases"]


class SpillParams(Parameters):
    tracer: Optional[str] = None
    u: Optional[float] = Field(default=None, allow_inf_nan=False)
    depth: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    width: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    Du: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    decay: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    threshold: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)


def scene_releases(scene, tracer: str) -> list:
    """The scene's releases of ``tracer`` as :mod:`~pipeline.exact.release` objects."""
    from ..scenario import SeriesT

    out = []
    for r in scene.release:
        if r.tracer != tracer:
            continue
        if not r.continuous:
            out.append(Instantaneous(float(r.mass), float(r.x) if r.is_point
                                     else r.interval, r.time))
            continue
        series = SeriesT.of(r.rate)
        if not r.is_point:
            raise ParameterError("release", "a continuous release over an interval has no "
                                 "exact solution here (give a point)", "spill")
        rate = series.constant if series.kind == "number" else series.scalar()
        knots = tuple(series.root.t) if series.kind == "table" else ()
        out.append(Continuous(rate, float(r.x), float(r.start), float(r.end), knots=knots))
    return out


def scene_flow(p) -> Flow:
    return Flow(U=p.u, depth=p.depth, width=p.width, D=p.Du, decay=p.decay)


def _summary(r, f):
    return (f"receptor travel-time error {f(r.get('travel_err_max'))}, peak error "
            f"{f(r.get('peak_err_max'))}; L1 C on the grid {f(r.get('l1_c'))}; balance "
            f"residual {f(r.get('balance_residual'))} of the released mass")


@functools.lru_cache(maxsize=64)
def _exact_receptor(key: tuple, x: float, t_end: float, thr: Optional[float]):
    flow, releases = key[0], list(key[1])
    f = lambda t: float(concentration(x, t, releases, flow))   # noqa: E731
    q = series_quantities(f, 0.0, t_end)
    level = thr if thr is not None else 0.5 * q["peak"]
    return level, series_quantities(f, 0.0, t_end, (level,))


@register
class Spill(ExactSolution):
    """Releases of one tracer in uniform flow (instantaneous and continuous, diffusion and
    decay) on the infinite line."""

    name = "spill"
    title = "spill in uniform flow (advection-diffusion-decay)"
    Params = SpillParams
    report = ReportSpec(
        sweep_quantities=lambda applies: ["l1_c", "travel_err_max", "peak_err_max"],
        sweep_sets=lambda applies: {"L1 C on the grid": "l1_c",
                                    "receptor travel-time error": "travel_err_max",
                                    "receptor peak error": "peak_err_max"},
        summary=_summary,
        notes={"travel_err_max": "largest |arrival - exact arrival| over the receptors, "
                                 "relative to the exact travel time from the first "
                                 "release's start",
               "peak_err_max": "largest |peak - exact peak| / exact peak over the receptors"})

    def from_scene(self, scene):
        def tracer():
            released = [r.tracer for r in scene.release]
            if not released:
                raise ParameterError("tracer", "the scene releases nothing", self.name)
            return released[0]

        return {
            "tracer": tracer,
            **uniform_flow_getters(scene, self.name),
            "width": lambda: float(scene.domain.channel_width),
            "Du": lambda: float(scene.tracer[tracer()].Du),
            "decay": lambda: float(scene.tracer[tracer()].decay),
            "threshold": lambda: scene.tracer[tracer()].limit,
        }

    def detect(self, scene):
        """Releases into a uniform stream on a line (flat, frictionless)."""
        f = facts(scene)
        return getattr(scene, "ndim", 1) == 1 and f.releases and f.uniform and f.flat and \
            f.frictionless

    def _releases(self, p):
        return scene_releases(p.scene, p.tracer)

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        c = None if tracer is None else concentration(x, t, self._releases(p), scene_flow(p))
        return np.full_like(x, p.depth), np.full_like(x, p.u), c

    def receptors(self, p, run) -> dict:
        """Per receptor: (simulated, exact) arrival, peak and the exact threshold."""
        from ..compare.receptors import open_receptors

        ds = open_receptors(run.path)
        t = np.asarray(ds["time"].values, float)
        key = (scene_flow(p), tuple(self._releases(p)))
        start = min(getattr(r, "start", getattr(r, "t", 0.0)) for r in key[1])
        out = {}
        from ..compare.sensitivity import crossing_quantities

        names = [str(v) for v in np.asarray(ds["station_name"].values).astype(str)]
        for j, name in enumerate(names):
            x = float(ds["x"].values[j])
            level, ex = _exact_receptor(key, x, float(t[-1]), p.threshold)
            c = np.nan_to_num(np.asarray(ds[p.tracer].isel(station=j).values, float))
            q = crossing_quantities(t, c[:, None], level)
            out[name] = dict(level=level, start=start, arrival=float(q["arrival"][0]),
                             arrival_exact=ex["arrival"][level], peak=float(q["peak"][0]),
                             peak_exact=ex["peak"], t_peak=float(q["t_peak"][0]),
                             t_peak_exact=ex["t_peak"], duration=float(q["duration"][0]),
                             duration_exact=ex["duration"][level])
        return out

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import norms, put

        xg = run.grid["x"]
        exact = concentration(xg, t, self._releases(p), scene_flow(p))
        put(rec, "c", norms(run.grid[p.tracer][i], exact))
        rec["c_peak_grid"] = float(np.nanmax(run.grid[p.tracer][i]))
        worst_t = worst_p = 0.0
        try:
            rc = self.receptors(p, run)
        except FileNotFoundError:
            rc = {}
        for name, r in rc.items():
            rec[f"arrival_{name}"], rec[f"arrival_exact_{name}"] = r["arrival"], r["arrival_exact"]
            rec[f"peak_{name}"], rec[f"peak_exact_{name}"] = r["peak"], r["peak_exact"]
            te = abs(r["arrival"] - r["arrival_exact"]) / (r["arrival_exact"] - r["start"])
            pe = abs(r["peak"] - r["peak_exact"]) / r["peak_exact"]
            rec[f"travel_err_{name}"], rec[f"peak_err_{name}"] = te, pe
            worst_t, worst_p = max(worst_t, te), max(worst_p, pe)
        if rc:
            rec["travel_err_max"], rec["peak_err_max"] = worst_t, worst_p
        diag = run.summary.get("diagnostics") or {}
        res, rel = diag.get("solute_balance_residual"), diag.get("solute_released")
        names = list(run.parameters.get("tracer", {}))
        if res and rel and len(res) > i and len(rel) > i and p.tracer in names:
            k = names.index(p.tracer)
            released = rel[i][k] if isinstance(rel[i], (list, tuple)) else rel[i]
            width = float(diag.get("solute_width") or 1.0)
            r = res[i][k] if isinstance(res[i], (list, tuple)) else res[i]
            rec["balance_residual"] = float(r * width / released) if released else math.nan

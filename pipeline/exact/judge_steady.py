"""Steady states as registered exact solutions: the lake at rest, and the transcritical
flow over a bump with a hydraulic jump carrying a pulsed tracer (paper case 4).

Lake at rest: the exact solution is the initial state (u = 0, the free surface of t = 0),
on a line or in the plane. Record fields: ``max_u`` (m/s) the largest speed over the
particles (|u| on a line, sqrt(u^2 + v^2) in the plane), ``eta_dev`` the largest change
of the particles' free surface since t = 0 (m), ``linf_u`` / ``linf_eta`` the same on the
grid.

Bump: the steady flow of the imposed discharge ``q`` (left boundary) and outflow depth
``h_out`` (right boundary; none for a supercritical outflow) over the scene's bed, in the
regime the outlet sets (``regime``: ``"jump"`` as Goutal-Maurel, ``"subcritical"``,
``"transcritical"`` without a jump; ``pipeline.exact.bump``), on a channel from
``x_start``, and ``C(x, t) =
C_in(t - tau(x))`` of the inflow pulses (``c_in`` for ``width`` s every ``period`` s, read
from the left boundary's tracer series). Record fields: the six h/u norms,
l1_h_domain_mean; jump_exact, jump_x (first upward crossing of the mean of the two
conjugate depths downstream of the crest half way to the jump), jump_err (NaN without a
jump); q_uniformity (max |h u / q - 1| away from the jump by 0.3 of the crest-to-jump
distance; everywhere without one);
l1_c_particles ... and c_min / c_max at the particles.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .bump import _profile, bump_bed, goutal_maurel, pulsed_tracer, \
    travel_time
from .detect import facts
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["LakeAtRest", "Bump", "pulse_timing"]

#: fraction of the crest-to-jump distance kept clear of the jump for q_uniformity
JUMP_CLEARANCE = 0.3


@register
class LakeAtRest(ExactSolution):
    """Still water stays still: the exact solution is the initial state."""

    name = "lake_at_rest"
    title = "lake at rest"
    dims = (1, 2)
    report = ReportSpec(
        tables=(Table("Lake at rest: the exact solution is the initial state",
                      ("t", "dx", "max_u", "linf_u", "eta_dev", "linf_eta"),
                      "max_u: largest particle speed (m/s; in 2D from u and v); linf_u: on "
                      "the grid; eta_dev: "
                      "largest change of a particle's free surface since t = 0 (m); "
                      "linf_eta: on the grid."),),
        summary=lambda r, f: (
            f"max |u| particles {f(r.get('max_u'))} m/s, grid {f(r.get('linf_u'))} m/s; "
            f"free-surface change since t = 0: particles {f(r.get('eta_dev'))} m, grid "
            f"{f(r.get('linf_eta'))} m"))

    def detect(self, scene):
        """Still water with a level surface, closed (no open section, no release), no
        tracer that diffuses (that is advection_diffusion's)."""
        f = facts(scene)
        return f.at_rest and f.level and not f.open and not f.releases and \
            not f.tracers_diffusing

    def profiles(self, p, x, t, tracer=None):
        from ..scenario import initial_tracer, initial_water

        x = np.asarray(x, float)
        if p.scene is None:
            raise NotImplementedError("lake_at_rest profiles need the scene (its bed)")
        depth = initial_water(p.scene, x)[0]
        c = None if tracer is None else initial_tracer(p.scene, tracer, x)
        return np.asarray(depth, float), np.zeros_like(x), c

    def centreline(self, p, run, x, t, tracer=None):
        """In the plane: the run's own t = 0 centre line (the initial state), u = 0."""
        if run is None or run.ndim == 1:
            return self.profiles(p, x, t, tracer)
        from ..compare.fields2d import centre_line

        yg = run.grid["y"]
        yc = 0.5 * (yg[0] + yg[-1])
        xg = run.grid["x"]
        line = lambda v: np.interp(x, xg, centre_line(run.grid[v][0], yg, yc))  # noqa: E731
        c = line(tracer) if tracer is not None and tracer in run.grid else None
        return line("h"), np.zeros(np.shape(x)), c

    def metrics(self, rec, run, i, t, p):
        part, grid = run.particles, run.grid
        # the speed: |u| on a line, sqrt(u^2 + v^2) in the plane (files with v)
        sp = np.abs(part["u"][:, i]) if "v" not in part else np.hypot(part["u"][:, i],
                                                                         part["v"][:, i])
        sg = np.abs(grid["u"][i]) if "v" not in grid else np.hypot(grid["u"][i], grid["v"][i])
        rec["max_u"] = float(np.nanmax(sp))
        rec["eta_dev"] = float(np.nanmax(np.abs(part["eta"][:, i] - part["eta"][:, 0])))
        rec["linf_u"] = float(np.nanmax(sg))
        rec["linf_eta"] = float(np.nanmax(np.abs(grid["eta"][i] - grid["eta"][0])))


def _series(spec):
    """A scalar function of t of a boundary time series (number, formula or table)."""
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return lambda t: float(spec)
    if isinstance(spec, str):
        try:
            from ..scenario import time_function
        except ImportError:
            from ..scenario.fields import time_function
        return time_function(spec)
    t_, v_ = getattr(spec, "t", None), getattr(spec, "value", None)
    if t_ is None and isinstance(spec, dict):
        t_, v_ = spec.get("t"), spec.get("value")
    if t_ is None:
        raise ValueError(f"not a time series: {spec!r}")
    return lambda t: float(np.interp(t, np.asarray(t_, float), np.asarray(v_, float)))


def pulse_timing(spec, horizon: float = 100.0, step: float = 1e-3) -> dict:
    """``period``, ``width`` and ``c_in`` of a periodic on/off inflow series, sampled
    every ``step`` s over ``[0, horizon]`` (rounded to ``step``); ``ValueError`` where the
    series is not pulses of one value and one width at one period."""
    f = _series(spec)
    ts = np.arange(0.0, horizon + step / 2, step)
    v = np.array([f(t) for t in ts])
    on = v > 0.0
    if on.all():
        return {"period": step, "width": step, "c_in": float(v[0])}
    vals = np.unique(v[on])
    if vals.size != 1:
        raise ValueError("the inflow tracer takes more than one non-zero value")
    rise = np.nonzero(on[1:] & ~on[:-1])[0] + 1
    fall = np.nonzero(~on[1:] & on[:-1])[0] + 1
    starts = np.concatenate(([0], rise)) if on[0] else rise
    if starts.size < 3 or fall.size < 2:
        raise ValueError("fewer than three pulses in the sampled series")
    period = np.diff(ts[starts])
    n = min(starts.size, fall.size)
    width = ts[fall[:n]] - ts[starts[:n]]
    if np.ptp(period) > 2 * step or np.ptp(width) > 2 * step:
        raise ValueError("the pulses are not periodic with one width")
    rnd = lambda a: float(np.round(np.median(a) / step) * step)  # noqa: E731
    return {"period": rnd(period), "width": rnd(width), "c_in": float(vals[0])}


class BumpParams(Parameters):
    q: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    h_out: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    length: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    #: the channel's upstream end (the bump's coordinates run from it)
    x_start: Optional[float] = Field(default=None, allow_inf_nan=False)
    g: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    tracer: Optional[str] = None
    period: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    width: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    c_in: Optional[float] = Field(default=None, allow_inf_nan=False)


@register
class Bump(ExactSolution):
    """Steady flow over a bump (Goutal-Maurel), pulsed tracer: transcritical with a jump, or,
    as the outlet decides, subcritical everywhere or transcritical without a jump (a
    supercritical outflow, ``h_out`` None: ``bump.bump_regime``)."""

    name = "bump"
    title = "Goutal-Maurel steady flow + pulsed tracer"
    Params = BumpParams
    report = ReportSpec(
        peers="case",
        summary=lambda r, f: (
            f"L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}; jump at "
            f"{f(r.get('jump_x'), '.4g')} m (exact {f(r.get('jump_exact'), '.4g')}, error "
            f"{f(r.get('jump_err'))} m); discharge uniform to {f(r.get('q_uniformity'))} away "
            f"from the jump; L1 C at the particles {f(r.get('l1_c_particles'))}; C in "
            f"[{f(r.get('c_min'), '.4g')}, {f(r.get('c_max'), '.4g')}]"),
        caption="")

    def detect(self, scene):
        """A line's steady flow over a frictionless bed with relief: a constant discharge
        in on the left, an outflow on the right."""
        f = facts(scene)
        left = getattr(scene.boundary, "left", None)
        return (getattr(scene, "ndim", 1) == 1 and not f.flat and f.frictionless
                and scene.domain.left == "inflow" and scene.domain.right == "outflow"
                and left is not None and left.discharge is not None and not f.releases)

    def from_scene(self, scene):
        def boundary(side, key):
            def get():
                b = getattr(scene.boundary, side)
                v = None if b is None else getattr(b, key)
                if v is None and side == "right" and scene.domain.right == "outflow":
                    return None                 # a supercritical outflow imposes nothing
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    name = "q" if key == "discharge" else "h_out"
                    raise ParameterError(name, f"boundary.{side}.{key} is not one constant "
                                         f"number; give {name}", self.name)
                return float(v)
            return get

        def tracer():
            return scene.tracer_names[0] if scene.tracer_names else None

        cache = {}

        def pulse(key):
            def get():
                if "p" not in cache:
                    left = scene.boundary.left
                    name = tracer()
                    if name is None:
                        return None             # no tracer: no pulses to judge
                    if left is None or name not in left.tracer:
                        raise ParameterError(key, "no inflow tracer series in the scene; give "
                                             "period, width and c_in", self.name)
                    try:
                        cache["p"] = pulse_timing(left.tracer[name])
                    except ValueError as exc:
                        raise ParameterError(key, f"{exc}; give period, width and c_in",
                                             self.name) from None
                return cache["p"][key]
            return get

        a, b = (float(v) for v in scene.domain.x)
        return {"q": boundary("left", "discharge"), "h_out": boundary("right", "depth"),
                "length": lambda: b - a, "x_start": lambda: a,
                "g": lambda: float(scene.physics.g),
                "tracer": tracer, "period": pulse("period"), "width": pulse("width"),
                "c_in": pulse("c_in")}

    def bed(self, p):
        """The scene's bed as a callable, None where it is the default Goutal-Maurel bump
        (then the closed form with its exact break points is used)."""
        scene = p.scene
        if scene is None:
            return None
        from ..scenario import bed_elevation

        a = p.x_start or 0.0
        xs = np.linspace(0.0, p.length, 2501)
        b = np.asarray(bed_elevation(scene, xs + a), float)
        if p.length == 25.0 and np.max(np.abs(b - bump_bed(xs))) < 1e-12:
            return None
        return lambda x: np.asarray(bed_elevation(
            scene, np.atleast_1d(np.asarray(x, float)) + a), float).reshape(np.shape(x))

    def _kw(self, p):
        return dict(q=p.q, h_out=p.h_out, g=p.g, bed=self.bed(p), length=p.length)

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float) - (p.x_start or 0.0)     # from the channel's upstream end
        kw = self._kw(p)
        h, u = goutal_maurel(x, **kw)
        c = None
        if tracer is not None:
            c = pulsed_tracer(x, t, lambda xx: travel_time(xx, **kw), period=p.period,
                              width=p.width, c_in=p.c_in)
        return h, u, c

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import crossing, norms, put

        kw = self._kw(p)
        xg = run.grid["x"]
        hg, ug = run.grid["h"][i], run.grid["u"][i]
        he, ue, _ = self.profiles(p, xg, t)
        put(rec, "h", norms(hg, he))
        put(rec, "u", norms(ug, ue))
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
        prof = _profile(p.q, p.h_out, p.g, kw["bed"], p.length)
        a = p.x_start or 0.0
        rec["regime"] = prof.regime
        if prof.regime == "jump":
            xs, x_crest = prof.x_s, prof.x_crest
            mid = 0.5 * (float(goutal_maurel(xs - 1e-6, **kw)[0])
                         + float(goutal_maurel(xs + 1e-6, **kw)[0]))
            sel = (xg - a > x_crest + 0.5 * (xs - x_crest)) & np.isfinite(hg)
            rec["jump_exact"] = xs + a
            rec["jump_x"] = crossing(xg[sel], hg[sel], mid, falling=False)
            rec["jump_err"] = rec["jump_x"] - rec["jump_exact"]
            away = np.abs(xg - a - xs) > JUMP_CLEARANCE * (xs - x_crest)
        else:                               # no jump: the discharge uniform everywhere
            rec["jump_exact"] = rec["jump_x"] = rec["jump_err"] = math.nan
            away = np.ones(xg.shape, bool)
        rec["q_uniformity"] = float(np.nanmax(np.abs(hg[away] * ug[away] / p.q - 1.0)))
        name = p.tracer
        if name is not None and name in run.particles:
            xp = run.particles["x"][:, i]
            ok = np.isfinite(xp)
            ce = self.profiles(p, xp[ok], t, tracer=name)[2]
            cp = run.particles[name][ok, i]
            put(rec, "c_particles", norms(cp, ce))
            rec["c_min"] = float(np.nanmin(cp))
            rec["c_max"] = float(np.nanmax(cp))


"""The dam breaks as registered exact solutions: Ritter (dry bed) and Stoker (wet bed).

Parameters default to the scene's Riemann data (:func:`dambreak_parameters`): the dam is
the water-region end inside the domain where the initial depth jumps the most, the two
still depths and the tracer values are read either side of it.

Ritter record fields: h0, x0; l1_h, l2_h, linf_h, l1_u, l2_u, linf_u over the exact
wetted region; ``l1_c`` ... over grid points wet in both; front_particle, front_grid
(h > 1e-3), front_exact, front_err_particle, front_err_grid (m, and ``_dx``).

Stoker record fields: h_left, h_right, C_left, C_right, x0, reach_lo, reach_hi,
reach_margin; the six h/u norms over the disturbed reach; h_m_exact, u_m_exact, h_m,
h_m_rel_err, h_m_samples (median particle depth in the middle band: the exact middle
state between the fan tail and the shock less ``middle_band`` times its width at each
end); shock_x, shock_exact, shock_err, shock_err_dx; contact_x, contact_exact,
contact_err, contact_err_dx; l1_c, l2_c, linf_c (on the grid over the reach),
l1_c_domain_mean, l1_c_rel_domain (whole channel, the peers' measures); exact_applies_c
(False where Du > 0).

Either direction: where the deep side is on the right (``h_right > h_left``) the break runs
towards -x and is judged in the mirror (``pipeline.exact.mirror``); positions are recorded
in the scene's x, and the front, shock and contact errors stay signed along the flow
(positive: the simulated one is ahead). ``direction`` records +1 or -1.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .dambreak import ritter, ritter_front, stoker, stoker_contact, stoker_state, stoker_tracer
from .detect import at_rest_states
from .mirror import EitherDirection, runs_left, swapped
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["FRONT_THRESHOLD", "MIDDLE_BAND", "REACH_FRACTION", "dambreak_parameters",
           "put_tracer_norms", "Ritter", "Stoker"]

#: Depth (m) above which a grid point counts as wet when locating the front.
FRONT_THRESHOLD = 1e-3
#: Default fraction of the exact middle-state width (shock - fan tail) kept clear of each
#: end when measuring the middle depth.
MIDDLE_BAND = 0.06
#: Default reach margin as a fraction of the exact disturbed width (shock - head) at t.
REACH_FRACTION = 0.05

def _positive():
    return Field(default=None, gt=0, allow_inf_nan=False)


def dambreak_parameters(scene) -> dict:
    """Riemann data of a 1D dam-break scene read from its initial state.

    The dam is the water-region end point in the domain's interior where the initial
    state jumps the most (depth relative to the deepest, velocity relative to the fastest
    wave; at rest: the largest depth jump). Returns ``x0``, ``h_left``, ``h_right``,
    ``u_left``, ``u_right`` and per tracer ``C_left``/``C_right`` (dict name -> value),
    evaluated just either side of ``x0``.
    """
    from ..scenario import initial_tracer, initial_water

    a, b = (float(v) for v in scene.domain.x)
    eps = 1e-7 * max(b - a, 1.0)
    ends = sorted({float(e) for w in scene.water for e in w.x if a + eps < float(e) < b - eps})
    if not ends:
        across = ""
        if getattr(scene, "ndim", 1) == 2:
            ya, yb = (float(v) for v in scene.domain.y)
            if any(w.y is not None and (ya < float(w.y[0]) or float(w.y[1]) < yb)
                   for w in scene.water):
                across = ("; its water regions end along y: the channel runs along y, and the "
                          "dam-break judges take a channel along x (turn the scene, x <-> y)")
        raise ValueError(f"case {scene.name!r}: no dam (no water region ends inside the "
                         f"domain along x){across}")
    xs = np.array(ends)
    (hl, ul, _), (hr, ur, _) = initial_water(scene, xs - eps), initial_water(scene, xs + eps)
    hmax = max(float(np.max(hl)), float(np.max(hr)), 1e-300)
    wave = max(math.sqrt(float(scene.physics.g) * hmax), float(np.max(np.abs(ul))),
               float(np.max(np.abs(ur))))
    i = int(np.argmax(np.abs(hl - hr) / hmax + np.abs(ul - ur) / wave))
    x0 = float(xs[i])
    side = {k: (float(initial_tracer(scene, k, np.array([x0 - eps]))[0]),
                float(initial_tracer(scene, k, np.array([x0 + eps]))[0]))
            for k in scene.tracer_names}
    return {"x0": x0, "h_left": float(hl[i]), "h_right": float(hr[i]),
            "u_left": float(ul[i]), "u_right": float(ur[i]),
            "C_left": {k: v[0] for k, v in side.items()},
            "C_right": {k: v[1] for k, v in side.items()}}


class _DamBreak(EitherDirection, ExactSolution):
    """Shared parameter defaulting of the two dam breaks; their two directions come with
    ``mirror.EitherDirection`` (the subclasses give ``_profiles`` and ``_metrics`` for water
    deep on the left)."""

    def from_scene(self, scene):
        cache = {}

        def riemann():
            if "p" not in cache:
                try:
                    cache["p"] = dambreak_parameters(scene)
                except ValueError as exc:
                    raise ParameterError("x0", f"{exc}; give x0, h_left and h_right",
                                         self.name) from None
            return cache["p"]

        out = {k: (lambda k=k: riemann()[k]) for k in ("x0", "h_left", "h_right", "C_left",
                                                         "C_right")}
        out["g"] = lambda: float(scene.physics.g)
        return out


class DamBreakParams(Parameters):
    x0: Optional[float] = Field(default=None, allow_inf_nan=False)
    h_left: Optional[float] = _positive()
    C_left: Optional[dict[str, float]] = None
    g: Optional[float] = _positive()


class RitterParams(DamBreakParams):
    """One side dry: ``h_left > 0 = h_right`` (towards +x) or ``h_right > 0 = h_left``."""
    h_left: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    h_right: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    C_right: Optional[dict[str, float]] = None


def _front_table():
    return Table("Wet/dry front against the exact front x0 + 2 c0 t",
                 ("t", "dx", "front_exact", "front_particle", "front_err_particle",
                  "front_err_particle_dx", "front_grid", "front_err_grid",
                  "front_err_grid_dx", "c_exact_kept"))


def _dambreak_summary(extra):
    def line(r, f):
        s = (f"L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}, L1 C = {f(r.get('l1_c'))}"
             + ("" if r.get("exact_applies_c", True) else " (Du > 0: exact Du = 0 only a guide)"))
        return (s + extra(r, f) + f"; solute mass drift {f(r.get('mass_drift'))}; C in "
                f"[{f(r.get('c_min'), '.4g')}, {f(r.get('c_max'), '.4g')}]")
    return line


@register
class Ritter(_DamBreak):
    """Dry-bed dam break (Ritter): the water column ``h_left`` at ``x < x0``, dry beyond (or
    its mirror image, ``h_right`` at ``x > x0``, dry before)."""

    name = "ritter"
    title = "Ritter"
    Params = RitterParams
    positions = ("front_exact", "front_particle", "front_grid")
    report = ReportSpec(
        tables=(_front_table(),),
        notes={"front_*": "wet/dry front: largest particle x and largest grid x with h > "
                          "1e-3 m, against the exact x0 + 2 c0 t (m; _dx: in units of dx)"},
        overlays=(("front_exact", "k"), ("front_particle", "C1"), ("front_grid", "C0")),
        overlay_all=False, peers="sweep",
        summary=_dambreak_summary(lambda r, f: (
            f"; front error: particle {f(r.get('front_err_particle'))} m, grid (h > 1e-3) "
            f"{f(r.get('front_err_grid'))} m; C kept exactly: {f(r.get('c_exact_kept'))}")),
        caption="Dotted verticals: exact, particle and grid fronts.")

    def detect(self, scene):
        if getattr(scene, "ndim", 1) != 1 or not at_rest_states(scene):   # the plane: ritter_2d
            return False
        p = dambreak_parameters(scene)
        return (p["h_left"] > 0.0) != (p["h_right"] > 0.0)

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        hl, hr = float(p.h_left or 0.0), float(p.h_right or 0.0)
        if (hl > 0.0) == (hr > 0.0):
            raise ParameterError("h_right", "a Ritter dam break has water on one side of the "
                                 f"dam and a dry bed on the other, got h_left = {hl:g}, "
                                 f"h_right = {hr:g} (a wet bed both sides: exact = 'stoker')",
                                 self.name)
        return p

    def _profiles(self, p, x, t, tracer=None):
        h, u = ritter(x, t, h0=p.h_left, x0=p.x0, g=p.g)
        c = None if tracer is None else np.where(h > 0.0, p.C_left[tracer], np.nan)
        return h, u, c

    def _metrics(self, rec, run, i, t, p):
        from ..compare.norms import norms, put

        xg = run.grid["x"]
        hg = run.grid["h"][i]
        he, ue, _ = self.profiles(p, xg, t)
        wet = he > 0.0
        rec["h0"] = p.h_left
        rec["x0"] = p.x0
        put(rec, "h", norms(hg, he, wet))
        put(rec, "u", norms(run.grid["u"][i], ue, wet))
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
        xp = run.particles["x"][:, i]
        front_exact = ritter_front(t, h0=p.h_left, x0=p.x0, g=p.g)
        rec["front_exact"] = front_exact
        rec["front_particle"] = float(np.nanmax(xp)) if np.isfinite(xp).any() else math.nan
        wet_grid = np.nan_to_num(hg, nan=0.0) > FRONT_THRESHOLD
        rec["front_grid"] = float(xg[wet_grid].max()) if wet_grid.any() else math.nan
        rec["front_err_particle"] = rec["front_particle"] - front_exact
        rec["front_err_grid"] = rec["front_grid"] - front_exact
        dx = rec["dx"]
        rec["front_err_particle_dx"] = rec["front_err_particle"] / dx
        rec["front_err_grid_dx"] = rec["front_err_grid"] / dx

        def c_norms(name, cg):
            ce = self.profiles(p, xg, t, tracer=name)[2]
            return norms(cg[i], np.nan_to_num(ce, nan=0.0), wet & np.isfinite(cg[i]))

        put_tracer_norms(rec, run, c_norms)


def put_tracer_norms(rec, run, c_norms) -> None:
    """``l1_c_<n>`` ... = ``c_norms(name, grid field)`` per tracer with a grid field (None:
    skipped) and ``exact_applies_c_<n>`` (Du = 0); the first such tracer unsuffixed too."""
    from ..compare.norms import put

    first = True
    for name in run.tracer_names:
        cg = run.grid.get(name)
        n = None if cg is None else c_norms(name, cg)
        if n is None:
            continue
        put(rec, f"c_{name}", n)
        rec[f"exact_applies_c_{name}"] = rec[f"Du_{name}"] == 0.0
        if first:
            put(rec, "c", n)
            rec["exact_applies_c"] = rec[f"exact_applies_c_{name}"]
            first = False


class StokerParams(DamBreakParams):
    h_right: Optional[float] = _positive()
    C_right: Optional[dict[str, float]] = None
    reach_margin: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    middle_band: float = Field(default=MIDDLE_BAND, ge=0, lt=0.5)


def _stoker_zoom(p, t, record):
    q = swapped(p) if runs_left(p) else p
    st = stoker_state(q.h_left, q.h_right, q.g)
    margin = float((record or {}).get("reach_margin") or 0.0)
    lo, hi = st["head_speed"] * t - 3 * margin, st["shock_speed"] * t + 3 * margin
    return (p.x0 - hi, p.x0 - lo) if runs_left(p) else (p.x0 + lo, p.x0 + hi)


@register
class Stoker(_DamBreak):
    """Wet-bed dam break (Stoker), ``h_left > h_right > 0``, and its tracer contact (or its
    mirror image, ``h_right > h_left > 0``)."""

    name = "stoker"
    title = "Stoker"
    Params = StokerParams
    positions = ("shock_exact", "shock_x", "contact_exact", "contact_x")
    ranges = (("reach_lo", "reach_hi"),)
    report = ReportSpec(
        tables=(Table("Middle state, shock and contact",
                      ("t", "dx", "h_m_exact", "h_m", "h_m_rel_err", "shock_exact", "shock_x",
                       "shock_err", "shock_err_dx", "contact_exact", "contact_x", "contact_err",
                       "contact_err_dx", "exact_applies_c", "reach_lo", "reach_hi")),),
        notes={
            "h_m, h_m_rel_err": "middle-state depth: median particle depth over the exact "
                                "middle state (fan tail to shock) less middle_band (default "
                                f"{MIDDLE_BAND:g}) of its width at each end (m), and its "
                                "relative error",
            "shock_*": "first x past the fan tail where the grid depth falls below (h_m + h_R)/2 "
                       "(interpolated between grid points), error in m and in dx",
            "contact_*": "where the particles' C (sorted by x) first falls below (C_L + C_R)/2 "
                         "(interpolated between particles), error in m and in dx",
        },
        overlays=(("shock_exact", "k"), ("contact_exact", "0.5")),
        zoom=_stoker_zoom, peers="sweep",
        summary=_dambreak_summary(lambda r, f: (
            f"; middle depth {f(r.get('h_m'), '.4g')} m (exact {f(r.get('h_m_exact'), '.4g')}, "
            f"rel. error {f(r.get('h_m_rel_err'))}); shock error {f(r.get('shock_err'))} m "
            f"({f(r.get('shock_err_dx'))} dx); contact error {f(r.get('contact_err'))} m "
            f"({f(r.get('contact_err_dx'))} dx)")),
        caption="Dotted verticals: exact shock and contact.")

    def detect(self, scene):
        if getattr(scene, "ndim", 1) != 1 or not at_rest_states(scene):
            return False
        p = dambreak_parameters(scene)
        return p["h_left"] > 0.0 and p["h_right"] > 0.0 and p["h_left"] != p["h_right"]

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if p.h_left == p.h_right:
            raise ParameterError("h_right", f"a Stoker dam break needs two different depths "
                                 f"h_left, h_right > 0, got h_left = h_right = {p.h_left:g}",
                                 self.name)
        return p

    def _profiles(self, p, x, t, tracer=None):
        h, u = stoker(x, t, p.h_left, p.h_right, x0=p.x0, g=p.g)
        c = None
        if tracer is not None:
            c = stoker_tracer(x, t, p.C_left[tracer], p.C_right[tracer], x0=p.x0,
                              h_left=p.h_left, h_right=p.h_right, g=p.g)
        return h, u, c

    def _metrics(self, rec, run, i, t, p):
        from ..compare.norms import crossing, norms, put

        hl, hr, x0, g = p.h_left, p.h_right, p.x0, p.g
        st = stoker_state(hl, hr, g)
        xg = run.grid["x"]
        hg = run.grid["h"][i]
        he, ue, _ = self.profiles(p, xg, t)
        head = x0 + st["head_speed"] * t
        tail = x0 + st["tail_speed"] * t
        shock = x0 + st["shock_speed"] * t
        margin = p.reach_margin if p.reach_margin is not None else REACH_FRACTION * (shock - head)
        lo, hi = head - margin, shock + margin
        reach = (xg >= lo) & (xg <= hi)
        rec.update(h_left=hl, h_right=hr, x0=x0, reach_lo=lo, reach_hi=hi, reach_margin=margin)
        put(rec, "h", norms(hg, he, reach))
        put(rec, "u", norms(run.grid["u"][i], ue, reach))
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
        dx = rec["dx"]

        # middle state from the particles, clear of the fan tail and the shock
        band = p.middle_band * (shock - tail)
        xp = run.particles["x"][:, i]
        hp = run.particles["h"][:, i]
        sel = (xp >= tail + band) & (xp <= shock - band) & np.isfinite(hp)
        rec["h_m_exact"] = st["h_m"]
        rec["u_m_exact"] = st["u_m"]
        rec["h_m"] = float(np.median(hp[sel])) if sel.any() else math.nan
        rec["h_m_rel_err"] = (rec["h_m"] - st["h_m"]) / st["h_m"]
        rec["h_m_samples"] = int(sel.sum())

        # shock: first grid point past the fan tail below (h_m + h_R)/2 (interpolated)
        level = 0.5 * (st["h_m"] + hr)
        start = int(np.searchsorted(xg, tail, side="right"))
        hfill = np.nan_to_num(hg, nan=0.0)
        rec["shock_exact"] = shock
        rec["shock_x"] = crossing(xg, hfill, level, start=start) if start < xg.size else math.nan
        rec["shock_err"] = rec["shock_x"] - shock
        rec["shock_err_dx"] = rec["shock_err"] / dx

        # contact: the particles' C (sorted by x) first crossing (C_L + C_R)/2
        order = np.argsort(np.where(np.isfinite(xp), xp, np.inf))
        xs = xp[order]
        contact_exact = stoker_contact(t, hl, hr, x0=x0, g=g)
        rec["contact_exact"] = contact_exact
        first = True
        for name in run.tracer_names:
            cl, cr = p.C_left[name], p.C_right[name]
            cp = run.particles.get(name)
            cx = math.nan
            if cp is not None and cl != cr:
                cs = cp[order, i]
                ok = np.isfinite(xs) & np.isfinite(cs)
                cx = crossing(xs[ok], cs[ok], 0.5 * (cl + cr), falling=cl > cr)
            out = {"contact_x": cx, "contact_err": cx - contact_exact,
                   "contact_err_dx": (cx - contact_exact) / dx}
            cg = run.grid.get(name)
            n, extra = {}, {}
            if cg is not None:
                ce = self.profiles(p, xg, t, tracer=name)[2]
                n = norms(cg[i], ce, reach)
                cfill = np.nan_to_num(cg[i], nan=0.0)
                den = np.sum(np.abs(ce))
                extra = {"l1_c_domain_mean": float(np.mean(np.abs(cfill - ce))),
                         "l1_c_rel_domain": float(np.sum(np.abs(cfill - ce)) / den)
                         if den > 0 else math.nan}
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


"""Any 1D Riemann problem as a registered exact solution (``riemann``): two states of depth
and velocity either side of x0 on a flat, frictionless bed, dry sides and a dry middle
included (``riemann_swe``). Colliding streams (two shocks), parting streams (two
rarefactions, a dry middle when 2 (c_L + c_R) <= u_R - u_L), a bore running into still or
moving water, a dam break onto a stream; Ritter and Stoker are its cases at rest.

Parameters default to the scene: x0 is the water-region end inside the domain with the
largest jump (depth relative to the deepest, velocity relative to the fastest wave), the
states just either side of it. Record fields: h_left, u_left, h_right, u_right, x0,
left_wave, right_wave (shock / rarefaction / dry front), reach_lo, reach_hi (the slowest
and fastest wave's positions, widened by ``reach_margin``, default 5 % of their distance);
the six h/u norms over the reach, l1_h_domain_mean; h_star_exact, u_star_exact, h_star,
h_star_rel_err, u_star (median particle values over the star state less ``middle_band``
of its width at each end; NaN with a dry middle); contact_exact, contact_x (the particles'
C crossing (C_L + C_R) / 2), contact_err, contact_err_dx; t_valid and exact_valid (no
signal from the domain's ends can have reached the reach: ``riemann_valid_until``; the
norms are NaN after it).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .detect import moving_states
from .judge_dambreak import dambreak_parameters
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register
from .registry import shared_getters
from .riemann_swe import riemann_profiles, riemann_star, riemann_tracer

__all__ = ["Riemann", "riemann_parameters"]

REACH_FRACTION = 0.05
MIDDLE_BAND = 0.06


def riemann_parameters(scene, name: str = "riemann") -> dict:
    """x0 and the two states of a 1D scene (``judge_dambreak.dambreak_parameters``: the
    largest jump of depth or velocity)."""
    try:
        return dambreak_parameters(scene)
    except ValueError as exc:
        raise ParameterError("x0", f"{exc}; give x0, h_left, u_left, h_right, u_right",
                             name) from None


def _num():
    return Field(default=None, allow_inf_nan=False)


class RiemannParams(Parameters):
    x0: Optional[float] = _num()
    h_left: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    u_left: Optional[float] = _num()
    h_right: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    u_right: Optional[float] = _num()
    C_left: Optional[dict[str, float]] = None
    C_right: Optional[dict[str, float]] = None
    g: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    reach_margin: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    middle_band: float = Field(default=MIDDLE_BAND, ge=0, lt=0.5)
    #: the domain's ends (the scene's); signals from them bound how long the exact holds
    x_min: Optional[float] = _num()
    x_max: Optional[float] = _num()
    t_valid: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)


def _end_signal(h, u, g, end) -> float:
    """The fastest signal (m/s, inward) an end can send into water (h, u) touching it: the
    wave a wall reflects (the Riemann problem of the state and its mirror image: a shock
    where the water runs into the end, a fan where it leaves), or a characteristic |u| + c,
    whichever is faster (an open section sends no faster than either)."""
    if h <= 0.0:
        return 0.0
    mirror = riemann_star(h, -u, h, u, g) if end == "left" else riemann_star(h, u, h, -u, g)
    wall = mirror.fastest if end == "left" else -mirror.slowest
    return max(wall, abs(u) + math.sqrt(g * h))


def riemann_valid_until(p, sol) -> float:
    """The last time no signal from the domain's ends can have reached the judged reach: an
    end whose water is at rest sends nothing until the outer wave arrives; one whose water
    moves, from t = 0, at :func:`_end_signal`."""
    if p.t_valid is not None:
        return p.t_valid
    if p.x_min is None or p.x_max is None:
        return math.inf
    lo, hi = sol.slowest, sol.fastest
    grow = REACH_FRACTION * (hi - lo)
    out = []
    for d, h, u, edge, end in ((p.x0 - p.x_min, p.h_left, p.u_left, -lo, "left"),
                               (p.x_max - p.x0, p.h_right, p.u_right, hi, "right")):
        if u == 0.0 or h == 0.0:
            out.append(d / edge if edge > 0.0 else math.inf)
        else:
            out.append(d / (_end_signal(h, u, p.g, end) + edge + grow))
    return float(min(out))


@register
class Riemann(ExactSolution):
    """The exact 1D shallow-water Riemann problem, any two states (module docstring)."""

    name = "riemann"
    title = "Riemann problem (any two states)"
    Params = RiemannParams
    report = ReportSpec(
        tables=(Table("Waves and star state", (
            "t", "dx", "left_wave", "right_wave", "h_star_exact", "h_star", "h_star_rel_err",
            "u_star_exact", "u_star", "contact_exact", "contact_x", "contact_err_dx",
            "reach_lo", "reach_hi")),),
        summary=lambda r, f: (
            f"{r.get('left_wave')} | {r.get('right_wave')}: L1 h = {f(r.get('l1_h'))}, L1 u = "
            f"{f(r.get('l1_u'))} over the reach; star depth {f(r.get('h_star'), '.4g')} m "
            f"(exact {f(r.get('h_star_exact'), '.4g')}, rel. error "
            f"{f(r.get('h_star_rel_err'))})"),
        peers="sweep")

    def from_scene(self, scene):
        out = shared_getters(lambda: riemann_parameters(scene, self.name),
                             ("x0", "h_left", "u_left", "h_right", "u_right", "C_left", "C_right"))
        out["g"] = lambda: float(scene.physics.g)
        out["x_min"] = lambda: float(scene.domain.x[0])
        out["x_max"] = lambda: float(scene.domain.x[1])
        return out

    def detect(self, scene):
        """Two states of a line, some water moving (at rest: ritter or stoker)."""
        if getattr(scene, "ndim", 1) not in self.dims or not moving_states(scene):
            return False
        p = riemann_parameters(scene, self.name)
        return (p["h_left"], p["u_left"]) != (p["h_right"], p["u_right"])

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if not (p.h_left > 0.0 or p.h_right > 0.0):
            raise ParameterError("h_left", "both sides dry", self.name)
        return p

    def solution(self, p):
        return riemann_star(p.h_left, p.u_left, p.h_right, p.u_right, p.g)

    def profiles(self, p, x, t, tracer=None):
        sol = self.solution(p)
        h, u = riemann_profiles(x, t, sol, p.x0)
        c = None
        if tracer is not None:
            c = riemann_tracer(x, t, sol, (p.C_left or {}).get(tracer, math.nan),
                               (p.C_right or {}).get(tracer, math.nan), p.x0)
        return h, u, c

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import crossing, norms, put

        sol = self.solution(p)
        lo_w, hi_w = p.x0 + sol.slowest * t, p.x0 + sol.fastest * t
        margin = p.reach_margin if p.reach_margin is not None else \
            REACH_FRACTION * (hi_w - lo_w)
        lo, hi = lo_w - margin, hi_w + margin
        xg = run.grid["x"]
        hg, ug = run.grid["h"][i], run.grid["u"][i]
        he, ue, _ = self.profiles(p, xg, t)
        reach = (xg >= lo) & (xg <= hi)
        rec.update(h_left=p.h_left, u_left=p.u_left, h_right=p.h_right, u_right=p.u_right,
                   x0=p.x0, left_wave=sol.left, right_wave=sol.right, reach_lo=lo,
                   reach_hi=hi, reach_margin=margin)
        t_valid = riemann_valid_until(p, sol)
        valid = t <= t_valid * (1 + 1e-12)
        rec.update(t_valid=t_valid, exact_valid=valid)
        nh, nu = norms(hg, he, reach), norms(ug, ue, reach)
        if not valid:                       # a signal from an end may be in the reach
            nh, nu = dict.fromkeys(nh, math.nan), dict.fromkeys(nu, math.nan)
        put(rec, "h", nh)
        put(rec, "u", nu)
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he)))
        dx = rec["dx"]
        xp = run.particles["x"][:, i]
        rec["h_star_exact"] = sol.h_star if sol.h_star is not None else math.nan
        rec["u_star_exact"] = sol.u_star if sol.u_star is not None else math.nan
        rec["h_star"] = rec["u_star"] = rec["h_star_rel_err"] = math.nan
        rec["contact_exact"] = rec["contact_x"] = rec["contact_err"] = math.nan
        rec["contact_err_dx"] = math.nan
        if sol.h_star is None:
            return
        a, b = p.x0 + sol.left_speeds[1] * t, p.x0 + sol.right_speeds[0] * t
        band = p.middle_band * (b - a)
        sel = (xp >= a + band) & (xp <= b - band) & np.isfinite(xp)
        if sel.any():
            rec["h_star"] = float(np.median(run.particles["h"][sel, i]))
            rec["u_star"] = float(np.median(run.particles["u"][sel, i]))
            rec["h_star_rel_err"] = (rec["h_star"] - sol.h_star) / sol.h_star
        names = [n for n in run.tracer_names if n in run.particles]
        if names:
            n = names[0]
            cl, cr = (p.C_left or {}).get(n, math.nan), (p.C_right or {}).get(n, math.nan)
            xc = p.x0 + sol.u_star * t
            rec["contact_exact"] = xc
            if np.isfinite(cl) and np.isfinite(cr) and cl != cr:
                ok = np.isfinite(xp) & np.isfinite(run.particles[n][:, i])
                order = np.argsort(xp[ok])
                rec["contact_x"] = crossing(xp[ok][order], run.particles[n][ok, i][order],
                                            0.5 * (cl + cr), falling=cl > cr)
                rec["contact_err"] = rec["contact_x"] - xc
                rec["contact_err_dx"] = rec["contact_err"] / dx

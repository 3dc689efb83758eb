"""Steady gradually varied flow in a channel (``steady_flow``, a line or a channel in the
plane): the steady state of a
constant unit discharge q over the scene's own bed b(x) with its Manning roughness n(x) --
the backwater curve of hydraulic engineering, and the exact steady solution of the
shallow-water equations with friction (MacDonald et al. 1997; SWASHES 3.1.4).

In the steady state q = h u is constant and the total head H = b + h + q^2 / (2 g h^2)
falls by the friction slope only:

    dH/dx = -S_f = -n^2 q |q| / h^(10/3),      h from  H - b(x) = h + q^2 / (2 g h^2)

on the flow's branch: subcritical (h above the critical depth h_c = (q^2 / g)^(1/3)),
integrated upstream from the outlet's imposed depth ``h_out``; supercritical (below h_c),
integrated downstream from the inlet's imposed depth ``h_in``. The integration (DOP853,
rtol 1e-11, steps no longer than the channel / 2000, the bed and n sampled at 20,001 points
and interpolated linearly) needs no derivative of the bed. Where the specific energy H - b falls to its
least value 1.5 h_c the flow turns critical: no gradually varied flow on that branch
reaches the other end (transcritical flow: ``bump`` judges it without friction), and
resolving the parameters is an error naming the place. With n = 0 the head is constant:
Bernoulli's subcritical and supercritical flows over any bed.

Parameters from the scene: q from the inflow's ``discharge`` (or its velocity times its
depth), the branch from what the sections impose (an outflow depth: subcritical; an inflow
depth: supercritical), the direction from where the inflow is (``direction`` -1: towards -x,
judged in the mirror image x -> x_min + x_max - x; ``q`` is the discharge's size). Record
fields: h_c,
froude_min, froude_max (of the exact state), l1_h, l2_h, linf_h, l1_u, l2_u, linf_u on the
grid over the reach (``margin`` clear of each end, default 0), l1_h_domain_mean,
q_uniformity (max |h u / q - 1| at the particles in the reach). In the plane (a channel
whose state, bed and roughness vary along x only, open sections across it at both ends,
no walls inside) every row of the grid is judged against the line's solution, and
linf_v is the largest cross-channel velocity on the grid.
"""
from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from .detect import facts, spans_channel
from .judge_plane import _num, _pos, constant
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["SteadyFlow", "steady_solution", "depth_from_energy"]


def depth_from_energy(e, q, g, branch):
    """h with h + q^2 / (2 g h^2) = e on ``branch`` ("subcritical": h >= h_c, else h <= h_c)
    by Newton's method from the side where it converges monotonically; NaN where e is
    below the least specific energy 1.5 h_c."""
    e = np.asarray(e, float)
    hc = (q * q / g) ** (1.0 / 3.0)
    k = q * q / (2.0 * g)
    if k == 0.0:
        return e.copy() if branch == "subcritical" else np.zeros_like(e)
    h = e.copy() if branch == "subcritical" else np.sqrt(k / np.maximum(e, 1e-300))
    for _ in range(100):
        f = h + k / (h * h) - e
        step = f / (1.0 - 2.0 * k / h ** 3)
        h_new = h - step
        h_new = np.maximum(h_new, hc) if branch == "subcritical" else np.minimum(h_new, hc)
        if np.all(np.abs(h_new - h) <= 1e-15 * np.maximum(h, 1e-300)):
            h = h_new
            break
        h = h_new
    return np.where(e >= 1.5 * hc * (1.0 - 1e-12), h, np.nan)


#: samples of the bed and the roughness along the channel for the integration
SAMPLES = 20001


def _energy_root(e, k, hc, sub):
    """Scalar :func:`depth_from_energy` (k = q^2 / (2 g)); NaN below 1.5 h_c."""
    if e < 1.5 * hc * (1.0 - 1e-12):
        return math.nan
    if k == 0.0:
        return e if sub else 0.0
    h = e if sub else math.sqrt(k / e)
    for _ in range(100):
        step = (h + k / (h * h) - e) / (1.0 - 2.0 * k / (h * h * h))
        h_new = max(h - step, hc) if sub else min(h - step, hc)
        if abs(h_new - h) <= 1e-15 * h:
            return h_new
        h = h_new
    return h


def steady_solution(bed, manning, q, g, branch, h_end, x_lo, x_hi):
    """The steady depth as a function of x (module docstring): ``bed(x)``, ``manning(x)`` vectorised
    callables (sampled at SAMPLES points along the channel and interpolated linearly:
    a tabulated bed exactly, a formula to O((L / SAMPLES)^2 b'')), ``h_end`` the depth at the
    outlet x_hi (subcritical) or the inlet x_lo (supercritical). ValueError where the flow
    turns critical between the ends."""
    from scipy.integrate import solve_ivp

    xs = np.linspace(x_lo, x_hi, SAMPLES)
    bs = np.asarray(bed(xs), float) * np.ones_like(xs)
    ns = np.asarray(manning(xs), float) * np.ones_like(xs)
    step = (x_hi - x_lo) / (SAMPLES - 1)
    sub = branch == "subcritical"
    hc = (q * q / g) ** (1.0 / 3.0)
    k = q * q / (2.0 * g)
    fq = q * abs(q)
    start, stop = (x_hi, x_lo) if sub else (x_lo, x_hi)
    H0 = float(np.interp(start, xs, bs)) + h_end + k / (h_end * h_end)

    def rhs(xx, H):
        t = min(max((xx - x_lo) / step, 0.0), SAMPLES - 1.000001)
        j = int(t)
        w = t - j
        b = bs[j] + w * (bs[j + 1] - bs[j])
        n = ns[j] + w * (ns[j + 1] - ns[j])
        h = _energy_root(H[0] - b, k, hc, sub)
        if h != h:
            raise _Critical(xx)
        return [-n * n * fq / h ** (10.0 / 3.0)]

    try:
        sol = solve_ivp(rhs, (start, stop), [H0], method="DOP853", rtol=1e-11, atol=1e-13,
                        dense_output=True, max_step=abs(x_hi - x_lo) / 2000.0)
    except _Critical as c:
        raise ValueError(f"the {branch} flow turns critical near x = {c.x:.6g} m (its "
                         "specific energy falls to 1.5 h_c): no gradually varied flow "
                         f"reaches x = {stop:g} m on that branch") from None
    if not sol.success:
        raise ValueError(f"steady_flow: the integration failed ({sol.message})")

    def depth(x):
        x = np.asarray(x, float)
        H = sol.sol(np.clip(x, x_lo, x_hi))[0]
        h = depth_from_energy(H - np.interp(x, xs, bs), q, g, branch)
        if not np.all(np.isfinite(h)):
            raise ValueError(f"the {branch} flow turns critical between x = {x_lo:g} and "
                             f"{x_hi:g} m")
        return h

    return depth


class _Critical(Exception):
    def __init__(self, x):
        self.x = float(x)


class SteadyFlowParams(Parameters):
    q: Optional[float] = _pos()
    branch: Optional[Literal["subcritical", "supercritical"]] = None
    h_out: Optional[float] = _pos()
    h_in: Optional[float] = _pos()
    margin: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    x_min: Optional[float] = _num()
    x_max: Optional[float] = _num()
    #: +1: the flow runs towards +x (the inflow at x_min), -1: towards -x
    direction: Optional[Literal[1, -1]] = None
    g: Optional[float] = _pos()


@register
class SteadyFlow(ExactSolution):
    """The steady gradually varied flow of a discharge over the scene's bed and roughness."""

    name = "steady_flow"
    title = "steady gradually varied flow (backwater curve)"
    dims = (1, 2)
    Params = SteadyFlowParams
    report = ReportSpec(
        tables=(Table("Against the steady gradually varied flow",
                      ("t", "dx", "branch", "h_c", "froude_min", "froude_max", "l1_h",
                       "linf_h", "l1_u", "l1_h_domain_mean", "q_uniformity")),),
        summary=lambda r, f: (f"{r.get('branch')}: L1 h = {f(r.get('l1_h'))}, L1 u = "
                              f"{f(r.get('l1_u'))}, max |dh| {f(r.get('linf_h'))} m; q "
                              f"uniform to {f(r.get('q_uniformity'))}"))

    def from_scene(self, scene):
        def direction():
            return -1 if scene.domain.right == "inflow" and scene.domain.left != "inflow" else 1

        def side(end):          # "in" or "out": the boundary table of the inflow or outflow
            name = ("left" if end == "in" else "right") if direction() > 0 else \
                ("right" if end == "in" else "left")
            return getattr(scene.boundary, name, None)

        def q():
            bnd = side("in")
            if bnd is None or "inflow" not in (scene.domain.left, scene.domain.right):
                raise ParameterError("q", "no inflow section; give q", self.name)
            v = constant(bnd.discharge)
            if v is None and constant(bnd.velocity) is not None and constant(bnd.depth):
                v = constant(bnd.velocity) * constant(bnd.depth)
            if v is None:
                raise ParameterError("q", "the inflow's discharge is not one constant number; "
                                     "give q", self.name)
            if direction() * v <= 0.0:
                raise ParameterError("q", f"the inflow's discharge {v:g} m2/s (along +x) does "
                                     "not enter the channel", self.name)
            return abs(v)

        def branch():
            if side("in") is not None and constant(side("in").depth) is not None:
                return "supercritical"
            if side("out") is not None and constant(side("out").depth) is not None:
                return "subcritical"
            raise ParameterError("branch", "neither an inflow depth (supercritical) nor an "
                                 "outflow depth (subcritical) is imposed; give branch, h_in "
                                 "or h_out", self.name)

        def depth(end):
            return lambda: constant(getattr(side(end), "depth", None)) if side(end) else None

        return {"q": q, "branch": branch, "h_out": depth("out"), "h_in": depth("in"),
                "direction": direction,
                "x_min": lambda: float(scene.domain.x[0]),
                "x_max": lambda: float(scene.domain.x[1]),
                "g": lambda: float(scene.physics.g)}

    def detect(self, scene):
        """A channel between an inflow and an outflow (in the plane: its state varying along
        x only, no walls inside). Tried after ``bump`` and ``normal_flow`` (registry.MODULES):
        on a line a frictionless channel over relief is the bump's, transcritical included;
        here any flow that stays on one branch, with friction or without (a 2D bump)."""
        f = facts(scene)
        return (not f.releases and not f.walls_inside and spans_channel(scene)
                and {scene.domain.left, scene.domain.right} == {"inflow", "outflow"})

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if getattr(scene, "ndim", 1) == 2:
            self._across_uniform(scene)
        end = p.h_out if p.branch == "subcritical" else p.h_in
        if end is None:
            raise ParameterError("h_out" if p.branch == "subcritical" else "h_in",
                                 f"the {p.branch} branch needs its end depth", self.name)
        hc = (p.q * p.q / p.g) ** (1.0 / 3.0)
        if (end > hc) != (p.branch == "subcritical"):
            raise ParameterError("branch", f"the end depth {end:g} m is on the other side of "
                                 f"the critical depth {hc:.4g} m", self.name)
        try:
            self._profile(p, np.array([p.x_min, p.x_max]))
        except ValueError as exc:
            raise ParameterError("branch", str(exc), self.name) from None
        return p

    def _across_uniform(self, scene):
        """In the plane: the bed and the roughness must not vary across the channel."""
        from ..scenario import bed_elevation, manning_n

        x = np.linspace(*(float(v) for v in scene.domain.x), 129)
        ys = np.linspace(*(float(v) for v in scene.domain.y), 5)
        for fn, what in ((bed_elevation, "bed"), (manning_n, "roughness")):
            rows = [np.asarray(fn(scene, x, np.full_like(x, y)), float) * np.ones_like(x)
                    for y in ys]
            if np.ptp(np.array(rows), axis=0).max() > 1e-9 * max(1.0, np.abs(rows).max()):
                raise ParameterError("branch", f"the {what} varies across the channel (y): the "
                                     "steady flow judged is the line's", self.name)

    def _profile(self, p, x):
        """The exact depth at x (the integration made once per scene and parameters)."""
        from ..scenario import bed_elevation, manning_n

        scene = p.scene
        end = p.h_out if p.branch == "subcritical" else p.h_in
        key = (id(scene), p.q, p.branch, end, p.x_min, p.x_max, p.g, p.direction)
        cache = getattr(self, "_solutions", None)
        mirror = (lambda xx: p.x_min + p.x_max - xx) if p.direction == -1 else (lambda xx: xx)
        if cache is None or cache[0] != key:
            y_mid = None if getattr(scene, "ndim", 1) == 1 else 0.5 * sum(map(float, scene.domain.y))

            def field(fn):         # along the flow: a flow towards -x in its mirror image
                def at(xx):
                    yy = None if y_mid is None else np.full_like(xx, y_mid)
                    return np.asarray(fn(scene, mirror(xx), yy), float) * np.ones_like(xx)
                return at

            self._solutions = cache = (key, steady_solution(
                field(bed_elevation), field(manning_n), p.q, p.g, p.branch, end, p.x_min,
                p.x_max))
        return cache[1](mirror(np.asarray(x, float)))

    def profiles(self, p, x, t, tracer=None):
        h = self._profile(p, np.asarray(x, float))
        return h, (p.direction or 1) * p.q / h, None

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import norms, put

        xg = np.asarray(run.grid["x"], float)
        he = self._profile(p, xg)
        ue = (p.direction or 1) * p.q / he
        reach = (xg >= p.x_min + p.margin) & (xg <= p.x_max - p.margin)
        fr = np.abs(ue) / np.sqrt(p.g * he)
        rec.update(branch=p.branch, h_c=(p.q * p.q / p.g) ** (1.0 / 3.0),
                   froude_min=float(fr[reach].min()), froude_max=float(fr[reach].max()))
        hg_all = np.asarray(run.grid["h"][i], float)
        if hg_all.ndim == 2:        # the plane: every row of the grid against the line's
            he, ue, reach = (np.broadcast_to(a, hg_all.shape) for a in (he, ue, reach))
            vg = np.asarray(run.grid["v"][i], float)
            rec["linf_v"] = float(np.nanmax(np.abs(vg[reach]))) if np.isfinite(vg).any() \
                else math.nan
        put(rec, "h", norms(hg_all, he, reach))
        put(rec, "u", norms(run.grid["u"][i], ue, reach))
        hg = np.nan_to_num(hg_all)
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(hg - he)[reach]))
        xp = run.particles["x"][:, i]
        ok = np.isfinite(xp) & (xp >= p.x_min + p.margin) & (xp <= p.x_max - p.margin)
        hp, up = run.particles["h"][ok, i], run.particles["u"][ok, i]
        rec["q_uniformity"] = float(np.max(np.abs(hp * up * (p.direction or 1) / p.q - 1.0))) \
            if ok.any() else math.nan

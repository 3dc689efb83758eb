"""The oblique hydraulic jump (``oblique_jump``, the plane): a uniform supercritical stream
(depth h1, speed u1, Froude number F1 = u1 / sqrt(g h1) > 1) meets a straight wall turned
into it by the angle theta at a vertex. In the steady state a straight oblique jump leaves
the vertex at the angle beta to the stream; behind it the water is h2 deep and runs along
the wall (Ippen 1951; Hager, Schwalt, Jimenez and Chaudhry 1994; the test of Alcrudo and
Garcia-Navarro 1993: F1 = 2.74, theta = 8.95 deg gives beta = 30 deg, h2 / h1 = 1.5).

Across the jump the velocity along it is kept and the normal part obeys the hydraulic jump
(mass and momentum, Rankine-Hugoniot) with the normal Froude number F1n = F1 sin beta:

    h2 / h1 = (sqrt(1 + 8 F1^2 sin^2 beta) - 1) / 2
    tan theta = tan beta (sqrt(1 + 8 F1^2 sin^2 beta) - 3) / (2 tan^2 beta + sqrt(...) - 1)
    u2 = u1 cos beta / cos(beta - theta)                 (the tangential velocity kept)

beta is the weak root, between the Mach angle asin(1 / F1) and the angle of the largest
deflection; a theta above that largest deflection has no attached jump (an error).

Parameters default to the scene's data: the upstream state from the supercritical inflow
(its depth and velocity, numbers) or else the uniform initial water; the wall from the one
inclined wall segment of the scene's ``[[case.walls]]`` (its upstream end the vertex, its
angle theta, its downstream end x_end; the water on the side it turns into). The stream
runs along +x or -x (``direction``), the wall below it (``side`` +1: the jump rises to +y)
or above it (-1). The judged window runs from the vertex to where the exact solution stops
holding: the wall's end, the jump's reflection from the opposite side of the box, or
``margin`` (default 3 dx) before the domain's downstream end.

Record fields: F1, theta_deg, beta_deg, h2, u2, F2, t_through (the time region 2's water
takes to cross the window: a run is steady after a few of these), l1_h (sum |h - h_e| /
sum h_e over the window's water on the grid), l1_u (the mean |v - v_e| over it, over u1),
h2_err (the mean grid depth of region 2 farther than ``core`` (default 3 dx) from the jump,
relative to h2), beta_err_deg (the angle of the line fitted to the jump's mid-depth
crossings, less beta), jump_offset_dx (their mean distance from the exact jump line along
the normal, in dx: > 0 downstream).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field
from scipy.optimize import brentq, minimize_scalar

from .detect import facts
from .judge_plane import _num, _pos, constant, plane_y
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register
from .registry import sample_uniform, shared_getters

__all__ = ["ObliqueJump", "oblique_jump", "oblique_jump_angle", "max_deflection",
           "oblique_parameters"]


def _deflection(beta: float, F1: float) -> float:
    """tan theta of the jump at angle beta (module docstring)."""
    s = math.sqrt(1.0 + 8.0 * (F1 * math.sin(beta)) ** 2)
    return math.tan(beta) * (s - 3.0) / (2.0 * math.tan(beta) ** 2 + s - 1.0)


def max_deflection(F1: float) -> tuple[float, float]:
    """(theta_max, beta at theta_max) in radians: the largest wall angle with an attached
    jump at Froude number F1."""
    mach = math.asin(1.0 / F1)
    r = minimize_scalar(lambda b: -_deflection(b, F1), bounds=(mach, 0.5 * math.pi - 1e-9),
                        method="bounded", options={"xatol": 1e-12})
    return math.atan(-r.fun), float(r.x)


def oblique_jump_angle(F1: float, theta: float) -> float:
    """beta (radians) of the weak oblique jump turning a stream at Froude number F1 by theta
    (radians, 0 < theta < theta_max)."""
    if not F1 > 1.0:
        raise ValueError(f"oblique jump: the stream must be supercritical (F1 = {F1:g})")
    th_max, b_max = max_deflection(F1)
    if not 0.0 < theta < th_max:
        raise ValueError(f"oblique jump: theta = {math.degrees(theta):.4g} deg is not in (0, "
                         f"{math.degrees(th_max):.4g}) deg, the largest deflection at F1 = "
                         f"{F1:.4g} (no attached jump)")
    mach = math.asin(1.0 / F1)
    t = math.tan(theta)
    return brentq(lambda b: _deflection(b, F1) - t, mach, b_max, xtol=1e-14, rtol=1e-14)


def oblique_jump(xi, eta, h1, u1, theta, g=9.81):
    """``(h, u_xi, u_eta)`` at (xi, eta) in the wall's frame: the vertex at the origin, the
    stream along +xi, the wall eta = xi tan theta below the water (NaN inside the wall and on
    its line)."""
    xi, eta = np.broadcast_arrays(np.asarray(xi, float), np.asarray(eta, float))
    F1 = u1 / math.sqrt(g * h1)
    beta = oblique_jump_angle(F1, theta)
    s = math.sqrt(1.0 + 8.0 * (F1 * math.sin(beta)) ** 2)
    h2 = h1 * 0.5 * (s - 1.0)
    u2 = u1 * math.cos(beta) / math.cos(beta - theta)
    behind = (xi > 0.0) & (eta < xi * math.tan(beta))
    # the wall's line itself is wall (a grid point on it is neither water nor solid for sure)
    on = 1e-9 * np.maximum(1.0, np.abs(xi))
    solid = (xi >= 0.0) & (eta <= xi * math.tan(theta) + on)
    h = np.where(behind, h2, h1)
    ux = np.where(behind, u2 * math.cos(theta), u1)
    uy = np.where(behind, u2 * math.sin(theta), 0.0)
    nan = np.where(solid, np.nan, 1.0)
    return h * nan, ux * nan, uy * nan


def _signed_area(v) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _wall_segments(scene):
    """(a, b, n) of every wall segment: its ends and the unit normal pointing into the water."""
    out = []
    for w in getattr(scene, "walls", ()) or ():
        v = w.vertices
        segs = w.segments()
        if w.closed:
            ccw = _signed_area(v) > 0.0
            # water outside a counter-clockwise polygon lies to the right of each segment
            water_right = ccw if w.fluid_side == "outside" else not ccw
        else:
            water_right = w.dry == "left"
        for xa, ya, xb, yb in segs:
            d = np.array([xb - xa, yb - ya])
            d /= np.hypot(*d)
            n = np.array([d[1], -d[0]]) if water_right else np.array([-d[1], d[0]])
            out.append((np.array([xa, ya]), np.array([xb, yb]), n))
    return out


def _inflow_state(scene, direction: int, name: str) -> tuple[float, float]:
    """(h1, u1 along the stream) from the supercritical inflow, else the uniform water."""
    side = scene.domain.left if direction > 0 else scene.domain.right
    bc = getattr(scene.boundary, "left" if direction > 0 else "right", None) \
        if getattr(scene, "boundary", None) is not None else None
    if side == "inflow" and bc is not None:
        d, u = constant(bc.depth), constant(bc.velocity)
        if d is not None and u is not None:
            if direction * u <= 0.0:
                raise ParameterError("u1", f"the inflow's velocity {u:g} m/s (along +x) does "
                                     "not enter the domain", name)
            return d, direction * u
    from ..scenario import initial_water

    a, b = (float(v) for v in scene.domain.x)
    ya, yb = plane_y(scene, "h1", name)
    X, Y = np.meshgrid(np.linspace(a, b, 41), np.linspace(ya, yb, 9))
    h, vel, wet = initial_water(scene, X.ravel(), Y.ravel())
    wet = np.asarray(wet, bool) & (np.asarray(h) > 0.0)
    h1 = sample_uniform(np.asarray(h)[wet], "h1", name, "initial depth")
    u1 = sample_uniform(np.asarray(vel)[wet, 0], "u1", name, "initial velocity")
    sample_uniform(np.asarray(vel)[wet, 1], "u1", name, "initial y velocity")
    if direction * u1 <= 0.0:
        raise ParameterError("u1", f"the water's velocity {u1:g} m/s (along +x) does not run "
                             "towards the inclined wall; give u1 and direction", name)
    return h1, direction * u1


def oblique_parameters(scene, name: str = "oblique_jump") -> dict:
    """direction, side, vertex (x_v, y_v), theta_deg, x_end, h1, u1 of a 2D scene."""
    if getattr(scene, "ndim", 1) != 2:
        raise ParameterError("theta_deg", "a plane scene is needed (domain.y)", name)
    a, b = (float(v) for v in scene.domain.x)
    tol = 1e-9 * max(1.0, b - a)
    if scene.domain.left == "inflow":
        direction = 1
    elif scene.domain.right == "inflow":
        direction = -1
    else:
        direction = 1
    ramps = [(p, q, n) for p, q, n in _wall_segments(scene)
             if abs(q[0] - p[0]) > tol and abs(q[1] - p[1]) > tol]
    if len(ramps) != 1:
        raise ParameterError("theta_deg", f"the scene has {len(ramps)} inclined wall segments, "
                             "not one; give x_v, y_v, theta_deg, x_end, side and direction", name)
    p, q, n = ramps[0]
    if direction * n[0] >= 0.0:
        raise ParameterError("theta_deg", "the inclined wall turns away from the stream (an "
                             "expansion, not a jump)", name)
    up, down = (p, q) if direction * (q[0] - p[0]) > 0 else (q, p)
    theta = math.degrees(math.atan(abs((down[1] - up[1]) / (down[0] - up[0]))))
    h1, u1 = _inflow_state(scene, direction, name)
    return {"direction": direction, "side": 1 if n[1] > 0 else -1, "x_v": float(up[0]),
            "y_v": float(up[1]), "theta_deg": theta, "x_end": float(down[0]), "h1": h1,
            "u1": u1}


class ObliqueParams(Parameters):
    h1: Optional[float] = _pos()
    u1: Optional[float] = _pos()
    theta_deg: Optional[float] = Field(default=None, gt=0, lt=90, allow_inf_nan=False)
    x_v: Optional[float] = _num()
    y_v: Optional[float] = _num()
    x_end: Optional[float] = _num()
    direction: Optional[int] = Field(default=None)
    side: Optional[int] = Field(default=None)
    margin: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    core: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    y_line: Optional[float] = _num()
    g: Optional[float] = _pos()


@register
class ObliqueJump(ExactSolution):
    """The steady oblique hydraulic jump at a wall turned into a supercritical stream."""

    name = "oblique_jump"
    title = "Oblique hydraulic jump"
    dims = (2,)
    Params = ObliqueParams
    report = ReportSpec(
        tables=(Table("Against the exact oblique jump",
                      ("t", "dx", "F1", "theta_deg", "beta_deg", "h2", "t_through", "l1_h",
                       "l1_u", "h2_err", "beta_err_deg", "jump_offset_dx")),),
        summary=lambda r, f: (f"L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}, h2 "
                              f"error {f(r.get('h2_err'))}, jump angle error "
                              f"{f(r.get('beta_err_deg'))} deg"))

    def from_scene(self, scene):
        def read():
            c = oblique_parameters(scene, self.name)
            # the figures' line: halfway up the wall's end, across region 2 and the jump
            rise = abs(c["x_end"] - c["x_v"]) * math.tan(math.radians(c["theta_deg"]))
            return c | {"y_line": c["y_v"] + c["side"] * 0.5 * rise}

        out = shared_getters(read, ("h1", "u1", "theta_deg", "x_v", "y_v", "x_end",
                                    "direction", "side", "y_line"))
        out["g"] = lambda: float(scene.physics.g)
        out["margin"] = lambda: 3.0 * float(scene.numerics.dx)
        out["core"] = lambda: 3.0 * float(scene.numerics.dx)
        return out

    def detect(self, scene):
        """A uniform supercritical stream over a flat frictionless bed meeting one inclined
        wall that turns into it."""
        f = facts(scene)
        if getattr(scene, "ndim", 1) != 2 or not (f.uniform and f.flat and f.frictionless):
            return False
        c = oblique_parameters(scene, self.name)
        return c["u1"] > math.sqrt(float(scene.physics.g) * c["h1"])

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if p.direction not in (1, -1) or p.side not in (1, -1):
            raise ParameterError("direction", "direction and side are +1 or -1", self.name)
        try:
            oblique_jump_angle(p.u1 / math.sqrt(p.g * p.h1), math.radians(p.theta_deg))
        except ValueError as exc:
            raise ParameterError("theta_deg", str(exc), self.name) from None
        return p

    # ---- the wall's frame
    def _frame(self, p, x, y):
        return p.direction * (np.asarray(x, float) - p.x_v), p.side * (np.asarray(y, float) - p.y_v)

    def _state(self, p, x, y):
        xi, eta = self._frame(p, x, y)
        h, ux, uy = oblique_jump(xi, eta, p.h1, p.u1, math.radians(p.theta_deg), p.g)
        return h, p.direction * ux, p.side * uy

    def profiles(self, p, x, t, tracer=None):
        """Along y = y_line (u the x component)."""
        x = np.asarray(x, float)
        h, u, _ = self._state(p, x, np.full_like(x, p.y_line))
        return h, u, None

    def window(self, p, scene, dx):
        """The judged window's extent along the stream from the vertex, xi_max (m)."""
        a, b = (float(v) for v in scene.domain.x)
        ya, yb = plane_y(scene, "y_v", self.name)
        xi_end = p.direction * (p.x_end - p.x_v)
        xi_dom = (b - p.x_v) if p.direction > 0 else (p.x_v - a)
        F1 = p.u1 / math.sqrt(p.g * p.h1)
        beta = oblique_jump_angle(F1, math.radians(p.theta_deg))
        opposite = (yb - p.y_v) if p.side > 0 else (p.y_v - ya)
        xi_ref = opposite / math.tan(beta)         # the jump meets the opposite side
        return min(xi_end, xi_ref, xi_dom - p.margin)

    def metrics(self, rec, run, i, t, p):
        F1 = p.u1 / math.sqrt(p.g * p.h1)
        th = math.radians(p.theta_deg)
        beta = oblique_jump_angle(F1, th)
        s = math.sqrt(1.0 + 8.0 * (F1 * math.sin(beta)) ** 2)
        h2 = p.h1 * 0.5 * (s - 1.0)
        u2 = p.u1 * math.cos(beta) / math.cos(beta - th)
        dx = float(rec["dx"])
        xi_max = self.window(p, run.scene(), dx)
        rec.update(F1=F1, theta_deg=p.theta_deg, beta_deg=math.degrees(beta), h2=h2, u2=u2,
                   F2=u2 / math.sqrt(p.g * h2), t_through=xi_max / (u2 * math.cos(th)))
        X, Y = np.meshgrid(run.grid["x"], run.grid["y"])
        xi, eta = self._frame(p, X, Y)
        he, ue, ve = self._state(p, X, Y)
        hg = np.asarray(run.grid["h"][i], float)
        ug = np.asarray(run.grid["u"][i], float)
        vg = np.asarray(run.grid["v"][i], float)
        win = (xi >= 0.0) & (xi <= xi_max) & np.isfinite(he)
        hgw = np.nan_to_num(hg[win])
        rec["l1_h"] = float(np.abs(hgw - he[win]).sum() / he[win].sum())
        err = np.hypot(np.nan_to_num(ug[win]) - ue[win], np.nan_to_num(vg[win]) - ve[win])
        rec["l1_u"] = float(err.mean() / p.u1)
        # region 2's core: farther than `core` from the jump line (normal distance)
        dist = (xi * math.sin(beta) - eta * math.cos(beta))     # > 0 behind the jump
        core = win & (dist > p.core) & np.isfinite(hg)
        rec["h2_err"] = float(np.mean(hg[core]) / h2 - 1.0) if core.any() else math.nan
        # the jump's mid-depth crossings, column by column of the window (along the jump's
        # side of the wall): from the water above down to the wall
        mid = 0.5 * (p.h1 + h2)
        pts = []
        ys = np.asarray(run.grid["y"], float)
        order = np.argsort(p.side * (ys - p.y_v))[::-1]     # from far above the wall down
        for k, xv in enumerate(np.asarray(run.grid["x"], float)):
            x_xi = p.direction * (xv - p.x_v)
            if not (p.core < x_xi <= xi_max):
                continue
            col = hg[order, k]
            e_col = p.side * (ys[order] - p.y_v)
            above = np.isfinite(col) & (e_col > x_xi * math.tan(th))
            c, e = col[above], e_col[above]
            j = np.nonzero(c >= mid)[0]
            if j.size == 0 or j[0] == 0:
                continue
            j = j[0]
            f = (mid - c[j - 1]) / (c[j] - c[j - 1])
            pts.append((x_xi, e[j - 1] + f * (e[j] - e[j - 1])))
        if len(pts) >= 3:
            P = np.array(pts)
            slope, c0 = np.polyfit(P[:, 0], P[:, 1], 1)
            rec["beta_err_deg"] = math.degrees(math.atan(slope) - beta)
            d = P[:, 0] * math.sin(beta) - P[:, 1] * math.cos(beta)
            rec["jump_offset_dx"] = float(np.mean(d) / dx)
        else:
            rec["beta_err_deg"] = rec["jump_offset_dx"] = math.nan

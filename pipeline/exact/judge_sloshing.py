"""Thacker's planar sloshing as a registered exact solution (``thacker``), on a line and in
the plane: water in a parabolic basin (a paraboloid of revolution in 2D) released at rest
with a tilted plane surface oscillates at omega = sqrt(2 g h0) / a with a uniform velocity
and a surface that stays a plane, both shorelines moving (``pipeline.exact.sloshing``;
Thacker 1981; SWASHES sections 4.2.2, Delestre et al. 2013).

Parameters default to the scene, read from its data rather than its formulas: the bed
sampled over the domain is fitted by b = h0 ((x - xc)^2 / a^2 - 1) (in 2D with
(x - xc)^2 + (y - yc)^2), which must fit to 1e-9 of h0; the initial free surface over the
wet part by a plane eta = -s . (x - c), which gives the amplitude A = g |s| / omega and, in
the plane, the direction ``theta`` of the oscillation (the solution of
``thacker_planar_2d`` turned by theta about the basin's axis). The water must start at
rest over a frictionless bed.

Record fields: h0, a, amplitude, theta, period, l1_h (sum |h - h_exact| / sum h_exact
over the whole grid, dry points included), linf_h, l1_u (rel. L1 of the velocity along
the oscillation over the grid points wet in both, against |A|), shore_err (the largest
distance between the particles' extent and the exact shoreline: on a line the two ends;
in the plane the wet disk's extent along and across the oscillation) and shore_err_dx.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register
from .registry import shared_getters
from .sloshing import (thacker_omega, thacker_planar, thacker_planar_2d, thacker_shoreline_2d,
                       thacker_shorelines)

__all__ = ["Thacker", "thacker_parameters"]

#: samples per axis of the fits of the bed and the initial surface
SAMPLES = 201
#: largest residual of the fits, relative to h0 (the bed) and to the wet depth (the surface)
FIT_TOL = 1e-9


def _fit_error(name, why):
    return ParameterError("h0", f"{why}; give h0, a, xc (yc), amplitude (theta)", name)


def basin(scene, name: str = "thacker") -> dict:
    """The scene's bed fitted as a parabolic basin b = h0 (r^2 / a^2 - 1) about (xc, yc),
    and its initial water sampled: h0, a, xc, yc; X, Y (None on a line), b, depth, wet.
    :class:`ParameterError` where the bed is not such a basin or the water does not start
    at rest."""
    from ..scenario import bed_elevation, initial_water

    plane = getattr(scene, "ndim", 1) == 2
    xs = np.linspace(*(float(v) for v in scene.domain.x), SAMPLES)
    if plane:
        ys = np.linspace(*(float(v) for v in scene.domain.y), SAMPLES)
        X, Y = (a.ravel() for a in np.meshgrid(xs, ys))
        b = np.asarray(bed_elevation(scene, X, Y), float).ravel()
        A = np.column_stack([X * X + Y * Y, X, Y, np.ones_like(X)])
    else:
        X, Y = xs, None
        b = np.asarray(bed_elevation(scene, X), float).ravel()
        A = np.column_stack([X * X, X, np.ones_like(X)])
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    k = coef[0]
    if not k > 0.0:
        raise _fit_error(name, "the bed is not a basin (no upward curvature)")
    xc = -coef[1] / (2.0 * k)
    yc = -coef[2] / (2.0 * k) if plane else 0.0
    # a bed with no real curvature (a plane: k at round-off) fits a basin centred far away
    lo, hi = float(xs[0]), float(xs[-1])
    if not lo - (hi - lo) <= xc <= hi + (hi - lo) or (
            plane and not float(ys[0]) - (ys[-1] - ys[0]) <= yc <= float(ys[-1]) + (ys[-1] - ys[0])):
        raise _fit_error(name, "the bed is not a basin (its fitted centre lies far outside "
                         "the domain)")
    h0 = -float(coef[-1] - k * (xc * xc + yc * yc))     # b = k r^2 - h0
    if not h0 > 0.0:
        raise _fit_error(name, f"the basin's bottom is at {-h0:g} m, not below 0")
    a = math.sqrt(h0 / k)
    resid = float(np.max(np.abs(A @ coef - b)))
    if resid > FIT_TOL * h0:
        raise _fit_error(name, f"the bed is not a parabolic basin (fit off by {resid:.3g} m)")
    depth, vel, wet = initial_water(scene, X, Y)
    if np.any(np.abs(vel) > 0.0):
        raise _fit_error(name, "the water does not start at rest")
    if wet.sum() < 3:
        raise _fit_error(name, "fewer than three wet samples")
    return {"h0": h0, "a": a, "xc": float(xc), "yc": float(yc), "X": X, "Y": Y, "b": b,
            "depth": depth, "wet": wet}


def thacker_parameters(scene, name: str = "thacker") -> dict:
    """h0, a, xc, yc, amplitude and theta of a scene's basin and initial surface (module
    docstring); :class:`ParameterError` where the bed is not such a basin or the water does
    not start at rest with a plane surface."""
    f = basin(scene, name)
    plane = f["Y"] is not None
    h0, a, xc, yc = f["h0"], f["a"], f["xc"], f["yc"]
    X, Y, b, depth, wet = f["X"], f["Y"], f["b"], f["depth"], f["wet"]
    eta = (depth + b)[wet]
    Xw = X[wet] - xc
    cols = [Xw, Y[wet] - yc] if plane else [Xw]
    E = np.column_stack(cols + [np.ones_like(Xw)])
    s, *_ = np.linalg.lstsq(E, eta, rcond=None)
    resid = float(np.max(np.abs(E @ s - eta)))
    if resid > FIT_TOL * max(float(depth.max()), h0):
        raise _fit_error(name, f"the initial surface is not a plane (off by {resid:.3g} m)")
    slope = -np.asarray(s[:-1])                      # eta = -slope . X + q at t = 0
    g = float(scene.physics.g)
    w = thacker_omega(h0, a, g)
    amp = g * float(np.hypot(*slope)) / w if plane else g * float(slope[0]) / w
    theta = float(math.atan2(slope[1], slope[0])) if plane else 0.0
    return {"h0": h0, "a": a, "xc": float(xc), "yc": float(yc), "amplitude": amp,
            "theta": theta}


class ThackerParams(Parameters):
    h0: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    a: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    amplitude: Optional[float] = Field(default=None, allow_inf_nan=False)
    xc: Optional[float] = Field(default=None, allow_inf_nan=False)
    yc: Optional[float] = Field(default=None, allow_inf_nan=False)
    theta: Optional[float] = Field(default=None, allow_inf_nan=False)
    g: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)


@register
class Thacker(ExactSolution):
    """Planar sloshing in a parabolic basin (Thacker): both shorelines move."""

    name = "thacker"
    title = "Thacker's planar sloshing"
    dims = (1, 2)
    Params = ThackerParams
    report = ReportSpec(
        tables=(Table("Sloshing against Thacker's planar solution",
                      ("t", "dx", "period", "l1_h", "linf_h", "l1_u", "shore_err",
                       "shore_err_dx"),
                      "l1_h: sum |h - h_exact| / sum h_exact over the whole grid; l1_u: the "
                      "velocity along the oscillation where both are wet, against the "
                      "amplitude; shore_err: the particles' extent against the exact "
                      "shoreline (m)."),),
        summary=lambda r, f: (
            f"L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}, shoreline error "
            f"{f(r.get('shore_err'))} m ({f(r.get('shore_err_dx'))} dx); volume drift "
            f"{f(r.get('volume_drift'))}"))

    def from_scene(self, scene):
        out = shared_getters(lambda: thacker_parameters(scene, self.name),
                             ("h0", "a", "xc", "yc", "amplitude", "theta"))
        out["g"] = lambda: float(scene.physics.g)
        return out

    def detect(self, scene):
        try:
            p = thacker_parameters(scene, self.name)
        except ParameterError:
            return False
        return p["amplitude"] != 0.0 and float(np.max(np.abs(
            np.atleast_1d(_manning(scene))))) == 0.0

    def _frame(self, p, x, y):
        """Coordinates along and across the oscillation about the basin's axis."""
        c, s = math.cos(p.theta or 0.0), math.sin(p.theta or 0.0)
        X, Y = np.asarray(x, float) - p.xc, np.asarray(y, float) - (p.yc or 0.0)
        return c * X + s * Y, -s * X + c * Y

    def profiles(self, p, x, t, tracer=None):
        """On a line; in the plane along the line y = yc (the figures' centre line), u
        the velocity's x component."""
        x = np.asarray(x, float)
        if getattr(getattr(p, "_scene", None), "ndim", 1) != 2:
            h, u = thacker_planar(x, t, p.h0, p.a, p.amplitude, p.xc, p.g)
            return h, u, None
        xi, eta = self._frame(p, x, np.full_like(x, p.yc or 0.0))
        h, u, _ = thacker_planar_2d(xi, eta, t, p.h0, p.a, p.amplitude, 0.0, 0.0, p.g)
        return h, math.cos(p.theta or 0.0) * u, None

    def metrics(self, rec, run, i, t, p):
        w = thacker_omega(p.h0, p.a, p.g)
        rec.update(h0=p.h0, a=p.a, amplitude=p.amplitude, theta=p.theta or 0.0,
                   period=2.0 * math.pi / w)
        dx = rec["dx"]
        hg = np.nan_to_num(np.asarray(run.grid["h"][i], float))
        ug = np.nan_to_num(np.asarray(run.grid["u"][i], float))
        xp = run.particles["x"][:, i]
        ok = np.isfinite(xp)
        if run.ndim == 1:
            he, ue = thacker_planar(run.grid["x"], t, p.h0, p.a, p.amplitude, p.xc, p.g)
            lo, hi = thacker_shorelines(t, p.h0, p.a, p.amplitude, p.xc, p.g)
            shore = max(abs(xp[ok].min() - lo), abs(xp[ok].max() - hi))
        else:
            vg = np.nan_to_num(np.asarray(run.grid["v"][i], float))
            Xg, Yg = np.meshgrid(run.grid["x"], run.grid["y"])
            xi, eta = self._frame(p, Xg, Yg)
            he, ue, _ = thacker_planar_2d(xi, eta, t, p.h0, p.a, p.amplitude, 0.0, 0.0, p.g)
            c, s = math.cos(p.theta or 0.0), math.sin(p.theta or 0.0)
            ug = c * ug + s * vg                     # the velocity along the oscillation
            pxi, peta = self._frame(p, xp[ok], run.particles["y"][ok, i])
            cx, _cy, rad = thacker_shoreline_2d(t, p.h0, p.a, p.amplitude, 0.0, 0.0, p.g)
            shore = max(abs(pxi.min() - (cx - rad)), abs(pxi.max() - (cx + rad)),
                        abs(peta.min() + rad), abs(peta.max() - rad))
        rec["l1_h"] = float(np.abs(hg - he).sum() / he.sum())
        rec["linf_h"] = float(np.abs(hg - he).max())
        both = (he > 0.0) & (hg > 0.0)
        rec["l1_u"] = (float(np.abs(ug[both] - ue[both]).mean() / abs(p.amplitude))
                       if both.any() and p.amplitude else math.nan)
        rec["shore_err"] = float(shore)
        rec["shore_err_dx"] = float(shore) / dx


def _manning(scene):
    from ..scenario import manning_n

    xs = np.linspace(*(float(v) for v in scene.domain.x), 11)
    if getattr(scene, "ndim", 1) == 2:
        ys = np.linspace(*(float(v) for v in scene.domain.y), 11)
        X, Y = np.meshgrid(xs, ys)
        return manning_n(scene, X.ravel(), Y.ravel())
    return manning_n(scene, xs)

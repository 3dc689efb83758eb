"""Thacker's radially symmetric oscillation in a paraboloid (``thacker_curved``, the plane):
water released at rest with a curved (paraboloid) surface in the basin b = -h0 (1 - r^2 /
a^2) breathes in and out, the surface staying a paraboloid and the shoreline a circle
(Thacker 1981; SWASHES 4.2.2.1, Delestre et al. 2013). With omega = sqrt(8 g h0) / a and
A = (a^2 - r0^2) / (a^2 + r0^2) (r0 a length of the initial state, in SWASHES' notation: the
shape parameter), D(t) = 1 - A cos(omega t):

    eta(r, t) = h0 [sqrt(1 - A^2) / D - 1 - (r^2 / a^2) ((1 - A^2) / D^2 - 1)]
    h = eta - b = h0 [sqrt(1 - A^2) / D - (r^2 / a^2) (1 - A^2) / D^2]      (where > 0)
    (u, v) = (omega A sin(omega t) / (2 D)) (x - xc, y - yc)

and the shoreline radius r_s = a sqrt(D / sqrt(1 - A^2)).

Parameters default to the scene's data: the basin as for ``thacker`` (``judge_sloshing.
basin``), and A from the initial surface fitted as eta = alpha + beta r^2 over the wet part
(alpha = h0 (sqrt((1 + A) / (1 - A)) - 1)). Record fields: h0, a, A, period, l1_h (sum |h -
h_exact| / sum h_exact over the whole grid), linf_h, l1_u (the radial velocity where both
are wet, against its largest exact value over the wet disk), shore_err (the particles'
largest radius against r_s), shore_err_dx.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .detect import facts
from .judge_sloshing import FIT_TOL, basin
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register
from .registry import shared_getters

__all__ = ["ThackerCurved", "thacker_curved", "thacker_curved_parameters"]


def _omega(h0, a, g):
    return math.sqrt(8.0 * g * h0) / a


def thacker_curved(x, y, t, h0, a, A, xc=0.0, yc=0.0, g=9.81):
    """``(h, u, v)`` of the radially symmetric oscillation (module docstring)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = _omega(h0, a, g)
    D = 1.0 - A * math.cos(w * t)
    r2 = (x - xc) ** 2 + (y - yc) ** 2
    h = np.maximum(h0 * (math.sqrt(1.0 - A * A) / D - r2 / (a * a) * (1.0 - A * A) / D ** 2), 0.0)
    k = w * A * math.sin(w * t) / (2.0 * D)
    wet = h > 0.0
    return h, np.where(wet, k * (x - xc), 0.0), np.where(wet, k * (y - yc), 0.0)


def shoreline_radius(t, h0, a, A, g=9.81) -> float:
    D = 1.0 - A * math.cos(_omega(h0, a, g) * t)
    return a * math.sqrt(D / math.sqrt(1.0 - A * A))


def thacker_curved_parameters(scene, name: str = "thacker_curved") -> dict:
    """h0, a, xc, yc and A of a 2D scene (module docstring)."""
    if getattr(scene, "ndim", 1) != 2:
        raise ParameterError("h0", "a plane scene is needed (domain.y)", name)
    f = basin(scene, name)
    h0, a, xc, yc = f["h0"], f["a"], f["xc"], f["yc"]
    wet = f["wet"]
    r2 = ((f["X"] - xc) ** 2 + (f["Y"] - yc) ** 2)[wet]
    eta = (f["depth"] + f["b"])[wet]
    E = np.column_stack([np.ones_like(r2), r2])
    (alpha, beta), *_ = np.linalg.lstsq(E, eta, rcond=None)
    resid = float(np.max(np.abs(E @ np.array([alpha, beta]) - eta)))
    if resid > FIT_TOL * max(float(f["depth"].max()), h0):
        raise ParameterError("A", f"the initial surface is not a paraboloid about the basin's "
                             f"axis (off by {resid:.3g} m); give A", name)
    k2 = (1.0 + alpha / h0) ** 2
    A = (k2 - 1.0) / (k2 + 1.0)
    if not -1.0 < A < 1.0:
        raise ParameterError("A", f"the initial surface gives A = {A:g}, not in (-1, 1)", name)
    # the curvature must be the same A's: beta = -(h0 / a^2) 2 A / (1 - A)
    want = -(h0 / (a * a)) * 2.0 * A / (1.0 - A)
    if abs(beta - want) > 1e-6 * max(abs(want), h0 / (a * a)):
        raise ParameterError("A", f"the initial surface's curvature {beta:.6g} is not Thacker's "
                             f"{want:.6g} for its height; give A", name)
    return {"h0": h0, "a": a, "xc": xc, "yc": yc, "A": float(A)}


class ThackerCurvedParams(Parameters):
    h0: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    a: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    A: Optional[float] = Field(default=None, gt=-1, lt=1, allow_inf_nan=False)
    xc: Optional[float] = Field(default=None, allow_inf_nan=False)
    yc: Optional[float] = Field(default=None, allow_inf_nan=False)
    g: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)


@register
class ThackerCurved(ExactSolution):
    """Thacker's radially symmetric oscillation in a paraboloid."""

    name = "thacker_curved"
    title = "Thacker's curved oscillation (paraboloid)"
    dims = (2,)
    Params = ThackerCurvedParams
    report = ReportSpec(
        tables=(Table("Against Thacker's radially symmetric oscillation",
                      ("t", "dx", "period", "l1_h", "linf_h", "l1_u", "shore_err",
                       "shore_err_dx")),),
        summary=lambda r, f: (f"L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}, "
                              f"shoreline error {f(r.get('shore_err'))} m"))

    def from_scene(self, scene):
        out = shared_getters(lambda: thacker_curved_parameters(scene, self.name),
                             ("h0", "a", "A", "xc", "yc"))
        out["g"] = lambda: float(scene.physics.g)
        return out

    def detect(self, scene):
        """Water at rest with a paraboloid surface in a paraboloid basin, frictionless."""
        f = facts(scene)
        if getattr(scene, "ndim", 1) != 2 or not f.at_rest or not f.frictionless or f.level:
            return False
        thacker_curved_parameters(scene, self.name)
        return True

    def _state(self, p, x, y, t):
        return thacker_curved(x, y, t, p.h0, p.a, p.A, p.xc, p.yc, p.g)

    def profiles(self, p, x, t, tracer=None):
        """Along the line y = yc through the basin's axis (u the x component)."""
        x = np.asarray(x, float)
        h, u, _ = self._state(p, x, np.full_like(x, p.yc), t)
        return h, u, None

    def metrics(self, rec, run, i, t, p):
        w = _omega(p.h0, p.a, p.g)
        rec.update(h0=p.h0, a=p.a, A=p.A, period=2.0 * math.pi / w)
        X, Y = np.meshgrid(run.grid["x"], run.grid["y"])
        he, ue, ve = self._state(p, X, Y, t)
        hg = np.nan_to_num(np.asarray(run.grid["h"][i], float))
        ug = np.nan_to_num(np.asarray(run.grid["u"][i], float))
        vg = np.nan_to_num(np.asarray(run.grid["v"][i], float))
        rec["l1_h"] = float(np.abs(hg - he).sum() / he.sum())
        rec["linf_h"] = float(np.abs(hg - he).max())
        both = (he > 0.0) & (hg > 0.0)
        scale = 0.5 * w * abs(p.A) * p.a          # the speeds' scale over a period
        err = np.hypot(ug - ue, vg - ve)[both]
        rec["l1_u"] = float(err.mean() / scale) if both.any() and scale > 0 else math.nan
        xp, yp = run.particles["x"][:, i], run.particles["y"][:, i]
        ok = np.isfinite(xp)
        rp = float(np.max(np.hypot(xp[ok] - p.xc, yp[ok] - p.yc)))
        rec["shore_err"] = rp - shoreline_radius(t, p.h0, p.a, p.A, p.g)
        rec["shore_err_dx"] = rec["shore_err"] / rec["dx"]

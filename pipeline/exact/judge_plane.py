"""Exact solutions of flows in the plane: the rectangular dam break over a dry bed judged
along its centre line (Ritter, ``ritter_2d``), and the helpers the plane's other judges
share (``plane_y``, ``constant``). The grid of a 2D run is ``(time, y, x)``.

ritter_2d record fields: h0, x0, y_centre, t_valid, exact_valid (t <= t_valid); over the
exact wetted part of the centre line (NaN beyond t_valid): l1_h, l2_h, linf_h, l1_u, l2_u,
linf_u, l1_h_domain_mean (mean over the centre line), linf_v_centre (max |v| on it);
front_exact, front_particle (largest x of the particles within 2 dx of the centre line),
front_grid (largest centre-line x with h > 1e-3 m), their errors (m, and ``_dx``); l1_c...
against the column's C.

How long the centre line is Ritter's: the rarefaction head reaches the upstream wall
``x_wall`` at ``(x0 - x_wall) / c0`` and the front reaches the downstream end ``x_end`` at
``(x_end - x0) / (2 c0)``, ``c0 = sqrt(g h0)``; after either a reflected wave runs back
into the judged part. A column across the whole width has the side walls as symmetry
planes of the 1D flow (nothing reflects from them); a narrower column ``column_y`` sends
waves in from its lateral edges, and since no signal of a dry-bed release from rest is
faster than ``u + c <= 2 c0`` they reach the centre line no sooner than ``d / (2 c0)``,
``d`` the distance of the centre line from the nearer edge. ``t_valid`` is the least of
these three (or given).

A column against the domain's right end runs towards -x (``direction`` -1): it is judged
in the mirror about its dam (``exact.mirror``), positions in the scene's x, errors signed
along the flow.

The normal flow (``normal_flow``) is in ``judge_normal``.
"""
from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from .dambreak import ritter, ritter_front
from .mirror import mirrored_run, unmirror_positions
from .judge_dambreak import FRONT_THRESHOLD, put_tracer_norms
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register
from .registry import shared_getters
from .transpose import AlongEitherAxis

__all__ = ["Ritter2D", "plane_y", "constant", "column_parameters", "ritter_2d_valid_until"]
#: half width of the band of particles taken as "on the centre line", in dx
CENTRE_BAND_DX = 2.0


def _pos(**kw):
    return Field(default=None, gt=0, allow_inf_nan=False, **kw)


def _num(**kw):
    return Field(default=None, allow_inf_nan=False, **kw)


def plane_y(scene, key: str, solution: str) -> tuple[float, float]:
    """``domain.y`` of a 2D scene (else :class:`ParameterError` on ``key``)."""
    y = getattr(scene.domain, "y", None)
    if y is None:
        raise ParameterError(key, "the scene is not 2D (no domain.y)", solution)
    return float(y[0]), float(y[1])


def constant(spec) -> Optional[float]:
    """The number of a field or boundary spec that is one number, else None."""
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return float(spec)
    root = getattr(spec, "root", None)
    if isinstance(root, (int, float)) and not isinstance(root, bool):
        return float(root)
    return None


def column_parameters(scene, solution: str = "ritter_2d") -> dict:
    """The water column of a 2D dam-break scene: the one water region of constant depth
    (``x0`` its downstream end, ``x_wall`` its upstream end, ``column_y`` its y range,
    ``h_left``) and per tracer the constant value over it (``C_left``). A column against
    the domain's right end (and clear of its left) runs towards -x: ``direction`` -1, its
    dam at its left end."""
    wet = [w for w in scene.water if w.depth is not None and (constant(w.depth) or 0.0) > 0.0]
    if len(wet) != 1 or len(scene.water) != 1:
        raise ParameterError("x0", "not one water region of constant depth; give x0, h_left, "
                             "x_wall and column_y", solution)
    w = wet[0]
    y = w.y if w.y is not None else plane_y(scene, "column_y", solution)
    cl = {}
    for name, tr in scene.tracer.items():
        val = float(tr.background)
        for r in tr.initial:
            v = constant(r.value)
            if v is not None and r.x[0] <= w.x[0] and r.x[1] >= w.x[1] and (
                    r.y is None or (r.y[0] <= y[0] and r.y[1] >= y[1])):
                val = v
        cl[name] = val
    a, b = (float(v) for v in scene.domain.x)
    tol = 1e-9 * max(1.0, b - a)
    left = float(w.x[1]) >= b - tol and float(w.x[0]) > a + tol
    x0, x_wall = (float(w.x[0]), float(w.x[1])) if left else (float(w.x[1]), float(w.x[0]))
    return {"x0": x0, "x_wall": x_wall, "h_left": constant(w.depth),
            "column_y": (float(y[0]), float(y[1])), "C_left": cl,
            "direction": -1 if left else 1, "x_end": a if left else b}


def ritter_2d_valid_until(p) -> float:
    """The last time the centre line is Ritter's (module docstring)."""
    if p.t_valid is not None:
        return p.t_valid
    c0 = math.sqrt(p.g * p.h_left)
    bounds = [(p.x0 - p.x_wall) / c0, (p.x_end - p.x0) / (2.0 * c0)]
    a, b = p.column_y
    tol = 1e-9 * max(1.0, p.y_max - p.y_min)
    if a > p.y_min + tol or b < p.y_max - tol:
        bounds.append(min(p.y_centre - a, b - p.y_centre) / (2.0 * c0))
    return float(min(bounds))


class Ritter2DParams(Parameters):
    x0: Optional[float] = _num()
    h_left: Optional[float] = _pos()
    C_left: Optional[dict[str, float]] = None
    g: Optional[float] = _pos()
    x_wall: Optional[float] = _num()
    x_end: Optional[float] = _num()
    column_y: Optional[tuple[float, float]] = None
    y_min: Optional[float] = _num()
    y_max: Optional[float] = _num()
    y_centre: Optional[float] = _num()
    t_valid: Optional[float] = _pos()
    #: +1: the column lies at x < x0 and runs towards +x; -1: at x > x0, towards -x
    direction: Optional[Literal[1, -1]] = None
    #: the channel's axis: "y" judged in the transposed frame (``exact.transpose``)
    axis: Optional[Literal["x", "y"]] = None


def _centre(scene, name):
    a, b = plane_y(scene, "y_centre", name)
    return 0.5 * (a + b)


@register
class Ritter2D(AlongEitherAxis, ExactSolution):
    """Rectangular dam break over a dry bed: Ritter along the centre line, until waves
    reflected from the walls (or sent in from a narrower column's edges) arrive."""

    name = "ritter_2d"
    title = "Ritter along the centre line (2D)"
    dims = (2,)
    Params = Ritter2DParams
    report = ReportSpec(
        tables=(Table("Centre line against Ritter, and the front",
                      ("t", "dx", "t_valid", "exact_valid", "l1_h", "l1_u", "linf_v_centre",
                       "front_exact", "front_particle", "front_err_particle",
                       "front_err_particle_dx", "front_grid", "front_err_grid",
                       "front_err_grid_dx"),
                      "Depth and velocity on the centre line y = y_centre of the grid against "
                      "Ritter over the exact wetted region; judged only up to t_valid (the "
                      "first arrival of a reflected wave, see docs/exact_solutions.md); the "
                      "issue's target is L1 h <= 1 % at dx = 0.05 m for a 0.7 m column."),),
        notes={"linf_v_centre": "max |v| on the centre line (m/s): 0 by symmetry",
               "t_valid, exact_valid": "last time the centre line is Ritter's (s), and "
                                       "whether t <= t_valid (else the norms are n/a)"},
        peers=None, sweep_columns=("t_valid", "linf_v_centre"),
        summary=lambda r, f: (
            f"centre line L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}"
            + ("" if r.get("exact_valid", True) else
               f" (t > t_valid = {f(r.get('t_valid'))} s: not judged)")
            + f"; front error: particles {f(r.get('front_err_particle'))} m, grid "
            f"{f(r.get('front_err_grid'))} m; max |v| on the centre line "
            f"{f(r.get('linf_v_centre'))} m/s; volume drift {f(r.get('volume_drift'))}"),
        caption="Centre line y = y_centre; dotted verticals: exact, particle and grid fronts.",
        overlays=(("front_exact", "k"), ("front_particle", "C1"), ("front_grid", "C0")),
        overlay_all=False)

    def from_scene(self, scene):
        col = shared_getters(lambda: column_parameters(scene, self.name),
                             ("x0", "h_left", "x_wall", "column_y", "C_left", "direction",
                              "x_end"))
        y = lambda i: (lambda: plane_y(scene, "y_min" if i == 0 else "y_max", self.name)[i])  # noqa: E731
        return col | {"g": lambda: float(scene.physics.g), "y_min": y(0), "y_max": y(1),
                      "y_centre": lambda: _centre(scene, self.name)}

    def detect_along_x(self, scene):
        if getattr(scene, "ndim", 1) != 2 or any(r.velocity != 0.0 for r in scene.water):
            return False
        c = column_parameters(scene, self.name)
        a, b = (float(v) for v in scene.domain.x)
        return (a < c["x0"] < b and constant(scene.bed.elevation) is not None
                and constant(scene.bed.manning_n) == 0.0)

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        s = -1.0 if p.direction == -1 else 1.0
        h, u = ritter(p.x0 + s * (x - p.x0), t, h0=p.h_left, x0=p.x0, g=p.g)
        c = None
        if tracer is not None:
            c = np.where(h > 0.0, (p.C_left or {}).get(tracer, math.nan), np.nan)
        return h, s * u, c

    def metrics_along_x(self, rec, run, i, t, p):
        """Judged in the frame where the column runs towards +x (``exact.mirror``): a
        left-running column's run is mirrored about x0, its positions mapped back."""
        if p.direction != -1:
            self._metrics(rec, run, i, t, p)
            rec["direction"] = 1
            return
        q = p.model_copy(update={"direction": 1, "x_wall": 2.0 * p.x0 - p.x_wall,
                                 "x_end": 2.0 * p.x0 - p.x_end})
        self._metrics(rec, mirrored_run(run, p.x0), i, t, q)
        unmirror_positions(rec, p.x0, ("front_exact", "front_particle", "front_grid"))
        rec["direction"] = -1

    def _metrics(self, rec, run, i, t, p):
        from ..compare.fields2d import centre_line, near_line
        from ..compare.norms import norms, put

        xg, yg = run.grid["x"], run.grid["y"]
        yc = p.y_centre
        hg = centre_line(run.grid["h"][i], yg, yc)
        ug = centre_line(run.grid["u"][i], yg, yc)
        he, ue, _ = self.profiles(p, xg, t)
        t_valid = ritter_2d_valid_until(p)
        valid = t <= t_valid * (1 + 1e-12)
        wet = (he > 0.0) & (xg >= p.x_wall)
        rec.update(h0=p.h_left, x0=p.x0, y_centre=yc, t_valid=t_valid, exact_valid=valid)
        nh, nu = norms(hg, he, wet), norms(ug, ue, wet)
        if not valid:
            nh = dict.fromkeys(nh, math.nan)
            nu = dict.fromkeys(nu, math.nan)
        put(rec, "h", nh)
        put(rec, "u", nu)
        rec["l1_h_domain_mean"] = float(np.mean(np.abs(np.nan_to_num(hg, nan=0.0) - he))) \
            if valid else math.nan
        vg = run.grid.get("v")
        rec["linf_v_centre"] = float(np.nanmax(np.abs(centre_line(vg[i], yg, yc)))) \
            if vg is not None and np.isfinite(vg[i]).any() else math.nan
        dx = rec["dx"]
        xp = run.particles["x"][:, i]
        yp = run.particles["y"][:, i] if "y" in run.particles else np.full_like(xp, yc)
        band = near_line(yp, yc, CENTRE_BAND_DX * dx) & np.isfinite(xp)
        front = ritter_front(t, h0=p.h_left, x0=p.x0, g=p.g)
        rec["front_exact"] = front
        rec["front_particle"] = float(np.max(xp[band])) if band.any() else math.nan
        wg = np.nan_to_num(hg, nan=0.0) > FRONT_THRESHOLD
        rec["front_grid"] = float(xg[wg].max()) if wg.any() else math.nan
        for k in ("particle", "grid"):
            rec[f"front_err_{k}"] = rec[f"front_{k}"] - front
            rec[f"front_err_{k}_dx"] = rec[f"front_err_{k}"] / dx

        def c_norms(name, cg):
            ce = self.profiles(p, xg, t, tracer=name)[2]
            if not np.isfinite(ce[wet]).all():
                return None
            cl = centre_line(cg[i], yg, yc)
            n = norms(cl, np.nan_to_num(ce, nan=0.0), wet & np.isfinite(cl))
            return n if valid else dict.fromkeys(n, math.nan)

        put_tracer_norms(rec, run, c_norms)

"""Tracers in uniform flow as registered exact solutions: the top hat (paper case 1) and
the unit step on the half line (case 2, Ogata-Banks + the initial slug).

Parameters default to the scene: the uniform depth and velocity of the initial state, the
tracer's one initial region (``x_lo``, ``x_hi``, value ``c0``), its ``Du`` and, for the
unit step, the constant concentration entering at the left boundary (``c_boundary``).

Record fields: l1_c_particles, l2_c_particles, linf_c_particles (exact evaluated at each
particle), l1_c, l2_c, linf_c (on the grid), c_peak_grid, h_uniformity, u_uniformity
(max relative deviation of the particles from the uniform flow), peclet (u dx / Du),
balance_residual (solute balance residual / initial mass).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .advection import tophat, unit_step
from .detect import facts, uniform_stream
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, register, \
    sample_uniform

__all__ = ["TopHat", "UnitStep"]


class UniformFlowParams(Parameters):
    tracer: Optional[str] = None
    u: Optional[float] = Field(default=None, allow_inf_nan=False)
    depth: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    x_lo: Optional[float] = Field(default=None, allow_inf_nan=False)
    x_hi: Optional[float] = Field(default=None, allow_inf_nan=False)
    c0: Optional[float] = Field(default=None, allow_inf_nan=False)
    Du: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)


class UnitStepParams(UniformFlowParams):
    c_boundary: Optional[float] = Field(default=None, allow_inf_nan=False)
    #: the inflow end (the domain's upstream end: x_min where u > 0, x_max where u < 0)
    x_in: Optional[float] = Field(default=None, allow_inf_nan=False)


def _summary(r, f):
    return (f"L1 C at the particles {f(r.get('l1_c_particles'))}, on the grid {f(r.get('l1_c'))} "
            f"(grid peak {f(r.get('c_peak_grid'), '.4g')}); C in [{f(r.get('c_min'), '.4g')}, "
            f"{f(r.get('c_max'), '.4g')}]; grid Peclet {f(r.get('peclet'), 'g')}; depth and "
            f"velocity uniform to {f(r.get('h_uniformity'))} / {f(r.get('u_uniformity'))}; "
            f"solute balance residual {f(r.get('balance_residual'))}")


_REPORT = dict(
    sweep_quantities=lambda applies: ["l1_c", "l2_c", "linf_c"],
    sweep_sets=lambda applies: {"L1 C on the grid": "l1_c"},
    summary=_summary,
    notes={"l1_c_particles": "relative L1 of C at the particles, the exact solution "
                             "evaluated at each particle's position"})


class _UniformFlow(ExactSolution):
    Params = UniformFlowParams

    def from_scene(self, scene):
        from ..scenario import initial_water

        a, b = (float(v) for v in scene.domain.x)
        xs = np.linspace(a, b, 257)

        def tracer():
            if not scene.tracer_names:
                raise ParameterError("tracer", "the scene has no tracer", self.name)
            return scene.tracer_names[0]

        def region(key):
            def get():
                t = scene.tracer[tracer()]
                regs = [r for r in t.initial if not (isinstance(r.value, (int, float))
                                                     and r.value == t.background)]
                if len(regs) != 1 or not isinstance(regs[0].value, (int, float)) \
                        or t.background != 0.0:
                    raise ParameterError(key, "the tracer's initial state is not one region of "
                                         "constant value on a zero background; give x_lo, "
                                         "x_hi and c0", self.name)
                r = regs[0]
                return {"x_lo": float(r.x[0]), "x_hi": float(r.x[1]),
                        "c0": float(r.value)}[key]
            return get

        return {
            "tracer": tracer,
            "u": lambda: sample_uniform(initial_water(scene, xs)[1], "u", self.name,
                                        "initial velocity"),
            "depth": lambda: sample_uniform(initial_water(scene, xs)[0], "depth", self.name,
                                            "initial depth"),
            "x_lo": region("x_lo"), "x_hi": region("x_hi"), "c0": region("c0"),
            "Du": lambda: float(scene.tracer[tracer()].Du),
        }

    def _inflow_tracer(self, scene):
        """The constant tracer an inflow section brings (0 without one or where none is
        given), None where it is not one number."""
        if not scene.tracer_names:
            return None
        for side in ("left", "right"):
            if getattr(scene.domain, side) == "inflow":
                bnd = getattr(scene.boundary, side)
                v = None if bnd is None else bnd.tracer.get(scene.tracer_names[0], 0.0)
                return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None
        return 0.0

    def detect(self, scene):
        """A channel (an open section) with a uniform stream and a tracer: the top hat
        where the inflow brings none, the unit step where it brings a constant."""
        if getattr(scene, "ndim", 1) != 1 or not uniform_stream(scene) or not facts(scene).open:
            return False
        c_in = self._inflow_tracer(scene)
        return c_in is not None and (c_in != 0.0) == (self.name == "unit_step")

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        c = None if tracer is None else self.concentration(p, x, t)
        return np.full_like(x, p.depth), np.full_like(x, p.u), c

    def concentration(self, p, x, t):
        raise NotImplementedError

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import norms, put

        name = p.tracer
        u, d, du = p.u, p.depth, p.Du
        xp = run.particles["x"][:, i]
        ok = np.isfinite(xp)
        put(rec, "c_particles", norms(run.particles[name][ok, i],
                                      self.concentration(p, xp[ok], t)))
        xg = run.grid["x"]
        put(rec, "c", norms(run.grid[name][i], self.concentration(p, xg, t)))
        rec["c_peak_grid"] = float(np.nanmax(run.grid[name][i]))
        hp, up = run.particles["h"][ok, i], run.particles["u"][ok, i]
        rec["h_uniformity"] = float(np.max(np.abs(hp - d)) / d)
        rec["u_uniformity"] = float(np.max(np.abs(up - u)) / abs(u))
        rec["peclet"] = float(abs(u) * rec["dx"] / du) if du > 0 else math.inf
        diag = run.summary.get("diagnostics") or {}
        res = diag.get("solute_balance_residual")
        if res and len(res) > i:
            m0 = (diag["solute_mass"][0] or [math.nan])[0]
            rec["balance_residual"] = float(res[i][0] / m0) if m0 else float(res[i][0])


@register
class TopHat(_UniformFlow):
    """A tracer region carried by uniform flow (spread by ``Du``): the top hat shifted by
    ``u t``."""

    name = "tophat"
    title = "top hat carried at u"
    report = ReportSpec(peers="case", **_REPORT)

    def concentration(self, p, x, t):
        return tophat(x, t, p.u, p.x_lo, p.x_hi, c_in=p.c0, Du=p.Du)


@register
class UnitStep(_UniformFlow):
    """Constant concentration entering a half line at its inflow end ``x_in`` plus the
    initial slug (Ogata-Banks and its image solution). The flow may run either way: the
    half line is x >= x_in for u > 0 and x <= x_in for u < 0 (distances from the end)."""

    name = "unit_step"
    title = "Ogata-Banks unit step + slug"
    Params = UnitStepParams
    report = ReportSpec(**_REPORT)

    def from_scene(self, scene):
        out = super().from_scene(scene)

        def side():
            return "right" if scene.domain.right == "inflow" and scene.domain.left != "inflow" \
                else "left"

        def c_boundary():
            bnd = getattr(scene.boundary, side())
            v = None if bnd is None else bnd.tracer.get(out["tracer"]())
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise ParameterError("c_boundary", f"the {side()} (inflow) boundary's tracer is "
                                     "not one constant number; give c_boundary", self.name)
            return float(v)
        out["c_boundary"] = c_boundary
        out["x_in"] = lambda: float(scene.domain.x[1] if side() == "right" else scene.domain.x[0])
        return out

    def concentration(self, p, x, t):
        x0 = p.x_in if p.x_in is not None else 0.0
        x = np.asarray(x, float)
        if p.u >= 0.0:
            return unit_step(x - x0, t, p.u, p.Du, c_boundary=p.c_boundary,
                             slug=(p.x_lo - x0, p.x_hi - x0), c_slug=p.c0)
        return unit_step(x0 - x, t, -p.u, p.Du, c_boundary=p.c_boundary,
                         slug=(x0 - p.x_hi, x0 - p.x_lo), c_slug=p.c0)

"""Paper case 3 as a registered exact solution (``disk``): the normal flow of
:mod:`.judge_plane` carrying a disk of tracer diffused with ``Du``, with the side walls
``y_min``, ``y_max`` by images (:func:`pipeline.exact.disk.walled_disk_concentration`).

Record fields: those of ``normal_flow``, and for the judged tracer (``tracer``, default the
first): threshold; leading_edge_exact (walled), leading_edge_free (no walls),
leading_edge_grid (largest x of the grid's centre line y = y0 with C >= threshold, linear
between the grid points around the crossing), leading_edge_particles (largest x of a
particle with C >= threshold, anywhere); le_err_grid, le_err_particles (against the exact
edge, m, and ``_dx`` in particle spacings); leading_edge_paper (the paper's edge at this
time, from ``paper_times`` / ``paper_leading_edge``; NaN where none is given),
le_exact_minus_paper, le_particles_minus_paper; l1_c, l2_c, linf_c on the whole grid (dry
= 0) against the walled exact; c_min_grid, c_max_grid; c_in_range (particles' C in [0,
c0]); inside_fraction (exact share of the solute between x_min and x_max), disk_inside
(>= 1 - 1e-9: the mass drift must then be ~0), exact_applies_c (Du = 0, or the exact
tracer still inside to 1e-6: the solution has no open ends). A flow towards -x (u < 0)
is judged in the mirror about x0: "largest x" then reads "smallest x", positions stay in
the scene's x, errors signed along the flow; ``direction`` records +1 or -1.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .disk import fraction_between, leading_edge, walled_disk_concentration, \
    walled_leading_edge
from .detect import facts
from .judge_normal import (NORMAL_FLOW_TABLE, NormalFlowParams, at_normal_velocity,
                           normal_flow_from_scene, normal_flow_metrics, normal_flow_summary,
                           normal_velocity)
from .judge_plane import constant, plane_y
from .mirror import mirrored_run, unmirror_positions
from .registry import ExactSolution, ParameterError, ReportSpec, Table, register, shared_getters

__all__ = ["Disk", "disk_parameters", "DEFAULT_THRESHOLD"]

#: default leading-edge threshold (kg/m3): half the disk's value, the middle of whatever
#: smearing a grid adds; the paper gives none
DEFAULT_THRESHOLD = 0.5
#: the exact tracer counts as inside the channel above this share
INSIDE = 1.0 - 1e-9
APPLIES = 1.0 - 1e-6


def _num(**kw):
    return Field(default=None, allow_inf_nan=False, **kw)


class DiskParams(NormalFlowParams):
    tracer: Optional[str] = None
    u: Optional[float] = _num()
    Du: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    x0: Optional[float] = _num()
    y0: Optional[float] = _num()
    radius: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    c0: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    y_min: Optional[float] = _num()
    y_max: Optional[float] = _num()
    threshold: float = Field(default=DEFAULT_THRESHOLD, gt=0, allow_inf_nan=False)
    paper_times: Optional[list[float]] = None
    paper_leading_edge: Optional[list[float]] = None
    image_tol: float = Field(default=1e-13, gt=0, lt=1e-3)


def disk_parameters(scene, name: str, solution: str = "disk") -> dict:
    """``x0, y0, radius, c0`` of tracer ``name``'s one initial region: the centre and half
    side of its square ``x``, ``y`` box, and its value at the centre."""
    from ..scenario.series import evaluate

    tr = scene.tracer[name]
    if len(tr.initial) != 1 or tr.initial[0].y is None:
        raise ParameterError("x0", f"tracer {name!r} has not one initial region with x and y "
                             "ranges; give x0, y0, radius and c0", solution)
    r = tr.initial[0]
    wx, wy = r.x[1] - r.x[0], r.y[1] - r.y[0]
    if abs(wx - wy) > 1e-9 * max(wx, wy):
        raise ParameterError("radius", f"tracer {name!r}'s region is not a square box around "
                             "a disk; give x0, y0, radius", solution)
    x0, y0 = 0.5 * (r.x[0] + r.x[1]), 0.5 * (r.y[0] + r.y[1])
    c0 = float(np.asarray(evaluate(r.value, np.array([x0]), np.array([y0])), float).ravel()[0])
    return {"x0": x0, "y0": y0, "radius": 0.5 * wx, "c0": c0}


def _edge_from_right(x, c, thr) -> float:
    idx = np.nonzero(c >= thr)[0]
    if idx.size == 0:
        return math.nan
    j = int(idx[-1])
    if j + 1 < x.size and c[j] > c[j + 1]:
        return float(x[j] + (c[j] - thr) / (c[j] - c[j + 1]) * (x[j + 1] - x[j]))
    return float(x[j])


def _paper_edge(p, t) -> float:
    ts, xs = p.paper_times, p.paper_leading_edge
    if not ts or not xs:
        return math.nan
    for tp, xp in zip(ts, xs):
        if abs(tp - t) <= 1e-9 * max(1.0, abs(t)):
            return float(xp)
    return math.nan


@register
class Disk(ExactSolution):
    """The disk of tracer in the normal flow between side walls (paper case 3)."""

    name = "disk"
    title = "disk in normal flow, side walls by images"
    dims = (2,)
    Params = DiskParams
    report = ReportSpec(
        tables=(Table("Leading edge: simulated, exact (walls by images) and the paper's",
                      ("t", "dx", "threshold", "leading_edge_exact", "leading_edge_free",
                       "leading_edge_particles", "le_err_particles", "le_err_particles_dx",
                       "leading_edge_grid", "le_err_grid", "le_err_grid_dx",
                       "leading_edge_paper", "le_exact_minus_paper",
                       "le_particles_minus_paper"),
                      "Leading edge: largest x with C >= threshold (the paper gives no "
                      "threshold). Exact: the disk carried at u and diffused with Du, walls by "
                      "images; free: without walls. Where exact and paper differ by more than "
                      "a particle spacing the paper's numbers do not follow from the stated "
                      "set-up at this threshold."),
                Table("Concentration and mass", ("t", "dx", "l1_c", "l2_c", "linf_c",
                                                 "c_min", "c_max", "c_min_grid", "c_max_grid",
                                                 "c_in_range", "mass_drift",
                                                 "inside_fraction", "disk_inside",
                                                 "exact_applies_c"),
                      "C norms on the whole grid (dry = 0) against the walled exact; the mass "
                      "must be conserved while disk_inside (the exact tracer all between the "
                      "open ends)."),
                NORMAL_FLOW_TABLE),
        summary=lambda r, f: (
            f"leading edge (C >= {f(r.get('threshold'), 'g')}): particles "
            f"{f(r.get('leading_edge_particles'), '.5g')} m, grid "
            f"{f(r.get('leading_edge_grid'), '.5g')} m, exact {f(r.get('leading_edge_exact'), '.5g')}"
            f" m (error {f(r.get('le_err_particles_dx'))} dx), paper "
            f"{f(r.get('leading_edge_paper'), '.5g')} m; L1 C = {f(r.get('l1_c'))}"
            + ("" if r.get("exact_applies_c", True) else " (exact left the channel: a guide)")
            + f"; mass drift {f(r.get('mass_drift'))} (inside: "
            f"{'yes' if r.get('disk_inside') else 'no'}); C in [{f(r.get('c_min'), '.4g')}, "
            f"{f(r.get('c_max'), '.4g')}]; " + normal_flow_summary(r, f)),
        sweep_columns=("le_err_particles_dx", "le_err_grid_dx"),
        caption="Centre line y = y0; black: the normal flow and the walled exact C.",
        overlays=(("leading_edge_exact", "k"), ("leading_edge_particles", "C1"),
                  ("leading_edge_paper", "C3")))

    def detect(self, scene):
        """Case 3's setting: a tracer in a uniform stream at its normal velocity down a
        plane bed with friction (``disk_parameters`` then finds the disk)."""
        f = facts(scene)
        if not (f.uniform and f.open and not f.flat and not f.walls_inside and not f.releases
                and f.tracers_varying):
            return False            # a flat bed: advection_diffusion's
        return at_normal_velocity(self, scene)

    def from_scene(self, scene):
        out = normal_flow_from_scene(scene, self.name)
        def tracer():
            if not scene.tracer_names:
                raise ParameterError("tracer", "the scene has no tracer", self.name)
            return scene.tracer_names[0]

        def u():
            side = "right" if scene.domain.right == "inflow" else "left"
            bnd = getattr(scene.boundary, side, None)
            v = constant(getattr(bnd, "velocity", None)) if bnd is not None else None
            if v is None and len(scene.water) == 1:
                v = constant(scene.water[0].velocity)
            if v is None:
                raise ParameterError("u", "no constant inflow or water velocity; give u",
                                     self.name)
            return v

        out.update(shared_getters(lambda: disk_parameters(scene, tracer(), self.name),
                                  ("x0", "y0", "radius", "c0")))
        out.update(tracer=tracer, u=u, Du=lambda: float(scene.tracer[tracer()].Du),
                   y_min=lambda: plane_y(scene, "y_min", self.name)[0],
                   y_max=lambda: plane_y(scene, "y_max", self.name)[1])
        return out

    def _kw(self, p):
        return dict(x0=p.x0, y0=p.y0, radius=p.radius, c0=p.c0)

    def concentration(self, p, x, y, t):
        return walled_disk_concentration(x, y, t, p.u, p.Du, p.y_min, p.y_max,
                                         tol=p.image_tol, **self._kw(p))

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        c = None if tracer is None else self.concentration(p, x, np.full(x.shape, p.y0), t)
        return np.full(x.shape, p.depth), np.full(x.shape, normal_velocity(p)), c

    def metrics(self, rec, run, i, t, p):
        """Judged in the frame where the flow runs towards +x: a flow towards -x (u < 0)
        is mirrored about the disk's x0 (``exact.mirror``), its positions mapped back (the
        leading edge is then the smallest x with C >= threshold)."""
        if p.u >= 0.0:
            self._metrics(rec, run, i, t, p)
            rec["direction"] = 1
            return
        x0 = p.x0
        pe = p.paper_leading_edge
        q = p.model_copy(update={
            "u": -p.u, "slope": -p.slope, "x_min": 2.0 * x0 - p.x_max,
            "x_max": 2.0 * x0 - p.x_min,
            "paper_leading_edge": None if pe is None else [2.0 * x0 - v for v in pe]})
        self._metrics(rec, mirrored_run(run, x0), i, t, q)
        unmirror_positions(rec, x0, tuple(f"leading_edge_{k}" for k in (
            "exact", "free", "particles", "grid", "paper")), (("reach_lo", "reach_hi"),))
        rec["slope"], rec["u_normal"] = p.slope, -rec["u_normal"]
        rec["direction"] = -1

    def _metrics(self, rec, run, i, t, p):
        from ..compare.fields2d import centre_line
        from ..compare.norms import norms, put

        normal_flow_metrics(rec, run, i, p)
        name = p.tracer
        thr = p.threshold
        dx = rec["dx"]
        rec["threshold"] = thr
        rec["leading_edge_exact"] = walled_leading_edge(t, p.u, p.Du, thr, p.y_min, p.y_max,
                                                        tol=p.image_tol, **self._kw(p))
        rec["leading_edge_free"] = leading_edge(t, p.u, p.Du, thr, **self._kw(p))
        cp = run.particles.get(name)
        if cp is not None:
            xp = run.particles["x"][:, i]
            seen = np.isfinite(xp) & (np.nan_to_num(cp[:, i], nan=-1.0) >= thr)
            rec["leading_edge_particles"] = float(np.max(xp[seen])) if seen.any() else math.nan
        cg = run.grid.get(name)
        xg, yg = run.grid["x"], run.grid["y"]
        if cg is not None:
            line = centre_line(cg[i], yg, p.y0, dry_zero=True)
            rec["leading_edge_grid"] = _edge_from_right(xg, line, thr)
            X, Y = np.meshgrid(xg, yg)
            ce = self.concentration(p, X, Y, t)
            put(rec, "c", norms(cg[i], ce))
            rec["c_min_grid"] = float(np.nanmin(cg[i])) if np.isfinite(cg[i]).any() else math.nan
            rec["c_max_grid"] = float(np.nanmax(cg[i])) if np.isfinite(cg[i]).any() else math.nan
        exact = rec["leading_edge_exact"]
        for k in ("grid", "particles"):
            v = rec.get(f"leading_edge_{k}", math.nan)
            rec[f"le_err_{k}"] = v - exact
            rec[f"le_err_{k}_dx"] = (v - exact) / dx
        paper = _paper_edge(p, t)
        rec["leading_edge_paper"] = paper
        rec["le_exact_minus_paper"] = exact - paper
        rec["le_particles_minus_paper"] = rec.get("leading_edge_particles", math.nan) - paper
        cmin = rec.get(f"c_min_{name}", math.nan)
        cmax = rec.get(f"c_max_{name}", math.nan)
        rec["c_in_range"] = bool(cmin >= 0.0 and cmax <= p.c0)
        frac = fraction_between(p.x_min, p.x_max, t, p.u, p.Du, p.x0, p.radius)
        rec["inside_fraction"] = frac
        rec["disk_inside"] = bool(frac >= INSIDE)
        rec["exact_applies_c"] = bool(p.Du == 0.0 or frac >= APPLIES)

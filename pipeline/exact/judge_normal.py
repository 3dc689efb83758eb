"""The normal flow with Manning friction on a slope in the plane (``normal_flow``, paper
case 3's flow): uniform depth d and velocity u_normal = d^(2/3) S^(1/2) / n along x.

normal_flow record fields: depth, slope, manning, u_normal, reach_lo, reach_hi (the judged
reach: ``margin`` clear of both open ends), band; h_dev_grid = max |h / d - 1|, u_dev_grid =
max |u / u_normal - 1|, v_dev_grid = max |v| / u_normal over the reach on the grid (dry =
0), the same at the particles (``_particles``), uniform (all six <= band), the h/u norms
over the reach.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .detect import facts
from .judge_plane import _num, _pos, constant, plane_y
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["NormalFlow", "NORMAL_FLOW_BAND", "NORMAL_FLOW_MARGIN", "NORMAL_FLOW_TABLE",
           "NormalFlowParams", "normal_flow_from_scene", "normal_flow_metrics",
           "normal_flow_summary", "normal_velocity", "bed_slope"]

#: default relative band of the normal flow's uniformity (depth and velocity)
NORMAL_FLOW_BAND = 0.01
#: default fraction of the channel length kept clear of each open end
NORMAL_FLOW_MARGIN = 0.1


class NormalFlowParams(Parameters):
    depth: Optional[float] = _pos()
    #: S = -db/dx: > 0 the flow runs towards +x, < 0 towards -x
    slope: Optional[float] = _num()
    manning: Optional[float] = _pos()
    margin: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    band: float = Field(default=NORMAL_FLOW_BAND, gt=0, allow_inf_nan=False)
    x_min: Optional[float] = _num()
    x_max: Optional[float] = _num()


def bed_slope(scene, solution: str = "normal_flow") -> float:
    """S = -db/dx of a plane bed falling along x (either way) and, in the plane, level
    across (else :class:`ParameterError` on ``slope``)."""
    from ..scenario.series import evaluate

    a, b = (float(v) for v in scene.domain.x)
    xs = np.linspace(a, b, 65)
    if getattr(scene, "ndim", 1) == 2:
        ya, yb = plane_y(scene, "slope", solution)
        rows = [np.asarray(evaluate(scene.bed.elevation, xs, np.full_like(xs, yv)), float)
                * np.ones_like(xs) for yv in np.linspace(ya, yb, 5)]
    else:
        rows = [np.asarray(evaluate(scene.bed.elevation, xs), float) * np.ones_like(xs)]
    z = np.array(rows)
    slope = -np.polyfit(xs, z[0], 1)[0]
    resid = np.max(np.abs(z - (z[0, 0] - slope * (xs - xs[0]))))
    scale = max(1.0, abs(slope) * (b - a))
    if slope == 0.0 or resid > 1e-9 * scale:
        raise ParameterError("slope", "the bed is not a plane falling along x (and level "
                             "across); give slope", solution)
    return float(slope)


def normal_flow_from_scene(scene, solution: str) -> dict:
    def manning():
        v = constant(scene.bed.manning_n)
        if v is None or v <= 0:
            raise ParameterError("manning", "bed.manning_n is not one positive number; give "
                                 "manning", solution)
        return v

    def depth():
        # the outflow's depth (downstream: right where the bed falls along +x, else left)
        side = "right" if scene.domain.right == "outflow" or scene.domain.left != "outflow" \
            else "left"
        bnd = getattr(scene.boundary, side, None)
        v = constant(getattr(bnd, "depth", None)) if bnd is not None else None
        if v is None and len(scene.water) == 1 and scene.water[0].depth is not None:
            v = constant(scene.water[0].depth)
        if v is None or v <= 0:
            raise ParameterError("depth", f"neither boundary.{side}.depth nor the water region "
                                 "gives one depth; give depth", solution)
        return v

    def margin():
        return NORMAL_FLOW_MARGIN * (float(scene.domain.x[1]) - float(scene.domain.x[0]))

    return {"slope": lambda: bed_slope(scene, solution), "manning": manning, "depth": depth,
            "margin": margin, "x_min": lambda: float(scene.domain.x[0]),
            "x_max": lambda: float(scene.domain.x[1])}


def at_normal_velocity(sol, scene) -> bool:
    """Whether a scene's uniform initial velocity along x is the normal velocity of its
    bed, roughness and depth (``sol`` a normal-flow solution), within NORMAL_FLOW_BAND."""
    from ..scenario import initial_water

    a, b = (float(v) for v in scene.domain.x)
    xs = np.array([0.5 * (a + b)])
    ys = None if getattr(scene, "ndim", 1) == 1 else np.array([0.5 * sum(map(float, scene.domain.y))])
    vel = np.asarray(initial_water(scene, xs, ys)[1], float).reshape(-1)
    un = normal_velocity(sol.resolve(scene))
    return un != 0.0 and abs(vel[0] / un - 1.0) <= NORMAL_FLOW_BAND


def normal_velocity(p) -> float:
    """u = d^(2/3) |S|^(1/2) / n, signed as the slope (down the bed)."""
    return math.copysign(p.depth ** (2.0 / 3.0) * math.sqrt(abs(p.slope)) / p.manning, p.slope)


def _dev(sim, ref):
    return float(np.max(np.abs(np.nan_to_num(sim, nan=0.0) / ref - 1.0))) if np.size(sim) \
        else math.nan


def normal_flow_metrics(rec, run, i, p) -> None:
    """The normal_flow record fields (module docstring) of output ``i``."""
    from ..compare.norms import norms, put

    un = normal_velocity(p)
    lo, hi = p.x_min + p.margin, p.x_max - p.margin
    xg = run.grid["x"]
    reach = (xg >= lo) & (xg <= hi)
    hg, ug = run.grid["h"][i][..., reach], run.grid["u"][i][..., reach]
    rec.update(depth=p.depth, slope=p.slope, manning=p.manning, u_normal=un, reach_lo=lo,
               reach_hi=hi, band=p.band)
    rec["h_dev_grid"] = _dev(hg, p.depth)
    rec["u_dev_grid"] = _dev(ug, un)
    vg = run.grid.get("v")
    rec["v_dev_grid"] = float(np.max(np.abs(np.nan_to_num(vg[i][..., reach])))) / abs(un) \
        if vg is not None else math.nan
    part = run.particles
    xp = part["x"][:, i]
    sel = np.isfinite(xp) & (xp >= lo) & (xp <= hi)
    rec["h_dev_particles"] = _dev(part["h"][sel, i], p.depth)
    rec["u_dev_particles"] = _dev(part["u"][sel, i], un)
    rec["v_dev_particles"] = float(np.max(np.abs(np.nan_to_num(part["v"][sel, i])))) / abs(un) \
        if "v" in part and sel.any() else math.nan
    devs = [rec[f"{q}_dev_{w}"] for q in ("huv" if run.ndim == 2 else "hu")
            for w in ("grid", "particles")]
    rec["uniform"] = bool(all(np.isfinite(d) and d <= p.band for d in devs))
    put(rec, "h", norms(hg.ravel(), np.full(hg.size, p.depth)))
    put(rec, "u", norms(ug.ravel(), np.full(ug.size, un)))


NORMAL_FLOW_TABLE = Table(
    "Normal flow: uniform depth and velocity away from the open ends",
    ("t", "dx", "depth", "u_normal", "reach_lo", "reach_hi", "band", "h_dev_grid",
     "u_dev_grid", "v_dev_grid", "h_dev_particles", "u_dev_particles", "v_dev_particles",
     "uniform"),
    "u_normal = d^(2/3) S^(1/2) / n (Manning); *_dev = max |h/d - 1|, max |u/u_normal - 1|, "
    "max |v|/u_normal over reach_lo..reach_hi (margin clear of each open end) on the grid "
    "(dry = 0) and at the particles; uniform: all within band.")


def normal_flow_summary(r, f) -> str:
    return (f"normal flow d = {f(r.get('depth'), '.4g')} m, u = {f(r.get('u_normal'), '.4g')} "
            f"m/s: depth within {f(r.get('h_dev_grid'))} (grid) / "
            f"{f(r.get('h_dev_particles'))} (particles), velocity within "
            f"{f(r.get('u_dev_grid'))} / {f(r.get('u_dev_particles'))} over "
            f"[{f(r.get('reach_lo'), '.4g')}, {f(r.get('reach_hi'), '.4g')}] m (band "
            f"{f(r.get('band'))}: {'uniform' if r.get('uniform') else 'NOT uniform'})")


@register
class NormalFlow(ExactSolution):
    """Uniform flow on a slope with Manning friction: h = d, u = d^(2/3) S^(1/2) / n."""

    name = "normal_flow"
    title = "normal flow (Manning)"
    dims = (1, 2)
    Params = NormalFlowParams
    report = ReportSpec(tables=(NORMAL_FLOW_TABLE,), summary=normal_flow_summary,
                        sweep_columns=("h_dev_grid", "u_dev_grid"),
                        caption="Centre line; black: the normal depth and velocity.")

    def from_scene(self, scene):
        return normal_flow_from_scene(scene, self.name)

    def detect(self, scene):
        """A uniform stream at its normal velocity (within NORMAL_FLOW_BAND) down a plane
        bed with friction, between open sections; no tracer that varies (the disk's)."""
        f = facts(scene)
        if not (f.uniform and f.open and not f.flat and not f.walls_inside and not f.releases
                and not f.tracers_varying):
            return False
        return at_normal_velocity(self, scene)

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        return np.full(x.shape, p.depth), np.full(x.shape, normal_velocity(p)), None

    def metrics(self, rec, run, i, t, p):
        normal_flow_metrics(rec, run, i, p)

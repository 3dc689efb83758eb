"""The wet-bed dam break in a 2D channel judged along its centre line (``stoker_2d``): water
deep on one side of a dam across the whole width, shallower on the other, walls (or the
box) along the sides. Free-slip side walls are symmetry planes of the 1D flow, so along
the centre line the exact state is Stoker's until a wave reflected from an end arrives:
the rarefaction head meets the wall behind the deep water at ``(x0 - x_wall) / c_L`` and
the shock the far end at ``(x_end - x0) / s`` (``t_valid``, the lesser; records after it
have ``exact_valid`` False and no norms).

The judging is Stoker's own (``judge_dambreak.Stoker``: middle state, shock, contact,
reach, either direction) applied to the centre line: the grid's row at ``y_centre`` and
the particles within ``CENTRE_BAND_DX`` spacings of it (:func:`centre_line_run`). Record
fields: those of ``stoker`` plus y_centre, t_valid, exact_valid and linf_v_centre (max |v|
on the centre line: 0 by symmetry). ``riemann_2d`` does the same with the line's
``riemann`` judge (moving states).
"""
from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from .dambreak import stoker_state
from .detect import at_rest_states
from .judge_dambreak import Stoker, StokerParams, dambreak_parameters
from .judge_plane import CENTRE_BAND_DX, _centre
from .judge_riemann import Riemann, RiemannParams
from .mirror import runs_left, swapped
from .registry import ReportSpec, Table, register
from .transpose import AlongEitherAxis

__all__ = ["Stoker2D", "Riemann2D", "centre_line_run", "stoker_2d_valid_until"]


def centre_line_run(run, yc: float, half_width: float):
    """A line run made of a plane run's centre line: each grid field's row at ``yc``
    (``fields2d.centre_line``) and the particles within ``half_width`` of it (the others
    NaN), so a judge of a line can read it."""
    from ..compare.fields2d import centre_line, near_line
    from ..compare.runs import Run

    yg = run.grid["y"]
    grid = {"x": run.grid["x"]}
    for k, v in run.grid.items():
        if k not in ("x", "y") and np.ndim(v) == 3:
            grid[k] = np.stack([centre_line(v[i], yg, yc) for i in range(v.shape[0])])
    yp = run.particles["y"]
    keep = near_line(yp, yc, half_width)
    particles = {k: (np.where(keep, v, np.nan) if np.shape(v) == np.shape(yp) else v)
                 for k, v in run.particles.items() if k != "y"}
    return Run(run.path, run.summary, run.times, grid, particles,
               getattr(run, "_wall_time", None))


class Stoker2DParams(StokerParams):
    x_wall: Optional[float] = Field(default=None, allow_inf_nan=False)
    x_end: Optional[float] = Field(default=None, allow_inf_nan=False)
    y_centre: Optional[float] = Field(default=None, allow_inf_nan=False)
    t_valid: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    #: the channel's axis: "y" judged in the transposed frame (``exact.transpose``)
    axis: Optional[Literal["x", "y"]] = None


def stoker_2d_valid_until(p) -> float:
    """The last time the centre line is Stoker's (module docstring)."""
    if p.t_valid is not None:
        return p.t_valid
    q = swapped(p) if runs_left(p) else p
    st = stoker_state(q.h_left, q.h_right, q.g)
    behind, ahead = (p.x_end, p.x_wall) if runs_left(p) else (p.x_wall, p.x_end)
    return float(min(abs(p.x0 - behind) / -st["head_speed"],
                     abs(ahead - p.x0) / st["shock_speed"]))


class _OnCentreLine:
    """A line judge applied to a plane run's centre line (:func:`centre_line_run`, made once
    per run and kept on it)."""

    def _line(self, run, p, dx):
        line = getattr(run, "_centre_line", None)
        if line is None:
            line = run._centre_line = centre_line_run(run, p.y_centre, CENTRE_BAND_DX * dx)
        return line


@register
class Stoker2D(AlongEitherAxis, _OnCentreLine, Stoker):
    """Wet-bed dam break across a 2D channel: Stoker along the centre line."""

    name = "stoker_2d"
    title = "Stoker along the centre line (2D)"
    dims = (2,)
    Params = Stoker2DParams
    report = ReportSpec(
        tables=(Table("Centre line against Stoker", (
            "t", "dx", "t_valid", "exact_valid", "l1_h", "l1_u", "h_m_exact", "h_m",
            "h_m_rel_err", "shock_exact", "shock_x", "shock_err_dx", "contact_exact",
            "contact_x", "contact_err_dx", "linf_v_centre"),
            "The grid's centre line and the particles within 2 dx of it, judged as the "
            "line's Stoker dam break (docs/exact_solutions.md) until t_valid."),),
        summary=Stoker.report.summary, peers=None,
        caption="Centre line y = y_centre; dotted verticals: exact shock and contact.")

    def from_scene(self, scene):
        out = super().from_scene(scene)
        a, b = (float(v) for v in scene.domain.x)
        out.update(x_wall=lambda: a, x_end=lambda: b,
                   y_centre=lambda: _centre(scene, self.name))
        return out

    def detect_along_x(self, scene):
        """Water at rest across a 2D channel, both sides of the dam wet (dry: ritter_2d)."""
        if getattr(scene, "ndim", 1) != 2 or not at_rest_states(scene):
            return False
        p = dambreak_parameters(scene)
        return p["h_left"] > 0.0 and p["h_right"] > 0.0 and p["h_left"] != p["h_right"]

    def metrics_along_x(self, rec, run, i, t, p):
        from ..compare.fields2d import centre_line

        yc = p.y_centre
        t_valid = stoker_2d_valid_until(p)
        valid = t <= t_valid * (1 + 1e-12)
        Stoker.metrics(self, rec, self._line(run, p, rec["dx"]), i, t, p)   # the line's
        rec.update(y_centre=yc, t_valid=t_valid, exact_valid=valid)
        vg = run.grid.get("v")
        rec["linf_v_centre"] = float(np.nanmax(np.abs(centre_line(vg[i], run.grid["y"], yc)))) \
            if vg is not None and np.isfinite(vg[i]).any() else math.nan
        if not valid:
            for k in [k for k in rec if k.startswith(("l1_", "l2_", "linf_")) and
                      k != "linf_v_centre"]:
                rec[k] = math.nan


class Riemann2DParams(RiemannParams):
    y_centre: Optional[float] = Field(default=None, allow_inf_nan=False)
    axis: Optional[Literal["x", "y"]] = None


@register
class Riemann2D(AlongEitherAxis, _OnCentreLine, Riemann):
    """Any Riemann problem across a 2D channel (moving states): the line's ``riemann``
    judge on the centre line, as ``stoker_2d`` does for Stoker's, with its validity time
    (``judge_riemann.riemann_valid_until``: the domain's ends)."""

    name = "riemann_2d"
    title = "Riemann problem along the centre line (2D)"
    dims = (2,)
    Params = Riemann2DParams

    def from_scene(self, scene):
        out = super().from_scene(scene)
        out["y_centre"] = lambda: _centre(scene, self.name)
        return out

    def detect_along_x(self, scene):
        return Riemann.detect(self, scene)

    def metrics_along_x(self, rec, run, i, t, p):
        Riemann.metrics(self, rec, self._line(run, p, rec["dx"]), i, t, p)
        rec["y_centre"] = p.y_centre

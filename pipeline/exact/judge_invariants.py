"""A flow with no exact solution judged by what must hold anyway (``invariants``; paper case
6, the dam break over a conical mound): water volume and solute mass conserved, C within
[0, its initial maximum], depth positive, the fields symmetric about the centre line
``y = y_centre`` where the scene is, and depth converging under refinement (the sweep
page's differences between successive resolutions,
:func:`pipeline.compare.fields2d.successive_differences`).

Record fields (besides the common volume_drift, mass_drift, c_min, c_max, h_min):
y_centre; symmetry_h = max |h(x, y) - h(x, 2 y_centre - y)| on the grid (m, dry = 0),
symmetry_u (the same for u), symmetry_v = max |v(x, y) + v(x, mirror)| (v is odd),
symmetry_c (first tracer), symmetry_until, symmetry_judged (t <= symmetry_until: the
symmetry is asserted there only, since a symmetric start is broken by round-off growing in
the wave field); c_max_initial, c_in_range (every tracer within [-c_tol, c_max_initial +
c_tol] at the particles), h_min_grid, positive (h >= 0 at particles and grid, C >= -c_tol).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field

from .detect import mirror_symmetric
from .judge_plane import plane_y
from .registry import ExactSolution, Parameters, ReportSpec, Table, register

__all__ = ["Invariants", "SYMMETRY_UNTIL"]

#: default time (s) up to which the symmetry is judged
SYMMETRY_UNTIL = 2.0


class InvariantsParams(Parameters):
    y_centre: Optional[float] = Field(default=None, allow_inf_nan=False)
    symmetry_until: float = Field(default=SYMMETRY_UNTIL, ge=0, allow_inf_nan=False)
    c_max_initial: Optional[float] = Field(default=None, allow_inf_nan=False)
    c_tol: float = Field(default=1e-12, ge=0, allow_inf_nan=False)


def _summary(r, f) -> str:
    sym = (f"symmetry max |h - h_mirror| {f(r.get('symmetry_h'))} m"
           + (f" (judged up to {f(r.get('symmetry_until'), 'g')} s)" if r.get("symmetry_judged")
              else f" (past {f(r.get('symmetry_until'), 'g')} s: not judged)"))
    return (f"volume drift {f(r.get('volume_drift'))}, solute mass drift "
            f"{f(r.get('mass_drift'))}; C in [{f(r.get('c_min'), '.4g')}, "
            f"{f(r.get('c_max'), '.4g')}] (within [0, {f(r.get('c_max_initial'), '.4g')}]: "
            f"{'yes' if r.get('c_in_range') else 'NO'}); {sym}; min depth particles "
            f"{f(r.get('h_min'))} m, grid {f(r.get('h_min_grid'))} m")


@register
class Invariants(ExactSolution):
    """No exact solution: conservation, bounds, positivity, symmetry, self-convergence."""

    name = "invariants"
    title = "invariants (no exact solution)"
    dims = (2,)
    Params = InvariantsParams
    report = ReportSpec(
        tables=(Table("Invariants: conservation, bounds, positivity, symmetry",
                      ("t", "dx", "volume_drift", "mass_drift", "c_min", "c_max",
                       "c_max_initial", "c_in_range", "h_min", "h_min_grid", "positive",
                       "symmetry_h", "symmetry_u", "symmetry_v", "symmetry_c",
                       "symmetry_judged"),
                      "symmetry_*: max over the grid of |f(x, y) - f(x, 2 y_centre - y)| "
                      "(v: |v + v_mirror|), dry = 0; judged up to symmetry_until. The sweep "
                      "page has the differences of depth between successive resolutions."),),
        notes={"symmetry_h, symmetry_u, symmetry_v, symmetry_c":
               "mirror differences about y = y_centre on the grid (m, m/s, kg/m³)",
               "c_in_range": "every particle's C within [0, the initial maximum] (to c_tol)",
               "positive": "depth >= 0 at particles and grid, C >= 0"},
        sweep_quantities=lambda applies: [], sweep_sets=lambda applies: {},
        sweep_columns=("volume_drift", "symmetry_h", "h_min_grid"),
        self_convergence=("h", "tracer"), summary=_summary,
        caption="Centre line y = y_centre (no exact solution to draw).")

    fallback = True

    def detect(self, scene):
        """A 2D scene whose initial state (depth, bed, roughness, tracers; v odd) is
        symmetric about its centre line y = y_centre: what must then hold is judged."""
        return mirror_symmetric(scene)

    def from_scene(self, scene):
        def centre():
            a, b = plane_y(scene, "y_centre", self.name)
            return 0.5 * (a + b)
        return {"y_centre": centre}

    def profiles(self, p, x, t, tracer=None):
        raise NotImplementedError("invariants: no exact profiles")

    def metrics(self, rec, run, i, t, p):
        from ..compare.fields2d import mirror_difference

        yc = p.y_centre
        grid, part = run.grid, run.particles
        yg = grid["y"]
        rec["y_centre"] = yc
        rec["symmetry_until"] = p.symmetry_until
        rec["symmetry_judged"] = bool(t <= p.symmetry_until * (1 + 1e-12))
        for var in ("h", "u"):
            rec[f"symmetry_{var}"] = mirror_difference(grid[var][i], yg, yc) if var in grid \
                else math.nan
        rec["symmetry_v"] = mirror_difference(grid["v"][i], yg, yc, odd=True) if "v" in grid \
            else math.nan
        hg = grid["h"][i]
        rec["h_min_grid"] = float(np.nanmin(hg)) if np.isfinite(hg).any() else math.nan
        ok_range, c_ok = True, True
        first = True
        for name in run.tracer_names:
            c = part.get(name)
            cmax0 = p.c_max_initial
            if cmax0 is None:
                cmax0 = float(np.nanmax(c[:, 0])) if c is not None and np.isfinite(c[:, 0]).any() \
                    else math.nan
            cmin, cmax = rec.get(f"c_min_{name}", math.nan), rec.get(f"c_max_{name}", math.nan)
            inr = bool(cmin >= -p.c_tol and cmax <= cmax0 + p.c_tol)
            rec[f"c_max_initial_{name}"] = cmax0
            rec[f"c_in_range_{name}"] = inr
            sym = mirror_difference(grid[name][i], yg, yc) if name in grid else math.nan
            rec[f"symmetry_c_{name}"] = sym
            ok_range = ok_range and inr
            c_ok = c_ok and bool(cmin >= -p.c_tol)
            if first:
                rec["c_max_initial"], rec["symmetry_c"] = cmax0, sym
                first = False
        rec["c_in_range"] = ok_range
        hmin = rec.get("h_min", math.nan)
        rec["positive"] = bool(hmin >= 0.0 and not rec["h_min_grid"] < 0.0 and c_ok)

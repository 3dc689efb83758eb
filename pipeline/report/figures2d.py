"""Report figures of runs in the plane (Agg canvas): maps of depth and of each tracer at
the output times, and the centre-line profiles against the exact solution."""
from __future__ import annotations

import math
import pathlib

import numpy as np
from matplotlib.figure import Figure

from ..compare import load_run
from ..compare.fields2d import centre_line, near_line
from ..exact import registry
from .figures import overlay_positions, save

__all__ = ["map_figures", "centreline_figure", "LABELS"]

#: colour-bar / axis label of a grid variable (tracers: concentration)
LABELS = {"h": "depth h (m)", "u": "velocity u (m/s)", "v": "velocity v (m/s)",
          "eta": "free surface eta (m)", "b": "bed b (m)"}


def _label(var: str) -> str:
    return LABELS.get(var, f"concentration {var} (kg/m³)")


def map_figures(run_dir, base, title: str = "", variables=None) -> list[pathlib.Path]:
    """One figure per variable (depth, then each tracer; or ``variables``): a map per
    output time on one colour scale, axes x and y in m at equal aspect, dry points blank.
    Written to ``<base>_<var>.png``; returns the paths."""
    run = load_run(run_dir)
    x, y = run.grid["x"], run.grid["y"]
    names = variables or ["h"] + [n for n in run.tracer_names if n in run.grid]
    width, height = float(x[-1] - x[0]) or 1.0, float(y[-1] - y[0]) or 1.0
    n = len(run.times)
    ncols = min(n, 2 if width / height >= 2.5 else 3)
    nrows = math.ceil(n / ncols)
    paths = []
    for var in names:
        data = run.grid[var]
        finite = data[np.isfinite(data)]
        vmin = float(finite.min()) if finite.size else 0.0
        vmax = float(finite.max()) if finite.size else 1.0
        if vmax <= vmin:
            vmax = vmin + 1.0
        panel_w = 11.0 / ncols
        fig = Figure(figsize=(11.0, nrows * (panel_w * height / width + 0.9) + 0.8))
        axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
        mesh = None
        for k, ax in enumerate(axes):
            if k >= n:
                ax.set_visible(False)
                continue
            mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(data[k]), shading="nearest",
                                 vmin=vmin, vmax=vmax, cmap="viridis")
            ax.set_aspect("equal")
            ax.set_title(f"t = {run.times[k]:g} s", fontsize=9)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
        if mesh is not None:
            fig.colorbar(mesh, ax=list(axes[:n]), label=_label(var), shrink=0.9)
        fig.suptitle(f"{title}: {_label(var)}" if title else _label(var))
        paths.append(save(fig, f"{base}_{var}.png"))
    return paths


def _line_y(params, run) -> float:
    for key in ("y0", "y_centre", "y_line"):
        v = getattr(params, key, None) if params is not None else None
        if v is not None:
            return float(v)
    y = run.grid["y"]
    return 0.5 * float(y[0] + y[-1])


def centreline_figure(run_dir, t: float, exact, record, path, title: str = "",
                      given=None) -> pathlib.Path:
    """Depth, velocity u and (first tracer) C along the centre line at time ``t``: the
    grid's line, the particles within 2 dx of it, and the exact solution's centre line
    (:meth:`~pipeline.exact.registry.ExactSolution.centreline`) where it has one, with the
    record positions the solution marks as dotted verticals."""
    run = load_run(run_dir)
    i = int(np.argmin(np.abs(run.times - t)))
    tracer = run.tracer_names[0] if run.tracer_names else None
    sol = registry.get(exact) if exact else None
    spec = sol.report if sol is not None else registry.ReportSpec()
    params = None
    if sol is not None:
        params = sol.resolve(run.scene(), {k: v for k, v in (given or {}).items()
                                           if k in sol.Params.model_fields})
    along_y = getattr(params, "axis", None) == "y"
    if along_y:                 # a channel along y: drawn in its transposed frame
        from ..exact.transpose import transposed_run

        run = transposed_run(run, params.scene)
    yc = _line_y(params, run)
    xg, yg = run.grid["x"], run.grid["y"]
    xe = np.linspace(xg[0], xg[-1], max(2001, xg.size))
    ref = {}
    if sol is not None:
        try:
            he, ue, ce = sol.centreline(params, run, xe, t, tracer=tracer)
            ref = {"h": he, "u": ue, tracer: ce}
        except NotImplementedError:
            ref = {}
    dx = float((record or {}).get("dx") or (xg[1] - xg[0]))
    xp = run.particles["x"][:, i]
    yp = run.particles["y"][:, i] if "y" in run.particles else np.full_like(xp, yc)
    band = near_line(yp, yc, 2.0 * dx)
    rows = ["h", "u"] + ([tracer] if tracer else [])
    fig = Figure(figsize=(9, 2.6 * len(rows) + 0.6))
    axes = np.atleast_1d(fig.subplots(len(rows), 1, sharex=True))
    for ax, var in zip(axes, rows):
        if var in run.grid:
            ax.plot(xg, centre_line(run.grid[var][i], yg, yc), "-", color="C0", lw=1.4,
                    label="SPH on the grid, centre line")
        if var in run.particles:
            ax.plot(xp[band], run.particles[var][band, i], "o", color="C1", ms=2.5, mew=0,
                    alpha=0.8, label=f"SPH particles within {2 * dx:g} m of the line")
        r = ref.get(var)
        if r is not None and np.isfinite(r).any():
            ax.plot(xe, r, "-", color="k", lw=1.0, label=f"exact ({sol.describe()})")
        ax.set_ylabel(_label("v" if along_y and var == "u" else var))
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel(f"y (m), along x = {yc:g} m" if along_y else f"x (m), along y = {yc:g} m")
    overlay_positions(axes, spec, record)
    lab = f"t = {t:g} s, centre line {'x' if along_y else 'y'} = {yc:g} m"
    fig.suptitle(f"{title} — {lab}" if title else lab)
    fig.tight_layout()
    return save(fig, path)

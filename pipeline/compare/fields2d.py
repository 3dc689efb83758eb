"""Fields of a run in the plane: the centre line, the mirror difference about it, fields
moved onto another grid, and self-convergence of a resolution sweep (numpy only).

Grid fields of a 2D run are ``(n_times, n_y, n_x)`` arrays over the coordinates ``x`` and
``y`` (:class:`~pipeline.compare.runs.Run`); NaN is a dry point.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["centre_line", "near_line", "mirror_difference", "to_grid",
           "successive_differences"]


def _rows(y, yc):
    """Indices ``(j0, j1)`` and weight ``w`` of ``yc`` between grid rows (``w`` on j1)."""
    y = np.asarray(y, float)
    if y.size == 1:
        return 0, 0, 0.0
    j1 = int(np.clip(np.searchsorted(y, yc), 1, y.size - 1))
    j0 = j1 - 1
    w = (yc - y[j0]) / (y[j1] - y[j0])
    tol = 1e-9 * max(1.0, abs(y[j1] - y[j0]))
    if abs(yc - y[j0]) <= tol:
        return j0, j0, 0.0
    if abs(yc - y[j1]) <= tol:
        return j1, j1, 0.0
    return j0, j1, float(np.clip(w, 0.0, 1.0))


def centre_line(field2d, y, yc: float, dry_zero: bool = False) -> np.ndarray:
    """The row of a ``(n_y, n_x)`` field at ``y = yc``: the grid row itself where ``yc`` is
    one (to round-off), else linear between the two rows around it. Where one of the two is
    NaN (dry) the other is taken, NaN where both are (``dry_zero``: dry counts as 0)."""
    f = np.asarray(field2d, float)
    j0, j1, w = _rows(y, float(yc))
    a, b = f[j0], f[j1]
    if dry_zero:
        return (1.0 - w) * np.nan_to_num(a, nan=0.0) + w * np.nan_to_num(b, nan=0.0)
    if j0 == j1:
        return a.copy()
    out = (1.0 - w) * a + w * b
    out = np.where(np.isnan(a) & ~np.isnan(b), b, out)
    return np.where(np.isnan(b) & ~np.isnan(a), a, out)


def near_line(yp, yc: float, half_width: float) -> np.ndarray:
    """Mask of particles within ``half_width`` of the line ``y = yc`` (NaN: absent)."""
    yp = np.asarray(yp, float)
    return np.isfinite(yp) & (np.abs(yp - yc) <= half_width)


def mirror_difference(field2d, y, yc: float, odd: bool = False) -> float:
    """``max |f(x, y) - f(x, 2 yc - y)|`` over the grid (dry = 0; ``odd``: ``|f + f_m|``,
    for the velocity across the line): a flip of the rows where the grid is symmetric about
    ``yc``, else ``f`` interpolated linearly in y at the mirrored rows inside the grid."""
    sign = -1.0 if odd else 1.0
    f = np.nan_to_num(np.asarray(field2d, float), nan=0.0)
    y = np.asarray(y, float)
    ym = 2.0 * yc - y
    tol = 1e-9 * max(1.0, float(np.ptp(y)) if y.size > 1 else 1.0)
    if np.allclose(ym[::-1], y, rtol=0.0, atol=tol):
        return float(np.max(np.abs(f - sign * f[::-1]))) if f.size else math.nan
    inside = (ym >= y[0] - tol) & (ym <= y[-1] + tol)
    if not inside.any():
        return math.nan
    fm = np.array([centre_line(f, y, v, dry_zero=True) for v in ym[inside]])
    return float(np.max(np.abs(f[inside] - sign * fm)))


def to_grid(field2d, x, y, xt, yt) -> np.ndarray:
    """A ``(n_y, n_x)`` field on ``(x, y)`` bilinearly at the grid ``(xt, yt)`` (dry = 0;
    points outside the source grid take the nearest edge value)."""
    from scipy.interpolate import RegularGridInterpolator

    f = np.nan_to_num(np.asarray(field2d, float), nan=0.0)
    interp = RegularGridInterpolator((np.asarray(y, float), np.asarray(x, float)), f,
                                     method="linear", bounds_error=False, fill_value=None)
    yy, xx = np.meshgrid(np.clip(yt, y[0], y[-1]), np.clip(xt, x[0], x[-1]), indexing="ij")
    return interp(np.stack([yy.ravel(), xx.ravel()], axis=1)).reshape(yy.shape)


def successive_differences(metrics_df: pd.DataFrame, variable: str = "h",
                           by: tuple[str, ...] = ("case", "t")) -> pd.DataFrame:
    """Self-convergence of a 2D resolution sweep with no exact solution.

    Per ``(case, t)`` group, runs ordered coarse to fine: each run's field and the next
    finer run's are moved onto the coarsest run's grid (:func:`to_grid`) and their
    difference taken, ``diff_l1 = sum|q_k - q_k+1| / sum|q_finest|`` (relative, dry = 0)
    and ``diff_linf = max|q_k - q_k+1|``. ``ratio`` = previous diff_l1 / this diff_l1;
    ``observed_order`` = log(ratio) / log(dx_k-1 / dx_k) (NaN for the first pair): for
    q_k = q + A dx_k^p and a constant refinement ratio it is p. Columns: case, t, dx, dx_next, variable, diff_l1, diff_linf, ratio,
    observed_order."""
    from .runs import load_run

    cols = ["case", "t", "dx", "dx_next", "variable", "diff_l1", "diff_linf", "ratio",
            "observed_order"]
    if metrics_df is None or metrics_df.empty or "run_dir" not in metrics_df:
        return pd.DataFrame(columns=cols)
    cache: dict = {}

    def field(d, t):
        if d not in cache:
            cache[d] = load_run(d)
        run = cache[d]
        if variable not in run.grid or "y" not in run.grid:
            return None
        i = int(np.argmin(np.abs(run.times - float(t))))
        return run.grid["x"], run.grid["y"], run.grid[variable][i]

    rows = []
    for _, grp in metrics_df.groupby(list(by), sort=True):
        grp = grp.sort_values("dx", ascending=False).drop_duplicates("dx")
        if len(grp) < 2:
            continue
        fields = [field(r["run_dir"], r["t"]) for _, r in grp.iterrows()]
        if any(f is None for f in fields):
            continue
        xc, yc = fields[0][0], fields[0][1]
        on = [to_grid(q, x, y, xc, yc) for x, y, q in fields]
        den = float(np.sum(np.abs(on[-1])))
        dxs = grp["dx"].to_numpy(float)
        prev = None
        for k in range(len(on) - 1):
            d = np.abs(on[k] - on[k + 1])
            l1 = float(np.sum(d) / den) if den > 0 else math.nan
            ratio = order = math.nan
            if prev is not None and l1 > 0 and prev[0] > 0:
                ratio = prev[0] / l1
                step = math.log(dxs[k - 1] / dxs[k])
                order = math.log(ratio) / step if step > 0 else math.nan
            r0 = grp.iloc[k]
            rows.append({"case": r0["case"], "t": float(r0["t"]), "dx": float(dxs[k]),
                         "dx_next": float(dxs[k + 1]), "variable": variable, "diff_l1": l1,
                         "diff_linf": float(np.max(d)), "ratio": ratio,
                         "observed_order": order})
            prev = (l1,)
    return pd.DataFrame(rows, columns=cols)

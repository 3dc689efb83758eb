"""Observed orders of convergence of resolution studies, and self-convergence where no
exact solution covers a variable."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .runs import Run, load_run

__all__ = ["fit_order", "observed_orders", "convergence_table", "self_convergence"]


def fit_order(h_values, errors) -> float:
    """Least-squares slope of log(error) against log(h) (the observed order).

    Non-finite or non-positive pairs are dropped; NaN with fewer than two left or
    a single distinct h."""
    h = np.asarray(h_values, float).ravel()
    e = np.asarray(errors, float).ravel()
    ok = np.isfinite(h) & np.isfinite(e) & (h > 0) & (e > 0)
    h, e = h[ok], e[ok]
    if h.size < 2 or np.unique(h).size < 2:
        return math.nan
    lh, le = np.log(h), np.log(e)
    lh0 = lh - lh.mean()
    return float(np.sum(lh0 * (le - le.mean())) / np.sum(lh0 * lh0))


def observed_orders(h_values, errors) -> np.ndarray:
    """Order between successive resolutions, ``log(e_i-1 / e_i) / log(h_i-1 / h_i)``
    (input order kept; the first entry is NaN)."""
    h = np.asarray(h_values, float)
    e = np.asarray(errors, float)
    out = np.full(h.shape, math.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(1, h.size):
            if h[i] > 0 and h[i - 1] > 0 and e[i] > 0 and e[i - 1] > 0 and h[i] != h[i - 1]:
                out[i] = math.log(e[i - 1] / e[i]) / math.log(h[i - 1] / h[i])
    return out


def convergence_table(metrics_df: pd.DataFrame, quantity: str = "l1_h",
                      by: tuple[str, ...] = ("case", "t")) -> pd.DataFrame:
    """Resolution study of ``quantity``: one row per (case, t, dx), coarse to fine,
    with ``error``, ``observed_order`` (against the next coarser dx) and
    ``fitted_order`` (:func:`fit_order` over the group). Repeated dx keep the first
    row; rows without the quantity are left out."""
    cols = ["case", "t", "dx", "quantity", "error", "observed_order", "fitted_order",
            "n_particles", "wall_s"]
    if metrics_df is None or metrics_df.empty or quantity not in metrics_df:
        return pd.DataFrame(columns=cols)
    df = metrics_df[np.isfinite(pd.to_numeric(metrics_df[quantity], errors="coerce"))]
    parts = []
    for keys, grp in df.groupby(list(by), sort=True):
        grp = grp.sort_values("dx", ascending=False).drop_duplicates("dx")
        err = grp[quantity].to_numpy(float)
        dx = grp["dx"].to_numpy(float)
        part = pd.DataFrame({
            "case": grp["case"].to_numpy(),
            "t": grp["t"].to_numpy(float),
            "dx": dx,
            "quantity": quantity,
            "error": err,
            "observed_order": observed_orders(dx, err),
            "fitted_order": fit_order(dx, err),
            "n_particles": grp["n_particles"].to_numpy() if "n_particles" in grp else np.nan,
            "wall_s": grp["wall_s"].to_numpy() if "wall_s" in grp else np.nan,
        })
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=cols)
    return pd.concat(parts, ignore_index=True)[cols]


def self_convergence(metrics_df: pd.DataFrame, variable: str = "C",
                     by: tuple[str, ...] = ("case", "t")) -> pd.DataFrame:
    """Errors against the finest run of each (case, t) group, where no exact solution
    covers ``variable`` (the Du > 0 tracer, say): the finest grid field is interpolated
    linearly onto each coarser run's grid and ``sum|q - q_ref| / sum|q_ref|`` is taken
    over the run's reach (``reach_lo``..``reach_hi`` where the record has them, else the
    whole channel); NaN (dry) counts as 0. In the plane the finest field is moved onto
    the run's grid bilinearly (:func:`.fields2d.to_grid`). Columns: case, t, dx, ref_dx, variable,
    error (relative L1), observed_order, fitted_order (the finest run itself left out)."""
    cols = ["case", "t", "dx", "ref_dx", "variable", "error", "observed_order",
            "fitted_order"]
    if metrics_df is None or metrics_df.empty or "run_dir" not in metrics_df:
        return pd.DataFrame(columns=cols)
    cache: dict[str, Run] = {}

    def get(d):
        if d not in cache:
            cache[d] = load_run(d)
        return cache[d]

    parts = []
    for _, grp in metrics_df.groupby(list(by), sort=True):
        grp = grp.sort_values("dx", ascending=False).drop_duplicates("dx")
        if len(grp) < 2:
            continue
        ref_row = grp.iloc[-1]
        ref = get(ref_row["run_dir"])
        if variable not in ref.grid:
            continue
        it = int(np.argmin(np.abs(ref.times - float(ref_row["t"]))))
        xr_, qr = ref.grid["x"], np.nan_to_num(ref.grid[variable][it], nan=0.0)
        rows = []
        for _, r in grp.iloc[:-1].iterrows():
            run = get(r["run_dir"])
            i = int(np.argmin(np.abs(run.times - float(r["t"]))))
            x = run.grid["x"]
            q = np.nan_to_num(run.grid[variable][i], nan=0.0)
            if "y" in ref.grid and "y" in run.grid:        # in the plane: bilinear
                from .fields2d import to_grid

                qref = to_grid(qr, xr_, ref.grid["y"], x, run.grid["y"])
                x = np.broadcast_to(x, q.shape)
            else:
                qref = np.interp(x, xr_, qr)
            lo = r.get("reach_lo", math.nan)
            hi = r.get("reach_hi", math.nan)
            mask = (x >= lo) & (x <= hi) if np.isfinite(lo) and np.isfinite(hi) \
                else np.ones(x.shape, bool)
            den = float(np.sum(np.abs(qref[mask])))
            err = float(np.sum(np.abs(q[mask] - qref[mask])) / den) if den > 0 else math.nan
            rows.append({"case": r["case"], "t": float(r["t"]), "dx": float(r["dx"]),
                         "ref_dx": float(ref_row["dx"]), "variable": variable, "error": err})
        part = pd.DataFrame(rows)
        part["observed_order"] = observed_orders(part["dx"].to_numpy(), part["error"].to_numpy())
        part["fitted_order"] = fit_order(part["dx"], part["error"])
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=cols)
    return pd.concat(parts, ignore_index=True)[cols]

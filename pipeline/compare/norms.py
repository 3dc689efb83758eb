"""Error norms against an exact profile and crossing positions (numpy only)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["norms", "put", "crossing"]


def norms(sim, ref, mask=None) -> dict:
    """``l1`` = sum|s - r| / sum|r|, ``l2`` = sqrt(sum (s - r)^2 / sum r^2) and
    ``linf`` = max|s - r| over ``mask``; NaN in ``sim`` counts as 0 (dry). Relative
    norms are NaN where the reference vanishes on the mask."""
    s = np.nan_to_num(np.asarray(sim, float), nan=0.0)
    r = np.asarray(ref, float)
    if mask is not None:
        s, r = s[mask], r[mask]
    if s.size == 0:
        return {"l1": math.nan, "l2": math.nan, "linf": math.nan}
    e = s - r
    d1 = float(np.sum(np.abs(r)))
    d2 = float(np.sum(r * r))
    return {
        "l1": float(np.sum(np.abs(e)) / d1) if d1 > 0 else math.nan,
        "l2": float(math.sqrt(np.sum(e * e) / d2)) if d2 > 0 else math.nan,
        "linf": float(np.max(np.abs(e))),
    }


def put(rec: dict, name: str, n: dict) -> None:
    """``rec["<norm>_<name>"] = value`` for each norm of ``n``."""
    for k, v in n.items():
        rec[f"{k}_{name}"] = v


def crossing(x: np.ndarray, f: np.ndarray, level: float, start: int = 0,
              falling: bool = True) -> float:
    """First x (linearly interpolated) at index >= ``start`` where ``f`` crosses
    ``level`` downwards (``falling``) or upwards; NaN if it never does."""
    below = f < level if falling else f > level
    idx = np.nonzero(below[start:])[0]
    if idx.size == 0:
        return math.nan
    j = start + int(idx[0])
    if j == 0 or j == start:
        return float(x[j])
    f0, f1 = f[j - 1], f[j]
    if not (np.isfinite(f0) and np.isfinite(f1)) or f0 == f1:
        return float(x[j])
    w = (f0 - level) / (f0 - f1)
    return float(x[j - 1] + w * (x[j] - x[j - 1]))

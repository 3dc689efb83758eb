"""Where a wet-bed dam break's depth error sits: the grid's L1 error |h - h_exact| split by
the nearest wave of the exact solution (the rarefaction's head and tail, the contact, the
shock), within ``width`` of it, and the rest (the smooth fan and the middle state)."""
from __future__ import annotations

import math

import numpy as np

#: the waves of a Stoker solution, in the order they stand along x
WAVES = ("rarefaction head", "rarefaction tail", "contact", "shock")


def wave_budget(x, error, waves: dict, width: float) -> dict:
    """``{name: share}`` of sum(error) over the points of ``x`` nearest to each wave of
    ``waves`` ({name: position}) and within ``width`` of it, and ``"elsewhere"``; with
    ``"total"`` the integral sum(error) dx (uniform grid)."""
    x = np.asarray(x, float)
    e = np.nan_to_num(np.abs(np.asarray(error, float)), nan=0.0)
    names = list(waves)
    pos = np.array([waves[n] for n in names], float)
    dist = np.abs(x[:, None] - pos[None, :])
    near = np.argmin(dist, axis=1)
    close = dist[np.arange(x.size), near] <= width
    total = float(e.sum())
    out = {n: (float(e[close & (near == k)].sum()) / total if total > 0 else math.nan)
           for k, n in enumerate(names)}
    out["elsewhere"] = float(e[~close].sum()) / total if total > 0 else math.nan
    out["total"] = total * (float(x[1] - x[0]) if x.size > 1 else 0.0)
    return out


def stoker_budget(run_dir, t=None, width_dx=15.0) -> dict | None:
    """:func:`wave_budget` of a Stoker run's grid depth at output time ``t`` (default the
    first after 0), waves from the exact solution, ``width_dx`` particle spacings; None
    for a run that is not a Stoker dam break."""
    from ..exact import registry
    from ..exact.dambreak import stoker_state
    from .judge import judge_settings
    from .runs import load_run

    run = load_run(run_dir)
    exact, given = judge_settings(run)
    if exact != "stoker":
        return None
    p = registry.get(exact).resolve(run.scene(), given)
    times = [float(v) for v in run.times]
    i = next((k for k, v in enumerate(times) if v > 0 and (t is None or abs(v - t) < 1e-9)),
             None)
    if i is None:
        return None
    ti = times[i]
    st = stoker_state(p.h_left, p.h_right, p.g)
    waves = {"rarefaction head": p.x0 + st["head_speed"] * ti,
             "rarefaction tail": p.x0 + st["tail_speed"] * ti,
             "contact": p.x0 + st["u_m"] * ti,
             "shock": p.x0 + st["shock_speed"] * ti}
    xg = run.grid["x"]
    he, _, _ = registry.get(exact).profiles(p, xg, ti)
    dx = float(run.parameters.get("numerics", {}).get("dx", math.nan))
    out = wave_budget(xg, np.nan_to_num(run.grid["h"][i], nan=0.0) - he, waves,
                      width_dx * dx)
    out.update(t=ti, dx=dx, width=width_dx * dx)
    return out

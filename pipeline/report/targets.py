"""SUMMARY.md's section on the speed-accuracy targets (issue 10): for each peer entry of
``data/report/peers.toml`` with a ``target`` table, every SPH resolution curve of the
case (one per smoothing length and CFL) against the named peer scheme at the target's
error levels, whether it is met and by how much; where a curve reaches the level between
two runs, what the ratio is made of (particles against cells, steps against steps, cost
of a particle-step against a cell-step, interpolated log-log at the level as the times
are), and for a Stoker case where the error of the run nearest the level sits.

    [sweep.target]                       # or [case.target]
    levels = [2e-4]                      # error levels of the peers' metric
    peer = "pyclaw classic-MC"           # a scheme of the peers' table, or "best"
    within = 10.0                        # met where SPH time / peer time <= within
    text = "5b within 10x of PyClaw MC at 2e-4"
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..compare.trade import best_peer, envelope, peer_reaches, ratio, time_to_reach
from .layout import fmt


def _entry(case_letter):
    from .peers import PEER_MATCH, _case_entries

    if case_letter in PEER_MATCH:
        return PEER_MATCH[case_letter]
    return next((e for e in _case_entries() if e["case"] == case_letter), None)


def at_level(error, wall, values: dict, level) -> dict:
    """Each of ``values`` ({name: per-point column}) interpolated log-log in the error at
    ``level`` between the two points of the lower envelope of (``wall``, ``error``) that
    bracket it, as ``trade.time_to_reach`` reads the time (``"wall"`` is included); {}
    where the envelope does not cross the level, NaN for a column not positive there."""
    e, w, idx = envelope(error, wall, np.arange(len(np.asarray(error))))
    if e.size < 2 or not (e[-1] <= level < e[0]):
        return {}
    k = int(np.argmax(e <= level))
    f = (math.log(level) - math.log(e[k - 1])) / (math.log(e[k]) - math.log(e[k - 1]))
    out = {}
    for name, col in {"wall": wall, **values}.items():
        col = np.asarray(col, float)
        a, b = col[int(idx[k - 1])], col[int(idx[k])]
        out[name] = (math.exp(math.log(a) + f * (math.log(b) - math.log(a)))
                     if a > 0 and b > 0 else math.nan)
    return out


def curve_label(cdf: pd.DataFrame, h_factor, cfl) -> str:
    """A resolution curve's name: the case and the numerics it holds fixed."""
    from .peers import rec_name

    return rec_name(cdf) + (f" (h = {h_factor:g} dx, CFL {cfl:g})"
                            if np.isfinite(h_factor) and np.isfinite(cfl) else "")


def _target(cdf):
    """``(trade_match, target table)`` of a curve, or ``(None, None)`` without a target
    (or with diffusion, whose cost is not the peers' scene, Du = 0)."""
    from .peers import trade_match

    m = trade_match(cdf)
    tgt = (_entry(m["case"]) or {}).get("target") if m else None
    if not tgt or ("Du" in cdf and (cdf["Du"].fillna(0.0) > 0).any()):
        return None, None
    return m, tgt


def curve_target_rows(cdf: pd.DataFrame, label: str) -> list[dict]:
    """The target rows of one SPH resolution curve (``cdf``: one case's records at fixed
    numerics), or [] where its peer entry names no target."""
    from .peers import _peer_name

    m, tgt = _target(cdf)
    if tgt is None:
        return []
    ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])].drop_duplicates("key")
    ours = ours.assign(err=ours[m["ours"]].astype(float), wall_s=ours["wall_s"].astype(float))
    peers = m["peers"]
    want = tgt.get("peer", "best")
    rows = []
    for level in tgt.get("levels", [tgt.get("level")]):
        reach = time_to_reach(ours["err"], ours["wall_s"], level, ours["dx"])
        reaches = peer_reaches(peers, m["quantity"], level)
        if want == "best":
            peer = best_peer(reaches)
        else:
            named = reaches[reaches.apply(_peer_name, axis=1) == want] if not reaches.empty \
                else reaches
            peer = named.iloc[0].to_dict() if not named.empty else None
        row = {"case": label, "target": tgt.get("text", ""), "level": level,
               "within": float(tgt["within"]), "peer": want if peer is None else
               _peer_name(peer), "sph_s": reach.time, "sph_status": reach.status,
               "sph_best_error": reach.best_error,
               "peer_s": math.nan if peer is None else float(peer["time"]),
               "peer_status": "no_points" if peer is None else peer["status"]}
        r, bound = ratio(reach, peer)          # "=", "<=" (ours a bound), ">=", "?"
        row["ratio"], row["ratio_bound"] = r, bound
        row["met"] = (bool(r <= row["within"]) if bound in ("=", "<=") and r <= row["within"]
                      else False if bound in ("=", ">=") else None)
        if bound == "=":
            prow = peers[peers.apply(_peer_name, axis=1) == row["peer"]]
            fv = at_level(prow[m["quantity"]], prow["wall_s"],
                          {"cells": prow["n_cells"],
                           "steps": prow["n_steps"] if "n_steps" in prow else
                           np.full(len(prow), np.nan)}, level)
            sph = at_level(ours["err"], ours["wall_s"],
                           {"particles": ours["n_particles"],
                            "steps": ours["steps_to_output"]}, level)
            row.update(sph_particles=sph.get("particles", math.nan),
                       sph_steps=sph.get("steps", math.nan),
                       peer_cells=fv.get("cells", math.nan),
                       peer_steps=fv.get("steps", math.nan))
        rows.append(row)
    return rows


def _why(r) -> str:
    n, s = r.get("sph_particles", math.nan), r.get("sph_steps", math.nan)
    c, q = r.get("peer_cells", math.nan), r.get("peer_steps", math.nan)
    if not all(np.isfinite(v) and v > 0 for v in (n, s, c, q)):
        return ""
    ns_sph = r["sph_s"] / (n * s) * 1e9
    ns_fv = r["peer_s"] / (c * q) * 1e9
    return (f" Made of: {fmt(n, '.0f')} particles against {fmt(c, '.0f')} cells "
            f"({fmt(n / c, '.2g')}x), {fmt(s, '.0f')} steps against {fmt(q, '.0f')} "
            f"({fmt(s / q, '.2g')}x), {fmt(ns_sph, '.3g')} ns a particle-step against "
            f"{fmt(ns_fv, '.3g')} ns a cell-step ({fmt(ns_sph / ns_fv, '.2g')}x).")


def target_lines(curves: dict, budgets=None) -> list[str]:
    """SUMMARY.md lines: one per curve and level with a target; ``curves`` as
    :func:`pipeline.report.summary.case_curves`, ``budgets`` {case label: line}."""
    rows = []
    for (scenario, case, hf, cfl), cdf in curves.items():
        rows += curve_target_rows(cdf, curve_label(cdf, hf, cfl))
    if not rows:
        return []
    lines = ["## Speed-accuracy targets (issue 10)", "",
             "Each SPH resolution curve of a case with a target, against the named peer "
             "scheme, at the target's error levels (times read off the curves as in the "
             "table above). Where a target is not met, by how much and what the ratio is "
             "made of (at the level, interpolated log-log between the runs that bracket it).",
             ""]
    for target, g in pd.DataFrame(rows).groupby("target", sort=False):
        lines.append(f"- **{target}**")
        recs = g.to_dict("records")
        for r in recs:
            if np.isfinite(r["ratio"]):
                verdict = ("met" if r["met"] else
                           f"not met: {fmt(r['ratio'] / r['within'], '.2g')}x the bound"
                           if r["met"] is False else "undecided (both times bounds)")
                mark = "" if r["ratio_bound"] == "=" else r["ratio_bound"] + " "
                lines.append(f"  - {r['case']} at {fmt(r['level'], 'g')}: SPH "
                             f"{fmt(r['sph_s'], '.3g')} s, {r['peer']} "
                             f"{fmt(r['peer_s'], '.3g')} s, ratio {mark}"
                             f"{fmt(r['ratio'], '.3g')} (bound {fmt(r['within'], 'g')}): "
                             f"{verdict}." + _why(r))
            else:
                lines.append(f"  - {r['case']} at {fmt(r['level'], 'g')}: SPH "
                             f"{r['sph_status'].replace('_', ' ')} "
                             f"({fmt(r['sph_s'], '.3g')} s; best error "
                             f"{fmt(r['sph_best_error'], '.3g')}), {r['peer']} "
                             f"{r['peer_status'].replace('_', ' ')} "
                             f"({fmt(r['peer_s'], '.3g')} s): no ratio at this level.")
        for case in dict.fromkeys(r["case"] for r in recs):
            if budgets and case in budgets:
                lines.append(f"  - {case}: {budgets[case]}")
    return lines + [""]


def budget_lines(curves: dict) -> dict:
    """{curve label: line} for the curves of a Stoker case with a target: where the error
    of the run nearest the target's first level sits (``compare.budget``)."""
    from ..compare.budget import stoker_budget

    out = {}
    for (scenario, case, hf, cfl), cdf in curves.items():
        m, tgt = _target(cdf)
        if tgt is None or cdf["exact"].iloc[0] != "stoker" or "run_dir" not in cdf:
            continue
        level = float(tgt.get("levels", [tgt.get("level")])[0])
        ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])]
        err = ours[m["ours"]].astype(float)
        ok = np.isfinite(err) & (err > 0)
        if not ok.any():
            continue
        r = ours[ok].iloc[int(np.argmin(np.abs(np.log(err[ok] / level))))]
        b = stoker_budget(r["run_dir"], m["t"])
        if b is None:
            continue
        label = curve_label(cdf, hf, cfl)
        shares = ", ".join(f"{k} {fmt(100 * b[k], '.0f')} %" for k in
                           ("rarefaction head", "rarefaction tail", "contact", "shock",
                            "elsewhere"))
        out[label] = (f"where the depth error of its run at dx = {fmt(r['dx'], 'g')} m "
                      f"({fmt(float(r[m['ours']]), '.3g')}) sits, by the nearest wave within "
                      f"{fmt(b['width'], 'g')} m: {shares}{_lead_note(hf)}.")
    return out


def _lead_note(h_factor) -> str:
    """What the linear analysis says of waves ahead of a rarefaction head at this h."""
    from ..compare.dispersion import fastest_wave

    if not np.isfinite(h_factor):
        return ""
    k, c = fastest_wave(float(h_factor), 1)
    if c > 1.001:
        return (f" (at h = {h_factor:g} dx the lattice carries waves up to "
                f"{fmt(100 * (c - 1), '.2g')} % faster than sqrt(g d), at k dx = "
                f"{fmt(k, '.2f')}: they run ahead of the rarefaction head as a precursor; "
                "'Wave speed on the particle lattice' below)")
    return f" (at h = {h_factor:g} dx no lattice wave is faster than sqrt(g d))"

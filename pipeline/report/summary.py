"""``SUMMARY.md``: the headline numbers a person reads, with the long tables (resolution
studies, swept values, station quantities) written to CSV files under ``tables/`` that
it links."""
from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd

from ..exact import registry
from .layout import fmt, slug

__all__ = ["case_lines", "sweep_lines", "write_table", "summary_markdown", "trade_table",
           "trade_lines"]


def write_table(df: pd.DataFrame, out_dir: pathlib.Path, name: str, log) -> str:
    """Write ``<out_dir>/tables/<name>.csv``; return its link relative to ``out_dir``."""
    path = out_dir / "tables" / f"{slug(name)}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False)
    log(f"writing {path}")
    return path.relative_to(out_dir).as_posix()


def _cost(r) -> str:
    whole = r.get("wall_s_source") == "whole run"
    return (f"{fmt(r.get('n_particles'), 'g')} particles, {fmt(r.get('steps'), 'g')} steps, "
            + (f"wall {fmt(r.get('wall_s'))} s (whole run: recorded before the per-output "
               "clock)" if whole else
               f"wall {fmt(r.get('wall_s'))} s to this time ({fmt(r.get('wall_s_run'))} s "
               "the whole run)"))


def trade_table(sweep_heads) -> pd.DataFrame:
    """Time to accuracy per case and error level (:func:`pipeline.report.peers.case_trade`)
    over the records of every sweep of a case that varies dx (all its resolutions
    together; a sweep at one dx, such as the CFL sweep, is not a resolution curve)."""
    from .peers import case_trade
    from .targets import curve_label

    parts = []
    for (scenario, case, hf, cfl), cdf in case_curves(sweep_heads).items():
        tab = case_trade(cdf)
        if not tab.empty:
            tab["sph_case"] = curve_label(cdf, hf, cfl)
            parts.append(tab)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def case_curves(sweep_heads) -> dict:
    """The records of every sweep that varies dx, per (scenario, case, h_factor, cfl):
    one resolution curve per case and fixed numerics (a sweep at one dx, such as the CFL
    sweep, is not a resolution curve; records made before h_factor and cfl were recorded
    have NaN there and form one curve)."""
    by_case: dict = {}
    for s in sweep_heads:
        for case, c in s["cases"].items():
            rec = c.get("records")
            if rec is None or rec.empty or rec["dx"].nunique() < 2:
                continue
            rec = rec.copy()
            for col in ("h_factor", "cfl"):
                if col not in rec:
                    rec[col] = np.nan
            for (hf, cfl), g in rec.groupby(["h_factor", "cfl"], dropna=False, sort=True):
                by_case.setdefault((s["scenario"], case, float(hf), float(cfl)), []).append(g)
    return {k: pd.concat(v, ignore_index=True).drop_duplicates(["key", "t"])
            for k, v in by_case.items()}


def _ratio(r) -> str:
    if r["ratio_bound"] == "?" or not np.isfinite(r["ratio"]):
        return "n/a"
    return ("" if r["ratio_bound"] == "=" else r["ratio_bound"] + " ") + f"{r['ratio']:.3g}"


def trade_lines(sweep_heads, out_dir: pathlib.Path, log, note: str = "") -> list[str]:
    """SUMMARY.md's time-to-accuracy table; also ``tables/time_to_accuracy.csv``."""
    from ..compare.trade import describe

    tab = trade_table(sweep_heads)
    lines = ["## Time to accuracy beside the best finite-volume peer", ""]
    if tab.empty:
        return lines + ["No resolution sweep of a case with peers in this profile.", ""]
    link = write_table(tab, out_dir, "time_to_accuracy", log)
    lines += ["The wall time SPH needs to reach each error level of the peers' metric, "
              "interpolated log-log along the lower envelope of its resolution sweeps' "
              "error against wall time (each run charged its solve time to the output time: "
              "its wall time less the time spent writing the earlier outputs' files, "
              "run.json's files_wall_s_at_output), "
              "the same on each peer scheme's stored table with the soonest named, and the "
              "ratio SPH / peer (> 1: SPH slower). '<=': already below the level at the "
              "cheapest run (the time is an upper bound, the ratio a bound). Peers: "
              "solve time on one core of a shared 2-core machine (their tables: version, "
              "machine, date in the columns of the CSV); ours: solve time on one core of "
              f"this shared 2-core machine. [CSV]({link})", ""]
    if note:
        lines += [note, ""]
    lines += ["| case | SPH runs | t (s) | metric | level | SPH | best peer | peer | "
              "SPH / peer |", "|---|---|---|---|---|---|---|---|---|"]
    for _, r in tab.iterrows():
        sph = describe(r["sph_s"], r["sph_status"], r["sph_best_error"], r["sph_best_s"])
        peer = describe(r["peer_s"], r["peer_status"], r["peer_best_error"], r["peer_best_s"])
        wall = "" if r["sph_wall"] == "solve time to output time" else f" ({r['sph_wall']})"
        lines.append(f"| {r['case']} | {r['sph_case']}: {r['sph_runs']} runs, dx "
                     f"{r['sph_dx_range']}{wall} | {fmt(r['t'], 'g')} | {r['metric']} | "
                     f"{fmt(r['level'], 'g')} | {sph} | {r['peer']} ({r['peer_version']}) | "
                     f"{peer} | {_ratio(r)} |")
    prov = tab.drop_duplicates("peer_table")
    lines += [""] + [f"Peers' table `{p['peer_table']}`: measured on the {p['peer_machine']}; "
                     f"date {p['peer_date']}." for _, p in prov.iterrows()]
    return lines + [""]


def case_lines(h: dict) -> list[str]:
    """One line per output time of a case: its exact solution's headline numbers."""
    lines = [f"### {h['scenario']} / {h['case']} (exact: {h['exact']})", ""]
    if not h["records"]:
        return lines + ["No finished run.", ""]
    spec = registry.get(h["exact"]).report if h["exact"] else registry.ReportSpec()
    for r in h["records"]:
        body = spec.summary(r, fmt) if spec.summary else (
            f"solute mass drift {fmt(r.get('mass_drift'))}; C in [{fmt(r.get('c_min'), '.4g')}, "
            f"{fmt(r.get('c_max'), '.4g')}]")
        lines.append(f"- t = {fmt(r['t'], 'g')} s, dx = {fmt(r['dx'], 'g')} m: {body}; {_cost(r)}")
    return lines + [""]


def sweep_lines(s: dict, out_dir: pathlib.Path, log) -> list[str]:
    """A sweep's headline: per case the fitted orders (or the range of errors over the
    swept values) and the cheapest run reaching 1 %, the full tables as CSV links."""
    lines = [f"### {s['scenario']} / sweep {s['sweep']}", ""]
    if not s["cases"]:
        return lines + ["No finished run.", ""]
    for case, c in s["cases"].items():
        base = f"{s['scenario']}_{s['sweep']}_{case}"
        bk = c.get("by_key")
        if bk is not None and not bk.empty:
            link = write_table(bk, out_dir, base + "_by_value", log)
            keys = [k for k in bk.columns if "." in k]
            q = next((k for k in ("l1_h", "l1_c", "l1_u") if k in bk and bk[k].notna().any()),
                     None)
            rng = ""
            if q is not None and keys:
                lo, hi = bk.loc[bk[q].idxmin()], bk.loc[bk[q].idxmax()]
                rng = (f": {q} from {fmt(lo[q], '.3g')} ({keys[0]} = {fmt(lo[keys[0]], 'g')}) "
                       f"to {fmt(hi[q], '.3g')} ({keys[0]} = {fmt(hi[keys[0]], 'g')})")
            lines.append(f"- {case} (exact: {c['exact']}){rng}; "
                         f"[table of every swept value]({link})")
            continue
        conv = c["conv"]
        sd = c.get("self_2d")
        if sd is not None and not sd.empty:
            lines.append(_self_2d_line(case, c, sd, out_dir, base, log))
            if conv is None or conv.empty:
                continue
        if conv is None or conv.empty:
            lines.append(f"- {case} (exact: {c['exact']}): no errors")
            continue
        link = write_table(conv, out_dir, base + "_orders", log)
        main = conv[conv["quantity"] == conv["quantity"].iloc[0]]
        orders = "; ".join(
            f"t = {fmt(t, 'g')} s: {g['quantity'].iloc[0]} "
            + " / ".join(fmt(e, '.3g') for e in g["error"])
            + f" at dx = {' / '.join(fmt(d, 'g') for d in g['dx'])} m "
            f"(fitted order {fmt(g['fitted_order'].iloc[0], '.2f')})"
            for t, g in main.groupby("t"))
        cheap = c.get("cheapest")
        reach = ""
        if cheap is not None and not cheap.empty:
            one = cheap[np.isclose(cheap["target"], 0.01)]
            reach = "; cheapest run reaching 1 %: " + ", ".join(
                f"t = {fmt(r['t'], 'g')} s " + (f"dx = {fmt(r['dx'], 'g')} m ({fmt(r['wall_s'])} s)"
                                                if np.isfinite(r["dx"]) else "none")
                for _, r in one.iterrows())
        sc = c.get("self_c")
        self_c = ""
        if sc is not None and not sc.empty:
            self_c = (f"; C against the finest run (Du > 0): [table]"
                      f"({write_table(sc, out_dir, base + '_self_convergence', log)})")
        lines.append(f"- {case} (exact: {c['exact']}): {orders}{reach}; "
                     f"[all quantities, observed and fitted orders]({link}){self_c}")
    return lines + [""]


def _self_2d_line(case, c, sd, out_dir, base, log) -> str:
    """A 2D sweep without exact solution: differences between successive resolutions."""
    link = write_table(sd, out_dir, base + "_successive_differences", log)
    parts = []
    for var, gv in sd.groupby("variable", sort=False):
        dxs = " / ".join(f"{fmt(d, 'g')}->{fmt(n, 'g')}" for d, n in
                         gv.drop_duplicates("dx")[["dx", "dx_next"]].to_numpy())
        per_t = []
        for t, g in gv.groupby("t"):
            orders = [o for o in g["observed_order"] if np.isfinite(o)]
            per_t.append(f"t = {fmt(t, 'g')} s " + " / ".join(fmt(e, ".3g") for e in g["diff_l1"])
                         + (f" (order {' / '.join(fmt(o, '.2f') for o in orders)})"
                            if orders else ""))
        parts.append(f"{var} (dx {dxs} m): " + ", ".join(per_t))
    return (f"- {case} (exact: {c['exact']}): differences between successive resolutions "
            f"(relative L1 on the coarsest grid): " + "; ".join(parts)
            + f"; [table]({link})")


def summary_markdown(profile_name, description, stamp, total_s, run_s, case_heads,
                     sweep_heads, sens_lines, cal_lines, failed, out_dir, log,
                     dispersion_lines=()) -> str:
    md = [f"# Reports, profile `{profile_name}`", "", description, "",
          f"Built {stamp}; total build time {total_s:.1f} s (runs {run_s:.1f} s). Every record: "
          "[metrics.csv](metrics.csv); every run: [runs.csv](runs.csv); pages: "
          "[index.html](index.html).", ""]
    from .runs import PROFILES

    md += trade_lines(sweep_heads, out_dir, log,
                      (PROFILES.get(profile_name) or {}).get("trade_note", ""))
    from .targets import budget_lines, target_lines

    curves = case_curves(sweep_heads)
    md += target_lines(curves, budget_lines(curves))
    md += list(dispersion_lines)
    md += ["## Cases", ""]
    for h in case_heads:
        md += case_lines(h)
    md += ["## Sweeps", ""]
    if not sweep_heads:
        md += ["(none)", ""]
    for s in sweep_heads:
        md += sweep_lines(s, out_dir, log)
    md += sens_lines
    md += cal_lines
    md += ["## Failed runs", ""]
    if failed.empty:
        md += ["None.", ""]
    else:
        for _, r in failed.iterrows():
            sweep = f"(sweep {r['sweep']})" if r["sweep"] else ""
            md.append(f"- {r['scenario']} / {r['case']} {sweep} {r['key']}: {r['error']}")
        md.append("")
    return "\n".join(md)

"""The finite-volume peers beside this project's runs: their tables (``data/reference/``)
and which entries a run matches (``data/report/peers.toml``)."""
from __future__ import annotations

import html
import math
import pathlib
import shutil
from typing import Optional

import numpy as np
import pandas as pd

from . import figures
from .data import data_file, report_config
from .layout import img, rel, slug

__all__ = ["PEER_MATCH", "PEERS_CSV", "copy_reference", "load_peers", "peer_case",
           "case_peers_section", "sweep_peers_section", "PROVENANCE", "provenance_table",
           "trade_match", "case_trade", "trade_section", "WALL_NOTE"]

#: The peers' provenance columns (data/reference/README.md).
PROVENANCE = ("version", "machine", "date")

#: How this project's wall times are charged (every page that puts a run against time).
WALL_NOTE = ("Ours: the solve time from the start of the run to each output time "
             "(run.json wall_s_at_output less files_wall_s_at_output, the time spent "
             "writing the earlier outputs' files: the peers' wall_s is solve time only): "
             "the initial relaxation and every step to that time, numba compilation "
             "excluded (a sweep or report loads the kernels in every worker first); a run "
             "recorded before that is charged its files (wall_s_source = 'to output time, "
             "files included') or its whole run (wall_s_source = 'whole run'). One core of "
             "a shared 2-core machine.")


def _sweep_entries() -> list[dict]:
    return list(report_config("peers").get("sweep", []))


def _case_entries() -> list[dict]:
    return list(report_config("peers").get("case", []))


#: Which peer case (``case`` column of the peers' table) a sweep compares with: the exact
#: solution, the channel length L (m) and the output time t (s) must all match
#: (``data/report/peers.toml``).
PEER_MATCH: dict[str, dict] = {e["case"]: e for e in _sweep_entries()}
#: the peers' table of the sweep figures
PEERS_CSV = _sweep_entries()[0]["csv"] if _sweep_entries() else "fv_peers_dambreak.csv"


def copy_reference(data_dir) -> pathlib.Path:
    """Copy the committed peers' tables and their README into ``<data_dir>/reference/``
    (nothing to do where that is the committed copy); return the sweep table's path."""
    src = data_file("reference")
    dest = pathlib.Path(data_dir) / "reference"
    dest.mkdir(parents=True, exist_ok=True)
    names = {PEERS_CSV, "README.md"} | {e["csv"] for e in _case_entries()}
    for name in sorted(names):
        s, d = src / name, dest / name
        if not (d.exists() and d.resolve() == s.resolve()):
            shutil.copyfile(s, d)
    return dest / PEERS_CSV


def load_peers(csv_path) -> pd.DataFrame:
    """The peers' table with ``dx = L / n_cells``, a plot ``label`` and ``ok`` (not
    failed, finite l1_h)."""
    df = pd.read_csv(csv_path)
    length = df["case"].map({k: float(v["L"]) for k, v in PEER_MATCH.items()})
    df["dx"] = length / df["n_cells"]
    failed = df["notes"].fillna("").str.contains("FAILED")
    df["ok"] = ~failed & np.isfinite(df["l1_h"])
    short = df["solver"] + " " + df["scheme"].str.split("/").str[0]
    full = df["solver"] + " " + df["scheme"]
    # the short name unless two schemes plotted for one case would share it
    shared = (df[df["ok"]].assign(short=short).groupby(["case", "short"])["scheme"]
              .transform("nunique") > 1).reindex(df.index, fill_value=False)
    df["label"] = np.where(shared, full, short)
    return df


def peer_case(rec) -> Optional[str]:
    """The sweep peer case a record matches (exact solution and channel length)."""
    for k, m in PEER_MATCH.items():
        if rec.get("exact") == m["exact"] and abs(float(rec.get("L", math.nan)) - m["L"]) < 1e-9:
            return k
    return None


def _read_case_peers(entry) -> pd.DataFrame:
    return pd.read_csv(data_file("reference", entry["csv"]))


def _cells_and_wall_figure(pcase, peers, ours, y_peer, y_ours, path, title, ylabel):
    """Error against cells/particles and against wall time: the peers as lines per
    scheme, this project's run(s) as black points."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    axes = fig.subplots(1, 2)
    pp = peers[(peers["case"] == pcase) & np.isfinite(peers[y_peer]) & (peers[y_peer] > 0)]
    for xcol, ax, xlabel in (("n_cells", axes[0], "cells (peers) or fluid particles (SPH)"),
                             ("wall_s", axes[1], "wall time of the solve (s)")):
        for (solver, scheme), g in pp.groupby(["solver", "scheme"]):
            g = g.sort_values(xcol)
            ax.plot(g[xcol], g[y_peer], "x--", lw=0.9, ms=4,
                    label=f"{solver} {scheme.split('/')[0]}")
        ok = ours[np.isfinite(ours[y_ours]) & (ours[y_ours] > 0)]
        xo = ok["n_particles"] if xcol == "n_cells" else ok["wall_s"]
        ax.plot(xo, ok[y_ours], "ko", ms=7, label="SPH (this project)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return figures.save(fig, path)


def case_peers_section(exact: str, df: pd.DataFrame, job, out_dir: pathlib.Path, log) -> str:
    """The case page's peers: a figure per matching ``[[case]]`` entry of peers.toml
    and, with ``table = true``, the peers at as many cells as the run has particles."""
    parts = []
    for e in _case_entries():
        if e["exact"] != exact or e["ours"] not in df:
            continue
        peers = _read_case_peers(e)
        t_last = float(df["t"].max())
        ours = df[df["t"] == t_last]
        allp = peers[peers["t_end"] == t_last] if e.get("same_time") else peers
        path = out_dir / job.scenario / "figures" / f"{slug(job.name)}_peers.png"
        f = _cells_and_wall_figure(e["case"], allp, ours, e["quantity"], e["ours"], path,
                                   f"{job.scenario} / {job.name} at t = {t_last:g} s: "
                                   f"{e['title']} (case {e['case']})", e["ylabel"])
        log(f"writing {f}")
        at = len(parts)
        parts.append(img(rel(f, out_dir / job.scenario), "peers"))
        parts.append('<p class="note">' + html.escape(WALL_NOTE) + " Where the peers' "
                     "figures come from:</p>"
                     + provenance_table(allp[allp["case"] == e["case"]]))
        if e.get("table"):
            n = int(df["n_particles"].iloc[0]) if "n_particles" in df else 0
            sel = peers[(peers["case"] == e["case"]) & (peers["n_cells"] == n)]
            rows = [{"solver": f"{r.solver} {r.scheme}", "t": r.t_end, "l1_c_rel": r.l1_c_rel,
                     "c_max": r.cmax, "wall_s": r.wall_s,
                     "version": getattr(r, "version", "not recorded"),
                     "date": getattr(r, "date", "not recorded")} for r in sel.itertuples()]
            for r in df.itertuples():
                rows.append({"solver": "SPH (this project), particles", "t": r.t,
                             "l1_c_rel": getattr(r, "l1_c_particles", np.nan),
                             "c_max": r.c_max, "wall_s": r.wall_s})
                rows.append({"solver": "SPH (this project), output grid", "t": r.t,
                             "l1_c_rel": r.l1_c, "c_max": getattr(r, "c_peak_grid", np.nan),
                             "wall_s": r.wall_s})
            table = pd.DataFrame(rows).sort_values(["t", "l1_c_rel"])
            parts.append(f"<h2>Beside the finite-volume peers ({n} cells / particles)</h2>"
                         f"<p>{html.escape(e.get('note', ''))}</p>"
                         + table.to_html(index=False, float_format=lambda v: f"{v:.4g}"))
        else:
            parts.insert(at, f"<h2>Beside the finite-volume peers (case "
                         f"{html.escape(e['case'])})</h2><p>{html.escape(e.get('note', ''))}</p>")
    return "\n".join(parts)


def sweep_peers_section(cdf: pd.DataFrame, case: str, applies: bool, base: str,
                        sdir: pathlib.Path, peers: pd.DataFrame, peers_csv: pathlib.Path,
                        log) -> list[str]:
    """The sweep page's domain-mean depth (and C) error against dx and wall time, beside
    the matching peers of peers.toml where there are."""
    pcase = peer_case(cdf.iloc[0].to_dict())
    if pcase is None:
        matched = _case_entry_figures(cdf, case, base, sdir, log)
        if matched:
            return matched
    if "l1_h_domain_mean" not in cdf or not np.isfinite(cdf["l1_h_domain_mean"]).any():
        return []
    ours, pp, ptitle = cdf, pd.DataFrame(), ""
    if pcase is not None:
        m = PEER_MATCH[pcase]
        ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])]
        pp = peers[(peers["case"] == pcase) & peers["ok"]]
        ptitle = f" and finite-volume peers (case {pcase}, t = {m['t']:g} s)"
        if ours.empty:
            ours, pp, ptitle = cdf, pd.DataFrame(), ""
    ylab = "domain-mean depth error (1/L) Σ|h - h_exact| dx (m)"
    f2 = figures.peer_figure(ours, pp, "dx", "l1_h_domain_mean", "l1_h", f"{base}_peers_dx.png",
                             f"{case}: domain-mean |h - h_exact|{ptitle}",
                             "dx: particle spacing or cell size (m)", ylab, fit=True)
    from ..compare.trade import LEVELS

    f3 = figures.peer_figure(ours, pp, "wall_s", "l1_h_domain_mean", "l1_h",
                             f"{base}_peers_wall.png", f"{case}: speed-accuracy trade{ptitle}",
                             "wall time to the output time (s)", ylab, levels=LEVELS)
    for f in (f2, f3):
        log(f"writing {f}")
    parts = [img(rel(f2, sdir), "domain-mean depth error against dx"),
             img(rel(f3, sdir), "domain-mean depth error against wall time")]
    if pcase is not None and PEER_MATCH[pcase].get("concentration") and applies \
            and "l1_c_domain_mean" in ours:
        f4 = figures.peer_figure(ours, pp[np.isfinite(pp["l1_c"])] if not pp.empty else pp,
                                 "dx", "l1_c_domain_mean", "l1_c", f"{base}_peers_c.png",
                                 f"{case}: domain-mean |C - C_exact|{ptitle}",
                                 "dx: particle spacing or cell size (m)",
                                 "domain-mean C error (1/L) Σ|C - C_exact| dx (kg/m³)", fit=True)
        log(f"writing {f4}")
        parts.append(img(rel(f4, sdir), "domain-mean concentration error against dx"))
    if pcase is not None:
        parts.append(f'<p class="note">Peers: {html.escape(PEER_MATCH[pcase]["title"])} '
                     "from <a href=\"" + html.escape(rel(peers_csv, sdir)) + "\">"
                     f"{html.escape(peers_csv.name)}</a> (see its "
                     "<a href=\"" + html.escape(rel(peers_csv.parent / "README.md", sdir))
                     + "\">README</a>); their wall times are solve times on one core of a "
                     "shared 2-core machine: compare ratios and orders of magnitude. "
                     + html.escape(WALL_NOTE) + " Lines join resolutions in order of dx. Like "
                     "is plotted with like: the peers' l1_h is a domain mean, so ours is "
                     "l1_h_domain_mean.</p>")
        parts.append("<h3>Where the peers' figures come from</h3>" + provenance_table(pp))
    return parts


def _case_entry_figures(cdf, case, base, sdir, log) -> list[str]:
    """A sweep of a case that peers.toml matches by a [[case]] entry (top hat, bump):
    its error against dx and against wall time to the output time, beside the peers."""
    from ..compare.trade import LEVELS

    m = trade_match(cdf)
    if m is None or cdf["dx"].nunique() < 2:
        return []
    ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])]
    if ours.empty or not np.isfinite(ours[m["ours"]]).any():
        return []
    pp = m["peers"].assign(label=m["peers"].apply(_peer_name, axis=1),
                           dx=float(ours["L"].iloc[0]) / m["peers"]["n_cells"])
    title = f" and finite-volume peers (case {m['case']}, t = {m['t']:g} s)"
    ylab = m["metric"]
    f1 = figures.peer_figure(ours, pp, "dx", m["ours"], m["quantity"], f"{base}_peers_dx.png",
                             f"{case}: {ylab}{title}", "dx: particle spacing or cell size (m)",
                             ylab, fit=True)
    f2 = figures.peer_figure(ours, pp, "wall_s", m["ours"], m["quantity"],
                             f"{base}_peers_wall.png", f"{case}: speed-accuracy trade{title}",
                             "wall time to the output time (s)", ylab, levels=LEVELS)
    for f in (f1, f2):
        log(f"writing {f}")
    return [img(rel(f1, sdir), f"{ylab} against dx"),
            img(rel(f2, sdir), f"{ylab} against wall time"),
            f'<p class="note">Peers from {html.escape(m["csv"])} (data/reference/); '
            + html.escape(WALL_NOTE) + "</p>", provenance_table(m["peers"])]


def provenance_table(peers: pd.DataFrame) -> str:
    """One row per peer scheme shown: solver, scheme, version, machine and date of the
    measurement (columns of data/reference/; "not recorded" where a table lacks one)."""
    if peers is None or peers.empty:
        return '<p class="note">(no peers)</p>'
    cols = ["solver", "scheme", *PROVENANCE]
    t = peers.reindex(columns=cols).fillna("not recorded").drop_duplicates(["solver", "scheme"])
    return t.sort_values(["solver", "scheme"]).to_html(index=False, border=0, classes="tbl")


def _usable(peers: pd.DataFrame, quantity: str) -> pd.DataFrame:
    failed = peers["notes"].fillna("").str.contains("FAILED") if "notes" in peers else False
    return peers[~failed & np.isfinite(peers[quantity]) & (peers[quantity] > 0)]


def trade_match(cdf: pd.DataFrame) -> Optional[dict]:
    """The peers a case's sweep records are put beside for time to accuracy: ``label``,
    peer ``case``, ``quantity`` (the peers' column), ``ours`` (our record column), ``t``
    (our output time), ``peers`` (their usable rows at that time), ``csv``. Sweeps match
    peers.toml's [[sweep]] entries (exact solution and channel length: the domain-mean
    depth at the entry's t); otherwise a [[case]] entry of the same exact solution, at
    the earliest output time the peers also have (``same_time``: the peers' errors grow
    with time, so the earliest is the least favourable to SPH) or our last one (steady)."""
    if cdf.empty:
        return None
    rec = cdf.iloc[0].to_dict()
    pcase = peer_case(rec)
    if pcase is not None:
        m = PEER_MATCH[pcase]
        peers = pd.read_csv(data_file("reference", m["csv"]))
        peers = _usable(peers[peers["case"] == pcase], "l1_h")
        return {"label": m.get("trade_label", m["title"]), "case": pcase, "quantity": "l1_h",
                "ours": "l1_h_domain_mean", "t": float(m["t"]), "peers": peers,
                "csv": m["csv"], "metric": "domain-mean L1 of depth (m)"}
    for e in _case_entries():
        if e["exact"] != rec.get("exact") or e["ours"] not in cdf:
            continue
        peers = _read_case_peers(e)
        peers = _usable(peers[peers["case"] == e["case"]], e["quantity"])
        if e.get("same_time"):
            common = sorted(set(cdf["t"].astype(float)) & set(peers["t_end"].astype(float)))
            if not common:
                continue
            t = common[0]
            peers = peers[np.isclose(peers["t_end"].astype(float), t)]
        else:
            t = float(cdf["t"].max())
        return {"label": e.get("trade_label", e["title"]), "case": e["case"],
                "quantity": e["quantity"], "ours": e["ours"], "t": t, "peers": peers,
                "csv": e["csv"], "metric": e.get("trade_metric", e["quantity"])}
    return None


def _peer_name(row) -> str:
    return f"{row['solver']} {str(row['scheme']).split('/')[0]}"


def case_trade(cdf: pd.DataFrame, levels=None) -> pd.DataFrame:
    """The time-to-accuracy rows (:func:`pipeline.compare.trade.trade_rows`) of one
    case's resolution-sweep records, beside its matching peers; empty without a match
    or without two resolutions. Adds the peer's provenance and where our wall times come
    from."""
    from ..compare.trade import LEVELS, trade_rows

    m = trade_match(cdf)
    if m is None or cdf["dx"].nunique() < 2:
        return pd.DataFrame()
    if "Du" in cdf and (cdf["Du"].fillna(0.0) > 0).any():
        return pd.DataFrame()        # diffusion's cost: not the peers' scene (Du = 0)
    ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])].drop_duplicates("key")
    if ours.empty:
        return pd.DataFrame()
    rows = pd.DataFrame(trade_rows(m["label"], ours[m["ours"]], ours["wall_s"], m["peers"],
                                   m["quantity"], levels or LEVELS, x=ours["dx"],
                                   peer_label=_peer_name))
    src = ours["wall_s_source"].fillna("whole run") if "wall_s_source" in ours else \
        pd.Series(["whole run"] * len(ours))
    whole = int((src == "whole run").sum())
    files = int((src == "to output time, files included").sum())
    rows.insert(1, "sph_case", f"{rec_name(cdf)}")
    rows.insert(2, "t", m["t"])
    rows.insert(3, "metric", m["metric"])
    rows["sph_runs"] = len(ours)
    rows["sph_dx_range"] = f"{ours['dx'].max():g} .. {ours['dx'].min():g} m"
    rows["sph_wall"] = ("solve time to output time" if whole == files == 0 else
                        f"files included for {files}, whole run for {whole} of "
                        f"{len(ours)} runs (recorded before files_wall_s_at_output or "
                        "wall_s_at_output)")
    prov = m["peers"].assign(name=m["peers"].apply(_peer_name, axis=1)) \
        .drop_duplicates("name").set_index("name")
    for c in PROVENANCE:
        rows[f"peer_{c}"] = [prov[c].get(n, "not recorded") if c in prov else "not recorded"
                             for n in rows["peer"]]
    rows["peer_table"] = m["csv"]
    return rows


def rec_name(cdf: pd.DataFrame) -> str:
    r = cdf.iloc[0]
    return f"{r.get('scenario', '')}/{r.get('case', '')}"


def trade_section(cdf: pd.DataFrame) -> str:
    """The sweep page's time-to-accuracy table of one case (its own runs)."""
    from ..compare.trade import describe

    tab = case_trade(cdf)
    if tab.empty:
        return ""
    show = pd.DataFrame({
        "error level": tab["level"],
        "SPH": [describe(*v) for v in tab[["sph_s", "sph_status", "sph_best_error",
                                           "sph_best_s"]].to_numpy()],
        "best peer": tab["peer"],
        "peer": [describe(*v) for v in tab[["peer_s", "peer_status", "peer_best_error",
                                            "peer_best_s"]].to_numpy()],
        "SPH / peer": [_ratio_text(r, b) for r, b in tab[["ratio", "ratio_bound"]].to_numpy()],
        "peer version": tab["peer_version"], "peer machine": tab["peer_machine"],
        "peer date": tab["peer_date"]})
    r0 = tab.iloc[0]
    return (f"<h3>Time to accuracy beside the best peer ({html.escape(r0['metric'])}, t = "
            f"{r0['t']:g} s)</h3><p class=\"note\">The wall time to reach each error level, "
            "interpolated log-log along the lower envelope of error against wall time (this "
            "sweep's runs; SUMMARY.md combines every resolution sweep of the case), and the "
            "same on each peer scheme's table, the soonest named; '&lt;=': the cheapest run "
            "is already below the level. " + html.escape(WALL_NOTE) + "</p>"
            + show.to_html(index=False, border=0, classes="tbl", na_rep=""))


def _ratio_text(r, bound) -> str:
    if bound == "?" or not np.isfinite(r):
        return "n/a"
    return f"{'' if bound == '=' else bound + ' '}{r:.3g}"

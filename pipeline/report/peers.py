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
           "case_peers_section", "sweep_peers_section"]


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
        parts.append(img(rel(f, out_dir / job.scenario), "peers"))
        if e.get("table"):
            n = int(df["n_particles"].iloc[0]) if "n_particles" in df else 0
            sel = peers[(peers["case"] == e["case"]) & (peers["n_cells"] == n)]
            rows = [{"solver": f"{r.solver} {r.scheme}", "t": r.t_end, "l1_c_rel": r.l1_c_rel,
                     "c_max": r.cmax, "wall_s": r.wall_s} for r in sel.itertuples()]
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
            parts.insert(len(parts) - 1, f"<h2>Beside the finite-volume peers (case "
                         f"{html.escape(e['case'])})</h2><p>{html.escape(e.get('note', ''))}</p>")
    return "\n".join(parts)


def sweep_peers_section(cdf: pd.DataFrame, case: str, applies: bool, base: str,
                        sdir: pathlib.Path, peers: pd.DataFrame, peers_csv: pathlib.Path,
                        log) -> list[str]:
    """The sweep page's domain-mean depth (and C) error against dx and wall time, beside
    the matching peers of peers.toml where there are."""
    if "l1_h_domain_mean" not in cdf or not np.isfinite(cdf["l1_h_domain_mean"]).any():
        return []
    pcase = peer_case(cdf.iloc[0].to_dict())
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
    f3 = figures.peer_figure(ours, pp, "wall_s", "l1_h_domain_mean", "l1_h",
                             f"{base}_peers_wall.png", f"{case}: speed-accuracy trade{ptitle}",
                             "wall time of the solve (s)", ylab)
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
                     "shared 2-core machine: compare ratios and orders of magnitude (ours are "
                     "whole-run solve times from run.json; a short run's includes numba's "
                     "first-call overhead). Lines join resolutions in order of dx. Like "
                     "is plotted with like: the peers' l1_h is a domain mean, so ours is "
                     "l1_h_domain_mean.</p>")
    return parts

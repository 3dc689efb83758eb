"""Build the HTML reports: run a profile, measure every run, write pages and a summary.

``build_reports(profile, data_dir, out_dir)`` runs what the profile asks for (through
:func:`pipeline.sweep.run_sweep`; finished runs on disk are skipped), measures every run
with :mod:`pipeline.compare`, and writes

* ``<out_dir>/index.html`` -- the headline table, links to every page, failed runs;
* ``<out_dir>/<scenario>/<case>.html`` -- profiles against the exact solution at each
  output time, error norms, mass drift, min/max C, particles, steps, wall time, terms;
  front (Ritter) or middle depth, shock and contact (Stoker);
* ``<out_dir>/<scenario>/sweep_<name>.html`` -- error against dx (fitted order) and
  against wall time, with the finite-volume peers on the same axes where comparable;
* ``<out_dir>/SUMMARY.md`` -- the headline numbers as text and the build time;
* ``<out_dir>/metrics.csv`` and ``<out_dir>/runs.csv`` -- every record and run row.

The peers' table (cases A and B of the project's ``fv_peers.csv``) ships as package data
in ``pipeline/report/reference/`` and is copied to ``<data_dir>/reference/``, which the
report then reads.
"""
from __future__ import annotations

import datetime as _dt
import html
import importlib.resources
import json
import math
import os
import pathlib
import re
import shutil
import time
from typing import Any, Callable, Optional

import numpy as np
import pandas as pd

from ..compare import convergence_table, fit_order, run_metrics, self_convergence
from . import figures
from .runs import PROFILES, Job, plan_jobs, run_jobs

__all__ = ["PROFILES", "PEER_MATCH", "build_reports", "copy_reference", "load_peers"]

#: Which peer case (``fv_peers.csv`` column ``case``) a run compares with: the exact
#: solution, the channel length L (m) and the output time t (s) must all match.
PEER_MATCH: dict[str, dict[str, Any]] = {
    "A": {"exact": "ritter", "L": 50.0, "t": 2.0, "title": "dry dam break (Ritter)"},
    "B": {"exact": "stoker", "L": 2000.0, "t": 50.0, "title": "wet dam break (Stoker)"},
}
PEERS_CSV = "fv_peers_dambreak.csv"
#: cases C (top hat) and D (bump) of the peers' table, for the case pages of cases 1 and 4
PEERS_ADVECTION_CSV = "fv_peers_tophat_bump.csv"

#: Column notes shown under the tables (units and definitions).
COLUMN_NOTES = {
    "t": "output time (s)",
    "dx": "initial particle spacing numerics.dx (m)",
    "n_particles": "fluid particles",
    "steps": "time steps of the whole run (all output times)",
    "wall_s": "solve wall time of the whole run (s), from run.json (for short runs it "
              "includes numba's first-call overhead in a fresh process)",
    "l1_h, l2_h, linf_h": "depth errors on the output grid: relative L1 sum|h-he|/sum he, "
                          "relative L2, Linf max|h-he| (m); dry grid points count as h = 0. "
                          "Ritter: over the exact wetted region; Stoker: over the disturbed "
                          "reach [x0 + head t - margin, x0 + shock t + margin]",
    "l1_u, l2_u, linf_u": "velocity errors, the same way (relative to sum|u_exact|; Linf in m/s)",
    "l1_c, l2_c, linf_c": "concentration errors on the grid (relative; Linf in kg/m³); "
                          "exact_applies_c = False where Du > 0 (the Du = 0 solution is then "
                          "only a guide)",
    "l1_h_domain_mean": "mean absolute depth error over the whole channel grid, dry = 0 (m): "
                        "the finite-volume peers' l1_h",
    "mass_drift": "solute mass drift (M(t) - M(0)) / M(0)",
    "c_min, c_max": "min and max C over the particles (kg/m³)",
    "c_exact_kept": "every particle's C equals its initial value exactly",
    "h_min": "min depth over the particles (m)",
    "volume_drift": "water volume drift (V(t) - V(0)) / V(0)",
    "front_*": "wet/dry front: largest particle x and largest grid x with h > 1e-3 m, "
               "against the exact x0 + 2 c0 t (m; _dx: in units of dx)",
    "h_m, h_m_rel_err": "middle-state depth: median particle depth between the fan tail "
                        "+ 10 m and the shock - 10 m (m), and its relative error",
    "shock_*": "first x past the fan tail where the grid depth falls below (h_m + h_R)/2 "
               "(interpolated between grid points), error in m and in dx",
    "contact_*": "where the particles' C (sorted by x) first falls below (C_L + C_R)/2 "
                 "(interpolated between particles), error in m and in dx",
}

_CSS = """
body { font-family: sans-serif; max-width: 1150px; margin: 1.5em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table.tbl { border-collapse: collapse; font-size: 0.82em; margin: 0.6em 0; }
table.tbl th, table.tbl td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
table.tbl th { background: #f0f0f0; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.4em 0; }
.note { color: #555; font-size: 0.88em; }
.bad { color: #a00; }
dl.notes { font-size: 0.82em; color: #444; } dl.notes dt { font-weight: bold; }
code { background: #f6f6f6; padding: 0 3px; }
"""

_CASE_COLUMNS = ["t", "dx", "n_particles", "steps", "wall_s", "l1_h", "l2_h", "linf_h",
                 "l1_u", "l2_u", "linf_u", "l1_c", "l2_c", "linf_c", "exact_applies_c",
                 "l1_h_domain_mean", "mass_drift", "c_min", "c_max", "c_exact_kept", "h_min",
                 "volume_drift"]
_RITTER_COLUMNS = ["t", "dx", "front_exact", "front_particle", "front_err_particle",
                   "front_err_particle_dx", "front_grid", "front_err_grid",
                   "front_err_grid_dx", "c_exact_kept"]
_LAKE_COLUMNS = ["t", "dx", "max_u", "linf_u", "eta_dev", "linf_eta"]
_STOKER_COLUMNS = ["t", "dx", "h_m_exact", "h_m", "h_m_rel_err", "shock_exact", "shock_x",
                   "shock_err", "shock_err_dx", "contact_exact", "contact_x", "contact_err",
                   "contact_err_dx", "exact_applies_c", "reach_lo", "reach_hi"]


# --------------------------------------------------------------------------- helpers

def _f(v, fmt: str = ".3g") -> str:
    if v is None:
        return "n/a"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    try:
        fv = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(fv):
        return "n/a"
    return format(fv, fmt)


def _table(df: pd.DataFrame, columns: Optional[list] = None) -> str:
    if df is None or df.empty:
        return '<p class="note">(none)</p>'
    if columns is not None:
        df = df[[c for c in columns if c in df.columns]]
    df = df.copy()
    for c in df.columns:
        if df[c].dtype == object:
            df[c] = df[c].map(lambda v: "" if v is None or (isinstance(v, float) and
                                                           math.isnan(v)) else v)
    return df.to_html(index=False, border=0, classes="tbl", na_rep="",
                      float_format=lambda v: format(v, ".4g"), escape=True)


def _notes(keys) -> str:
    items = "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(COLUMN_NOTES[k])}</dd>"
                    for k in keys if k in COLUMN_NOTES)
    return f'<dl class="notes">{items}</dl>' if items else ""


def _page(title: str, body: str, up: Optional[str] = None) -> str:
    nav = f'<p><a href="{html.escape(up)}">&larr; index</a></p>' if up else ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"{nav}<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def _write(path: pathlib.Path, text: str, log) -> pathlib.Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    log(f"writing {path}")
    return path


def _rel(target, start_dir) -> str:
    return pathlib.Path(os.path.relpath(target, start_dir)).as_posix()


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s))


def _img(src: str, alt: str) -> str:
    return f'<p><img src="{html.escape(src)}" alt="{html.escape(alt)}"></p>'


# --------------------------------------------------------------------------- reference

def copy_reference(data_dir) -> pathlib.Path:
    """Copy the packaged peers' table and its README into ``<data_dir>/reference/``;
    return the CSV path there."""
    dest = pathlib.Path(data_dir) / "reference"
    dest.mkdir(parents=True, exist_ok=True)
    src = importlib.resources.files("pipeline.report") / "reference"
    for name, out in ((PEERS_CSV, PEERS_CSV), (PEERS_ADVECTION_CSV, PEERS_ADVECTION_CSV),
                      ("README.md", "README.md")):
        with importlib.resources.as_file(src / name) as p:
            shutil.copyfile(p, dest / out)
    return dest / PEERS_CSV


def load_peers(csv_path) -> pd.DataFrame:
    """The peers' table with ``dx = L / n_cells``, a plot ``label`` and ``ok`` (not
    failed, finite l1_h)."""
    df = pd.read_csv(csv_path)
    length = df["case"].map({k: v["L"] for k, v in PEER_MATCH.items()})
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


def _peer_case(rec) -> Optional[str]:
    for k, m in PEER_MATCH.items():
        if rec.get("exact") == m["exact"] and abs(float(rec.get("L", math.nan)) - m["L"]) < 1e-9:
            return k
    return None


# --------------------------------------------------------------------------- measuring

class _Measured:
    """Metrics of every run the jobs produced (each run measured once)."""

    def __init__(self, log):
        self.by_dir: dict[str, list[dict]] = {}
        self.failed: list[dict] = []
        self.log = log
        self._sf: dict[str, Any] = {}

    def scene(self, job: Job, case: str):
        from pipeline.scenario import load_scenario

        key = str(job.path)
        if key not in self._sf:
            self._sf[key] = load_scenario(job.path)
        return self._sf[key].cases.get(case)

    def measure(self, job: Job) -> pd.DataFrame:
        rows = []
        if job.error:
            self.failed.append({"scenario": job.scenario, "case": ", ".join(job.cases or []),
                                "sweep": job.name if job.kind == "sweep" else "", "key": "",
                                "error": job.error})
        for _, r in job.rows.iterrows():
            d = str(r["run_dir"])
            if r["status"] == "failed":
                self.failed.append({"scenario": r["scenario"], "case": r["case"],
                                    "sweep": r.get("sweep", ""), "key": r["key"],
                                    "error": r.get("error", "") or _json_error(d)})
                continue
            if d not in self.by_dir:
                try:
                    recs = list(run_metrics(d, self.scene(job, r["case"])).values())
                except Exception as exc:  # noqa: BLE001 - listed as failed
                    self.failed.append({"scenario": r["scenario"], "case": r["case"],
                                        "sweep": r.get("sweep", ""), "key": r["key"],
                                        "error": f"metrics: {type(exc).__name__}: {exc}"})
                    recs = []
                self.by_dir[d] = recs
            for rec in self.by_dir[d]:
                rows.append({**rec, **{k: r[k] for k in r.index
                                       if k not in rec and k not in ("status", "error")}})
        return pd.DataFrame(rows)


def _json_error(run_dir) -> str:
    try:
        return json.loads((pathlib.Path(run_dir) / "run.json").read_text()).get("error") or ""
    except (OSError, ValueError):
        return ""


# --------------------------------------------------------------------------- pages

#: sweeps whose pages get the station quantities: scenario -> (stations, thresholds)
SENSITIVITY = {"sensitivity_unit_step": ({"S3": 3000.0, "S5": 5000.0}, (0.5, 0.05))}


def _sensitivity_section(job, out_dir: pathlib.Path, log):
    """Station quantities of a Du sweep: tables per threshold and a figure."""
    from ..compare.sensitivity import sensitivity_figure, sensitivity_table

    stations, thresholds = SENSITIVITY[job.scenario]
    swept = [c for c in job.rows.columns if "." in c]
    parts = [f"<h2>{html.escape(job.scenario)} / sweep {html.escape(job.name)}</h2>"]
    lines = [f"## Sensitivity: {job.scenario} / sweep {job.name}", ""]
    for thr in thresholds:
        tab = sensitivity_table(job.rows, stations, threshold=thr)
        cols = swept + ["station", "x", "peak", "t_peak", "arrival", "duration", "still_above",
                        "leading_edge_final"]
        cols = [c for c in cols if c in tab]
        fig = out_dir / "sensitivity" / f"{_slug(job.scenario)}_{_slug(job.name)}_{thr:g}.png"
        fig.parent.mkdir(parents=True, exist_ok=True)
        if swept:
            sensitivity_figure(tab, swept[0], fig)
            log(f"writing {fig}")
            parts.append(_img(_rel(fig, out_dir), f"station quantities, threshold {thr:g}"))
        parts.append(f"<h3>Threshold C = {thr:g} kg/m³</h3>" + _table(tab, cols))
        for _, r in tab.iterrows():
            lines.append(f"- threshold {thr:g}, {', '.join(f'{k} = {r[k]:g}' for k in swept)}, "
                         f"{r['station']}: peak {_f(r['peak'], '.3g')}, arrival "
                         f"{_f(r['arrival'], '.4g')} s, duration {_f(r['duration'], '.4g')} s")
    lines.append("")
    return "\n".join(parts), lines


TARGETS = (0.1, 0.01, 0.001)


def cheapest_runs(cdf: pd.DataFrame, quantity: str = None) -> pd.DataFrame:
    """The speed-accuracy question a user asks: per output time and error target (10 %,
    1 %, 0.1 %), the run of least wall time whose relative L1 error is at or below it.
    The quantity is depth (l1_h) where the case has it, else the concentration."""
    if quantity is None:
        quantity = "l1_h" if "l1_h" in cdf and cdf["l1_h"].notna().any() else "l1_c"
    if quantity not in cdf:
        return pd.DataFrame()
    rows = []
    for t, g in cdf.groupby("t"):
        for target in TARGETS:
            ok = g[g[quantity] <= target]
            if ok.empty:
                rows.append({"quantity": quantity, "target": target, "t": t, "dx": np.nan,
                             "error": np.nan, "wall_s": np.nan})
            else:
                r = ok.loc[ok["wall_s"].idxmin()]
                rows.append({"quantity": quantity, "target": target, "t": t, "dx": r["dx"],
                             "error": r[quantity], "wall_s": r["wall_s"]})
    return pd.DataFrame(rows)


def _advection_peers_figure(pcase, peers, ours, y_peer, y_ours, path, title, ylabel):
    """Error against cells/particles and against wall time: the peers (case C or D of the
    peers' table) as lines per scheme, this project's run(s) as black points."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    axes = fig.subplots(1, 2)
    pp = peers[(peers["case"] == pcase) & np.isfinite(peers[y_peer]) & (peers[y_peer] > 0)]
    for xcol, ax, xlabel in (("n_cells", axes[0], "cells / particles"),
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    return path


def _read_advection_peers() -> pd.DataFrame:
    src = importlib.resources.files("pipeline.report") / "reference" / PEERS_ADVECTION_CSV
    with importlib.resources.as_file(src) as path:
        return pd.read_csv(path)


def _bump_peers(df: pd.DataFrame, job, out_dir: pathlib.Path, log) -> str:
    """Case 4 beside the peers (case D: steady depth of the Goutal-Maurel bump)."""
    peers = _read_advection_peers()
    if "l1_h_domain_mean" not in df:
        return ""
    ours = df[df["t"] == df["t"].max()]
    path = out_dir / job.scenario / "figures" / f"{_slug(job.name)}_peers.png"
    f = _advection_peers_figure("D", peers, ours, "l1_h", "l1_h_domain_mean", path,
                                "case 4: steady depth error beside the finite-volume peers (case D)",
                                "(1/L) Σ|h - h_exact| dx (m)")
    log(f"writing {f}")
    return ("<h2>Beside the finite-volume peers (case D)</h2><p>Domain-mean absolute depth "
            "error of the steady flow, as the peers report it; their notes give the jump "
            "positions (data/reference/).</p>" + _img(_rel(f, out_dir / job.scenario), "peers"))


def _tophat_peers(df: pd.DataFrame, measured, job=None, out_dir=None, log=print) -> str:
    """Case 1 beside the finite-volume peers (case C of the peers' table, 100 cells =
    this run's 100 particles), measured the same way: sum|C - C_exact| / sum|C_exact|."""
    import importlib.resources

    src = importlib.resources.files("pipeline.report") / "reference" / PEERS_ADVECTION_CSV
    with importlib.resources.as_file(src) as path:
        peers = pd.read_csv(path)
    n = int(df["n_particles"].iloc[0]) if "n_particles" in df else 100
    peers = peers[(peers["case"] == "C") & (peers["n_cells"] == n)]
    rows = [{"solver": f"{r.solver} {r.scheme}", "t": r.t_end, "l1_c_rel": r.l1_c_rel,
             "c_max": r.cmax, "wall_s": r.wall_s} for r in peers.itertuples()]
    for r in df.itertuples():
        rows.append({"solver": "SPH (this project), particles", "t": r.t,
                     "l1_c_rel": getattr(r, "l1_c_particles", np.nan), "c_max": r.c_max,
                     "wall_s": r.wall_s})
        rows.append({"solver": "SPH (this project), output grid", "t": r.t,
                     "l1_c_rel": r.l1_c, "c_max": getattr(r, "c_peak_grid", np.nan),
                     "wall_s": r.wall_s})
    table = pd.DataFrame(rows).sort_values(["t", "l1_c_rel"])
    fig_html = ""
    if job is not None:
        allp = _read_advection_peers()
        allp = allp[allp["t_end"] == float(df["t"].max())]
        ours = df[df["t"] == df["t"].max()]
        path = out_dir / job.scenario / "figures" / f"{_slug(job.name)}_peers.png"
        f = _advection_peers_figure("C", allp, ours, "l1_c_rel", "l1_c", path,
                                    f"case 1 at t = {df['t'].max():g} s: grid C error beside "
                                    "the finite-volume peers (at the particles it is 0)",
                                    "sum|C - C_exact| / sum|C_exact|")
        log(f"writing {f}")
        fig_html = _img(_rel(f, out_dir / job.scenario), "peers")
    return (fig_html + f"<h2>Beside the finite-volume peers ({n} cells / particles)</h2>"
            "<p>Relative L1 of C, sum|C - C_exact| / sum|C_exact|; the peers on their cells "
            "(PyClaw, ANUGA; data/reference/), this project at the particles and on the "
            "output grid. Wall times from different runs of a shared 2-core machine: compare "
            "orders of magnitude.</p>" + table.to_html(index=False, float_format=lambda v: f"{v:.4g}"))


def _case_page(job: Job, df: pd.DataFrame, out_dir: pathlib.Path, profile_name: str,
               measured: _Measured, log) -> tuple[pathlib.Path, dict]:
    sdir = out_dir / job.scenario
    page = sdir / f"{_slug(job.name)}.html"
    scene = measured.scene(job, job.name)
    parts = []
    title = f"{job.scenario}: case {job.name}"
    if scene is not None and scene.description:
        parts.append(f"<p>{html.escape(scene.description)}</p>")
    exact = scene.compare.exact if scene is not None else None
    parts.append(f"<p>Exact solution: <b>{html.escape(str(exact))}</b>. Profile "
                 f"<code>{html.escape(profile_name)}</code>"
                 + (": overrides " + ", ".join(f"<code>{html.escape(k)} = {html.escape(str(v))}"
                                               f"</code>" for k, v in job.overrides.items())
                    if job.overrides else ": the scenario's own values") + ".</p>")
    headline: dict = {"scenario": job.scenario, "case": job.name, "exact": exact,
                      "page": page, "records": []}
    failed = job.rows[job.rows["status"] == "failed"] if job.rows is not None else None
    if job.error:
        parts.append(f'<p class="bad">This case could not run: {html.escape(job.error)}</p>')
    if failed is not None and not failed.empty:
        parts.append('<h2 class="bad">Failed run</h2>' + _table(failed, ["key", "error"]))
    if df.empty:
        parts.append('<p class="bad">No finished run to show.</p>')
        _write(page, _page(title, "\n".join(parts), "../index.html"), log)
        return page, headline
    df = df.sort_values("t")
    first = df.iloc[0]
    terms = str(first.get("terms", ""))
    parts.append(f"<p>dx = {_f(first['dx'])} m, output grid spacing "
                 f"{_f(first.get('grid_dx'))} m, {_f(first.get('n_particles'), 'g')} particles, "
                 f"{_f(first.get('steps'), 'g')} steps, {_f(first['wall_s'])} s wall time. Run "
                 f"<a href=\"{html.escape(_rel(pathlib.Path(first['run_dir']) / 'run.json', sdir))}\">"
                 f"{html.escape(str(first['key']))}</a>.</p>")
    parts.append("<h2>Terms the run used</h2><ul>" + "".join(
        f"<li><code>{html.escape(t.strip())}</code></li>" for t in terms.split(",") if t.strip())
        + "</ul>")
    parts.append("<h2>Errors and diagnostics</h2>" + _table(df, _CASE_COLUMNS))
    if exact == "tophat":
        parts.append(_tophat_peers(df, measured, job, out_dir, log))
    if exact == "bump":
        parts.append(_bump_peers(df, job, out_dir, log))
    if exact == "lake_at_rest":
        parts.append("<h2>Lake at rest: the exact solution is the initial state</h2>"
                     "<p>max_u: largest particle speed (m/s); linf_u: on the grid; eta_dev: "
                     "largest change of a particle's free surface since t = 0 (m); linf_eta: "
                     "on the grid.</p>" + _table(df, _LAKE_COLUMNS))
    if exact == "ritter":
        parts.append("<h2>Wet/dry front against the exact front x0 + 2 c0 t</h2>"
                     + _table(df, _RITTER_COLUMNS))
    elif exact == "stoker":
        parts.append("<h2>Middle state, shock and contact</h2>" + _table(df, _STOKER_COLUMNS))
        if not bool(first.get("exact_applies_c", True)):
            parts.append(f'<p class="note">Du = {_f(first.get("Du"))} m²/s: the contact is '
                         "diffused; no closed form covers C, so its position and C errors "
                         "are measured against the Du = 0 solution only as a guide "
                         "(exact_applies_c = False). The resolution sweep's finest run is "
                         "the reference for C where a sweep covers this case.</p>")
    parts.append(_notes(["t", "dx", "l1_h, l2_h, linf_h", "l1_u, l2_u, linf_u",
                         "l1_c, l2_c, linf_c", "l1_h_domain_mean", "mass_drift", "c_min, c_max",
                         "c_exact_kept", "h_min", "volume_drift"]
                        + (["front_*"] if exact == "ritter" else [])
                        + (["h_m, h_m_rel_err", "shock_*", "contact_*"] if exact == "stoker"
                           else [])))
    parts.append("<h2>Profiles</h2>")
    for _, rec in df.iterrows():
        t = float(rec["t"])
        fig = sdir / "figures" / f"{_slug(job.name)}_t{_slug(f'{t:g}')}.png"
        figures.profile_figure(rec["run_dir"], t, exact, rec.to_dict(), fig,
                               title=f"{job.scenario} / {job.name}, dx = {rec['dx']:g} m")
        log(f"writing {fig}")
        parts.append(_img(_rel(fig, sdir), f"profiles of {job.name} at t = {t:g} s"))
    parts.append('<p class="note">Lines: SPH fields interpolated on the output grid; '
                 "markers: the particles; black: the exact solution. Dotted verticals: exact "
                 "shock and contact (Stoker) or exact, particle and grid fronts (Ritter).</p>")
    headline["records"] = df.to_dict("records")
    _write(page, _page(title, "\n".join(parts), "../index.html"), log)
    return page, headline


def _first_tracer(df: pd.DataFrame) -> Optional[str]:
    names = [c[len("Du_"):] for c in df.columns if c.startswith("Du_")]
    return names[0] if names else None


def _conv_all(df: pd.DataFrame, quantities) -> pd.DataFrame:
    parts = [convergence_table(df, q) for q in quantities if q in df.columns]
    parts = [p for p in parts if not p.empty]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _sweep_page(job: Job, df: pd.DataFrame, out_dir: pathlib.Path, peers: pd.DataFrame,
                peers_csv: pathlib.Path, log) -> tuple[pathlib.Path, dict]:
    sdir = out_dir / job.scenario
    page = sdir / f"sweep_{_slug(job.name)}.html"
    title = f"{job.scenario}: sweep {job.name}"
    parts = [f"<p>{html.escape(job.description)}</p>" if job.description else ""]
    rows = job.rows if job.rows is not None else pd.DataFrame()
    swept = [c for c in rows.columns if c not in ("scenario", "case", "sweep", "key", "status",
                                                   "error", "wall_s", "run_dir")]
    if job.values is not None:
        parts.append('<p class="note">Ad-hoc sweep of the report profile: '
                     + ", ".join(f"<code>{html.escape(k)}</code> = {html.escape(str(v))}"
                                 for k, v in job.values.items()) + ".</p>")
    if job.error:
        parts.append(f'<p class="bad">This sweep could not run: {html.escape(job.error)}</p>')
    parts.append("<h2>Runs</h2>" + _table(rows, ["case"] + swept + ["status", "wall_s", "key",
                                                                     "error"]))
    summary: dict = {"scenario": job.scenario, "sweep": job.name, "page": page, "cases": {}}
    if df.empty:
        parts.append('<p class="bad">No finished run to show.</p>')
        _write(page, _page(title, "\n".join(parts), "../index.html"), log)
        return page, summary
    by_dx = "numerics.dx" in swept or df["dx"].nunique() > 1
    for case, cdf in df.groupby("case", sort=False):
        cdf = cdf.sort_values(["t", "dx"], ascending=[True, False])
        exact = cdf["exact"].iloc[0]
        applies = bool(cdf.get("exact_applies_c", pd.Series([False])).fillna(False).all())
        parts.append(f"<h2>Case {html.escape(str(case))} (exact: {html.escape(str(exact))})</h2>")
        parts.append(_table(cdf, ["t", "dx", "n_particles", "steps", "wall_s", "l1_h", "l2_h",
                                  "linf_h", "l1_u", "l1_c", "exact_applies_c",
                                  "l1_h_domain_mean", "l1_c_domain_mean", "mass_drift", "c_min",
                                  "c_max", "h_m_rel_err", "shock_err_dx", "contact_err_dx",
                                  "front_err_particle", "front_err_grid"]))
        quantities = ["l1_h", "l2_h", "linf_h", "l1_u", "l1_h_domain_mean"]
        if applies:
            quantities.insert(4, "l1_c")
        if exact in ("tophat", "unit_step"):
            quantities = ["l1_c", "l2_c", "linf_c"]
        conv = _conv_all(cdf, quantities)
        summary["cases"][case] = {"exact": exact, "conv": conv, "records": cdf}
        if not by_dx:
            parts.append('<p class="note">This sweep does not vary the resolution: no orders.</p>')
            keys = [k for k in swept if k in job.rows.columns]
            if keys and "key" in cdf:
                have = [k for k in keys if k in cdf]
                bk = cdf if len(have) == len(keys) else cdf.drop(columns=have).merge(
                    job.rows[["key"] + keys].drop_duplicates("key"), on="key")
                cols = keys + [c for c in ("t", "l1_h", "l1_u", "l1_c", "steps", "wall_s")
                               if c in bk and bk[c].notna().any()]
                bk = bk.sort_values(["t"] + keys)[cols]
                summary["cases"][case]["by_key"] = bk
                parts.append("<h3>Error and wall time against the swept value</h3>"
                             + _table(bk, cols))
            continue
        parts.append("<h3>Observed orders (coarse to fine)</h3>" + _table(conv))
        cheap = cheapest_runs(cdf)
        summary["cases"][case]["cheapest"] = cheap
        if not cheap.empty:
            parts.append("<h3>The cheapest run that reaches an error</h3><p>For each output "
                         "time, the run of least wall time whose error is at or below the "
                         "target (none: no run of the sweep reaches it).</p>" + _table(
                             cheap, list(cheap.columns)))
        base = sdir / "figures" / f"sweep_{_slug(job.name)}_{_slug(case)}"
        advection = exact in ("tophat", "unit_step")
        if advection:   # uniform flow: the errors are in C (at the particles they can be 0)
            sets = {"L1 C on the grid": convergence_table(cdf, "l1_c")}
        else:
            sets = {"L1 h": convergence_table(cdf, "l1_h"), "L1 u": convergence_table(cdf, "l1_u")}
        if applies and not advection:
            sets["L1 C"] = convergence_table(cdf, "l1_c")
        f1 = figures.sweep_error_figure(sets, f"{base}_errors.png",
                                        f"{job.scenario} / {case}: relative errors against dx")
        log(f"writing {f1}")
        parts.append(_img(_rel(f1, sdir), "relative errors against dx"))

        if "l1_h_domain_mean" not in cdf or not np.isfinite(cdf["l1_h_domain_mean"]).any():
            continue            # the peers' figures compare depth errors (cases A and B)
        pcase = _peer_case(cdf.iloc[0].to_dict())
        ours = cdf
        pp = pd.DataFrame()
        ptitle = ""
        if pcase is not None:
            m = PEER_MATCH[pcase]
            ours = cdf[np.isclose(cdf["t"].astype(float), m["t"])]
            pp = peers[(peers["case"] == pcase) & peers["ok"]]
            ptitle = f" and finite-volume peers (case {pcase}, t = {m['t']:g} s)"
            if ours.empty:
                ours, pp, ptitle = cdf, pd.DataFrame(), ""
        f2 = figures.peer_figure(ours, pp, "dx", "l1_h_domain_mean", "l1_h", f"{base}_peers_dx.png",
                                 f"{case}: domain-mean |h - h_exact|{ptitle}",
                                 "dx: particle spacing or cell size (m)",
                                 "(1/L) Σ|h - h_exact| dx (m)", fit=True)
        f3 = figures.peer_figure(ours, pp, "wall_s", "l1_h_domain_mean", "l1_h",
                                 f"{base}_peers_wall.png",
                                 f"{case}: speed-accuracy trade{ptitle}",
                                 "wall time of the solve (s)", "(1/L) Σ|h - h_exact| dx (m)")
        for f in (f2, f3):
            log(f"writing {f}")
        parts.append(_img(_rel(f2, sdir), "domain-mean depth error against dx"))
        parts.append(_img(_rel(f3, sdir), "domain-mean depth error against wall time"))
        if pcase == "B" and applies and "l1_c_domain_mean" in ours:
            f4 = figures.peer_figure(ours, pp[np.isfinite(pp["l1_c"])] if not pp.empty else pp,
                                     "dx", "l1_c_domain_mean", "l1_c",
                                     f"{base}_peers_c.png",
                                     f"{case}: domain-mean |C - C_exact|{ptitle}",
                                     "dx: particle spacing or cell size (m)",
                                     "(1/L) Σ|C - C_exact| dx (kg/m³)", fit=True)
            log(f"writing {f4}")
            parts.append(_img(_rel(f4, sdir), "domain-mean concentration error against dx"))
        if pcase is not None:
            parts.append(f'<p class="note">Peers: {html.escape(PEER_MATCH[pcase]["title"])} '
                         "from <a href=\"" + html.escape(_rel(peers_csv, sdir)) + "\">"
                         f"{html.escape(peers_csv.name)}</a> (see its "
                         "<a href=\"" + html.escape(_rel(peers_csv.parent / "README.md", sdir))
                         + "\">README</a>); their wall times are solve times on one core of a "
                         "shared 2-core machine: compare ratios and orders of magnitude (ours are "
                         "whole-run solve times from run.json; a short run's includes numba's "
                         "first-call overhead). Lines join resolutions in order of dx. Like "
                         "is plotted with like: the peers' l1_h is a domain mean, so ours is "
                         "l1_h_domain_mean.</p>")
        tracer = _first_tracer(cdf)
        if not applies and tracer and cdf["dx"].nunique() > 1:
            sc = self_convergence(cdf, tracer)
            if not sc.empty:
                summary["cases"][case]["self_c"] = sc
                parts.append("<h3>C against the finest run (no exact solution for Du &gt; 0)"
                             "</h3>" + _table(sc))
    parts.append(_notes(["l1_h, l2_h, linf_h", "l1_u, l2_u, linf_u", "l1_c, l2_c, linf_c",
                         "l1_h_domain_mean"]))
    _write(page, _page(title, "\n".join(p for p in parts if p), "../index.html"), log)
    return page, summary


# --------------------------------------------------------------------------- summary

def _case_lines(h: dict) -> list[str]:
    lines = [f"### {h['scenario']} / {h['case']} (exact: {h['exact']})", ""]
    if not h["records"]:
        lines += ["No finished run.", ""]
        return lines
    for r in h["records"]:
        if h["exact"] in ("tophat", "unit_step"):
            lines.append(
                f"- t = {_f(r['t'], 'g')} s, dx = {_f(r['dx'], 'g')} m: L1 C at the particles "
                f"{_f(r.get('l1_c_particles'))}, on the grid {_f(r.get('l1_c'))} (grid peak "
                f"{_f(r.get('c_peak_grid'), '.4g')}); C in [{_f(r.get('c_min'), '.4g')}, "
                f"{_f(r.get('c_max'), '.4g')}]; grid Peclet {_f(r.get('peclet'), 'g')}; depth and "
                f"velocity uniform to {_f(r.get('h_uniformity'))} / {_f(r.get('u_uniformity'))}; "
                f"solute balance residual {_f(r.get('balance_residual'))}; "
                f"{_f(r.get('n_particles'), 'g')} particles, {_f(r.get('steps'), 'g')} steps, "
                f"wall {_f(r.get('wall_s'))} s")
            continue
        if h["exact"] == "bump":
            lines.append(
                f"- t = {_f(r['t'], 'g')} s, dx = {_f(r['dx'], 'g')} m: L1 h = {_f(r.get('l1_h'))}, "
                f"L1 u = {_f(r.get('l1_u'))}; jump at {_f(r.get('jump_x'), '.4g')} m (exact "
                f"{_f(r.get('jump_exact'), '.4g')}, error {_f(r.get('jump_err'))} m); discharge "
                f"uniform to {_f(r.get('q_uniformity'))} away from the jump; L1 C at the particles "
                f"{_f(r.get('l1_c_particles'))}; C in [{_f(r.get('c_min'), '.4g')}, "
                f"{_f(r.get('c_max'), '.4g')}]; {_f(r.get('n_particles'), 'g')} particles, "
                f"{_f(r.get('steps'), 'g')} steps, wall {_f(r.get('wall_s'))} s")
            continue
        if h["exact"] == "lake_at_rest":
            lines.append(
                f"- t = {_f(r['t'], 'g')} s, dx = {_f(r['dx'], 'g')} m: max |u| particles "
                f"{_f(r.get('max_u'))} m/s, grid {_f(r.get('linf_u'))} m/s; free-surface change "
                f"since t = 0: particles {_f(r.get('eta_dev'))} m, grid {_f(r.get('linf_eta'))} m; "
                f"{_f(r.get('n_particles'), 'g')} particles, {_f(r.get('steps'), 'g')} steps, "
                f"wall {_f(r.get('wall_s'))} s")
            continue
        s = (f"- t = {_f(r['t'], 'g')} s, dx = {_f(r['dx'], 'g')} m: L1 h = {_f(r.get('l1_h'))}, "
             f"L1 u = {_f(r.get('l1_u'))}, L1 C = {_f(r.get('l1_c'))}"
             + ("" if r.get("exact_applies_c", True) else " (Du > 0: exact Du = 0 only a guide)"))
        if h["exact"] == "ritter":
            s += (f"; front error: particle {_f(r.get('front_err_particle'))} m, grid (h > 1e-3) "
                  f"{_f(r.get('front_err_grid'))} m; C kept exactly: {_f(r.get('c_exact_kept'))}")
        elif h["exact"] == "stoker":
            s += (f"; middle depth {_f(r.get('h_m'), '.4g')} m (exact {_f(r.get('h_m_exact'), '.4g')}, "
                  f"rel. error {_f(r.get('h_m_rel_err'))}); shock error {_f(r.get('shock_err'))} m "
                  f"({_f(r.get('shock_err_dx'))} dx); contact error {_f(r.get('contact_err'))} m "
                  f"({_f(r.get('contact_err_dx'))} dx)")
        s += (f"; solute mass drift {_f(r.get('mass_drift'))}; C in [{_f(r.get('c_min'), '.4g')}, "
              f"{_f(r.get('c_max'), '.4g')}]; {_f(r.get('n_particles'), 'g')} particles, "
              f"{_f(r.get('steps'), 'g')} steps, wall {_f(r.get('wall_s'))} s")
        lines.append(s)
    lines.append("")
    return lines


def _sweep_lines(s: dict) -> list[str]:
    lines = [f"### {s['scenario']} / sweep {s['sweep']}", ""]
    if not s["cases"]:
        lines += ["No finished run.", ""]
    for case, c in s["cases"].items():
        conv = c["conv"]
        lines.append(f"Case {case} (exact: {c['exact']}):")
        lines.append("")
        bk = c.get("by_key")
        if bk is not None and not bk.empty:
            lines.append("| " + " | ".join(bk.columns) + " |")
            lines.append("|" + "---|" * len(bk.columns))
            for _, r in bk.iterrows():
                lines.append("| " + " | ".join(_f(r[k], ".4g") for k in bk.columns) + " |")
            lines.append("")
            continue
        if conv is None or conv.empty:
            lines += ["(no errors)", ""]
            continue
        lines.append("| quantity | t (s) | dx (m) | error | observed order | fitted order |")
        lines.append("|---|---|---|---|---|---|")
        for _, r in conv.iterrows():
            lines.append(f"| {r['quantity']} | {_f(r['t'], 'g')} | {_f(r['dx'], 'g')} | "
                         f"{_f(r['error'], '.4g')} | {_f(r['observed_order'], '.3f')} | "
                         f"{_f(r['fitted_order'], '.3f')} |")
        lines.append("")
        cheap = c.get("cheapest")
        if cheap is not None and not cheap.empty:
            lines.append("Cheapest run reaching an error: " + "; ".join(
                f"{r['quantity']} <= {r['target']:g} at t = {_f(r['t'], 'g')} s: "
                + (f"dx = {_f(r['dx'], 'g')} m ({_f(r['wall_s'])} s)" if np.isfinite(r['dx'])
                   else "none")
                for _, r in cheap.iterrows()))
            lines.append("")
        sc = c.get("self_c")
        if sc is not None and not sc.empty:
            lines.append("C against the finest run (Du > 0): " + "; ".join(
                f"t = {_f(r['t'], 'g')} s, dx = {_f(r['dx'], 'g')} m: {_f(r['error'], '.4g')}"
                for _, r in sc.iterrows()))
            lines.append("")
    return lines


# --------------------------------------------------------------------------- public

def build_reports(profile="default", data_dir="data", out_dir="reports", *,
                  scenarios_dir=None, scheduler=None, n_workers=None, progress=None,
                  log: Callable[[str], None] = None) -> pathlib.Path:
    """Run ``profile`` (a name of :data:`PROFILES` or a profile dict), measure the runs
    and write the reports; return the path of ``<out_dir>/index.html``.

    Runs live in ``<data_dir>/runs`` (finished runs are reused); ``scenarios_dir``
    defaults to ``scenarios/`` in the working directory, else the one next to the
    package. ``scheduler``/``n_workers``/``progress`` go to ``run_sweep``."""
    t_start = time.perf_counter()

    def _log(msg):
        print(msg, flush=True)

    log = log or _log
    data_dir = pathlib.Path(data_dir)
    out_dir = pathlib.Path(out_dir)
    runs_dir = data_dir / "runs"
    if scenarios_dir is None:
        scenarios_dir = pathlib.Path("scenarios")
        if not scenarios_dir.is_dir():
            scenarios_dir = pathlib.Path(__file__).resolve().parents[2] / "scenarios"
    profile_name = profile if isinstance(profile, str) else str(profile.get("name", "custom"))
    if isinstance(profile, str) and profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; profiles: {', '.join(PROFILES)}")
    spec = PROFILES[profile] if isinstance(profile, str) else profile
    log(f"report profile {profile_name}: {spec.get('description', '')}")

    peers_csv = copy_reference(data_dir)
    peers = load_peers(peers_csv)
    jobs = plan_jobs(spec, scenarios_dir)
    t_run = time.perf_counter()
    run_jobs(jobs, runs_dir, scheduler=scheduler, n_workers=n_workers, progress=progress,
             log=log)
    run_s = time.perf_counter() - t_run

    measured = _Measured(log)
    case_heads, sweep_heads, all_rows, all_metrics, sens_parts = [], [], [], [], []
    for job in jobs:
        df = measured.measure(job)
        if job.rows is not None and not job.rows.empty:
            all_rows.append(job.rows.assign(job=job.label, job_kind=job.kind))
        if not df.empty:
            all_metrics.append(df.assign(job=job.label, job_kind=job.kind))
        if job.kind == "case":
            _, h = _case_page(job, df, out_dir, profile_name, measured, log)
            case_heads.append(h)
        else:
            _, s = _sweep_page(job, df, out_dir, peers, peers_csv, log)
            sweep_heads.append(s)
            if job.scenario in SENSITIVITY and job.rows is not None:
                sens_parts.append(_sensitivity_section(job, out_dir, log))

    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = pd.concat(all_metrics, ignore_index=True) if all_metrics else pd.DataFrame()
    runs = pd.concat(all_rows, ignore_index=True) if all_rows else pd.DataFrame()
    metrics.to_csv(out_dir / "metrics.csv", index=False)
    runs.to_csv(out_dir / "runs.csv", index=False)
    log(f"writing {out_dir / 'metrics.csv'}")
    failed = pd.DataFrame(measured.failed, columns=["scenario", "case", "sweep", "key", "error"])
    total_s = time.perf_counter() - t_start
    stamp = _dt.datetime.now().replace(microsecond=0).isoformat(sep=" ")

    # ---- index.html
    parts = [f"<p>Profile <code>{html.escape(profile_name)}</code>: "
             f"{html.escape(spec.get('description', ''))}</p>",
             f"<p class=\"note\">Built {html.escape(stamp)} in {total_s:.1f} s "
             f"(runs {run_s:.1f} s). Runs under <code>{html.escape(str(runs_dir))}</code>; "
             f"<a href=\"SUMMARY.md\">SUMMARY.md</a>, <a href=\"metrics.csv\">metrics.csv</a>, "
             f"<a href=\"runs.csv\">runs.csv</a>.</p>"]
    parts.append("<h2>Cases</h2>")
    head_rows = []
    for h in case_heads:
        link = f'<a href="{html.escape(_rel(h["page"], out_dir))}">{html.escape(h["case"])}</a>'
        if not h["records"]:
            head_rows.append({"scenario": h["scenario"], "case": link, "exact": h["exact"],
                              "status": "no finished run"})
        for r in h["records"]:
            head_rows.append({
                "scenario": h["scenario"], "case": link, "exact": h["exact"], "t": r["t"],
                "dx": r["dx"], "l1_h": r.get("l1_h"), "l1_u": r.get("l1_u"),
                "l1_c": r.get("l1_c"), "front_err_particle": r.get("front_err_particle"),
                "h_m_rel_err": r.get("h_m_rel_err"), "shock_err_dx": r.get("shock_err_dx"),
                "contact_err_dx": r.get("contact_err_dx"), "mass_drift": r.get("mass_drift"),
                "c_min": r.get("c_min"), "c_max": r.get("c_max"), "wall_s": r.get("wall_s"),
                "status": "completed"})
    hdf = pd.DataFrame(head_rows)
    if hdf.empty:
        parts.append('<p class="note">(none)</p>')
    else:
        parts.append(hdf.to_html(index=False, border=0, classes="tbl", na_rep="", escape=False,
                                 float_format=lambda v: format(v, ".4g")))
    parts.append("<h2>Sweeps</h2><ul>")
    for s in sweep_heads:
        orders = []
        for case, c in s["cases"].items():
            conv = c["conv"]
            if conv is not None and not conv.empty:
                for t, g in conv[conv["quantity"] == "l1_h"].groupby("t"):
                    orders.append(f"{case} t = {t:g} s: L1 h order {_f(g['fitted_order'].iloc[0], '.2f')}")
        parts.append(f'<li><a href="{html.escape(_rel(s["page"], out_dir))}">'
                     f"{html.escape(s['scenario'])} / {html.escape(s['sweep'])}</a>"
                     + (": " + html.escape("; ".join(orders)) if orders else "") + "</li>")
    parts.append("</ul>" if sweep_heads else "<li>(none)</li></ul>")
    if sens_parts:
        sens = _write(out_dir / "sensitivity.html",
                      _page("Sensitivity", "\n".join(p for p, _ in sens_parts), "index.html"), log)
        parts.append(f'<h2>Sensitivity</h2><p><a href="{html.escape(_rel(sens, out_dir))}">'
                     "Peak, arrival and duration above a threshold at stations, and the leading "
                     "edge, against Du</a></p>")
    cal_lines = []
    if spec.get("calibration", True):
        from .calibration import calibration_page

        body, cal_lines = calibration_page(out_dir, log, scenarios_dir)
        cal = _write(out_dir / "calibration.html", _page("Calibration", body, "index.html"), log)
        parts.append(f'<h2>Calibration</h2><p><a href="{html.escape(_rel(cal, out_dir))}">'
                     "Du fitted to the case 2 stations and to the paper's case 3 leading edges"
                     "</a></p>")
    parts.append("<h2>Failed runs</h2>")
    parts.append(_table(failed) if not failed.empty else '<p class="note">None.</p>')
    parts.append("<h2>Reference</h2><p>Finite-volume peers: "
                 f"<a href=\"{html.escape(_rel(peers_csv, out_dir))}\">{html.escape(peers_csv.name)}"
                 f"</a> (<a href=\"{html.escape(_rel(peers_csv.parent / 'README.md', out_dir))}\">"
                 "provenance</a>).</p>")
    parts.append(_notes(list(COLUMN_NOTES)))
    index = _write(out_dir / "index.html", _page("SPH shallow water + solute transport: reports",
                                                 "\n".join(parts)), log)

    # ---- SUMMARY.md
    md = [f"# Reports, profile `{profile_name}`", "",
          spec.get("description", ""), "",
          f"Built {stamp}; total build time {total_s:.1f} s (runs {run_s:.1f} s).", "",
          "## Cases", ""]
    for h in case_heads:
        md += _case_lines(h)
    md += ["## Sweeps", ""]
    if not sweep_heads:
        md += ["(none)", ""]
    for s in sweep_heads:
        md += _sweep_lines(s)
    for _, lines in sens_parts:
        md += lines
    md += cal_lines
    md += ["## Failed runs", ""]
    if failed.empty:
        md += ["None.", ""]
    else:
        for _, r in failed.iterrows():
            md.append(f"- {r['scenario']} / {r['case']} {('(sweep ' + str(r['sweep']) + ')') if r['sweep'] else ''}"
                      f" {r['key']}: {r['error']}")
        md.append("")
    _write(out_dir / "SUMMARY.md", "\n".join(md), log)
    total_s = time.perf_counter() - t_start
    log(f"reports built in {total_s:.1f} s: {index}")
    return index

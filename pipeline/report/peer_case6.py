"""A case page's peer measured beside us in one run (``bench/bench_anuga_case6.py``: ANUGA
and this solver on case 6, depth error against a finer ANUGA run and wall time).

``data/report/peers.toml`` says which: a ``[[measured]]`` entry names the ``scenario`` and
its ``cases``, the committed table ``csv`` in ``data/reference/`` and the file name
``fresh`` that the bench writes under the report directory by default (``reports/``); a
fresh run there is shown in place of the committed one."""
from __future__ import annotations

import html
import pathlib

import numpy as np
import pandas as pd

from . import figures
from .data import data_file, report_config
from .layout import img, rel, slug, table

__all__ = ["measured_peers_section"]

_SHOWN = ["method", "scheme", "resolution_m", "n", "steps", "wall_s", "cpu_s", "rel_l1_ref",
          "rel_l1_successive", "vol_err", "asym_max", "h_min", "notes"]


def _entries(scenario: str, case: str) -> list[dict]:
    return [e for e in report_config("peers").get("measured", [])
            if e.get("scenario") == scenario and case in e.get("cases", [case])]


def _table(entry: dict, out_dir: pathlib.Path) -> tuple[pd.DataFrame, pathlib.Path, bool]:
    fresh = out_dir / entry["fresh"] if entry.get("fresh") else None
    if fresh is not None and fresh.is_file():
        return pd.read_csv(fresh), fresh, True
    path = data_file("reference", entry["csv"])
    return pd.read_csv(path), path, False


def _figure(df: pd.DataFrame, path: pathlib.Path, title: str, dx_run) -> pathlib.Path:
    """rel. L1 against the reference, against wall time and against cells/particles,
    one line per method (the reference run itself, error 0, left out), and each run
    against the next finer one of its method, against the resolution."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(15, 4.4))
    axes = fig.subplots(1, 3)
    ok = df[np.isfinite(df["rel_l1_ref"]) & (df["rel_l1_ref"] > 0)]
    style = {"ANUGA": ("x--", None), "SPH": ("o-", "k")}
    for xcol, ax, xlabel in (("wall_s", axes[0], "wall time of the solve, one thread (s)"),
                             ("n", axes[1], "triangles (ANUGA) or fluid particles at the judged time (SPH)")):
        for method, g in ok.groupby("method"):
            g = g.sort_values(xcol)
            mk, colour = style.get(method, (".-", None))
            ax.plot(g[xcol], g["rel_l1_ref"], mk, color=colour, ms=6,
                    label=f"{method} {str(g['scheme'].iloc[0]).split('/')[0]}")
            for r in g.itertuples():
                ax.annotate(f"{r.resolution_m:g} m", (getattr(r, xcol), r.rel_l1_ref),
                            textcoords="offset points", xytext=(4, 4), fontsize=7)
        if dx_run is not None:
            mine = ok[(ok["method"] == "SPH") & np.isclose(ok["resolution_m"], dx_run)]
            ax.plot(mine[xcol], mine["rel_l1_ref"], "o", mfc="none", mec="r", ms=12,
                    label=f"SPH at this page's dx = {dx_run:g} m")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("rel. L1 of depth vs the reference (-)")
        ax.grid(True, which="both", alpha=0.3)
    ax = axes[2]
    for method, g in df[np.isfinite(df["rel_l1_successive"])
                        & (df["rel_l1_successive"] > 0)].groupby("method"):
        g = g.sort_values("resolution_m")
        mk, colour = style.get(method, (".-", None))
        ax.plot(g["resolution_m"], g["rel_l1_successive"], mk, color=colour, ms=6,
                label=method)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cell size or particle spacing of the coarser run (m)")
    ax.set_ylabel("rel. L1 of depth vs the next finer run (-)")
    ax.set_title("self-convergence (no reference)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
    fig.suptitle(title)
    fig.tight_layout()
    return figures.save(fig, path)


def measured_peers_section(job, df: pd.DataFrame, out_dir: pathlib.Path, log) -> list[str]:
    """The case page's figure and table of each ``[[measured]]`` entry matching the
    job's scenario and case (none: an empty list)."""
    parts = []
    sdir = out_dir / job.scenario
    dx_run = float(df["dx"].iloc[0]) if "dx" in df and not df.empty else None
    for e in _entries(job.scenario, job.name):
        try:
            peers, src, fresh = _table(e, out_dir)
        except FileNotFoundError as err:
            parts.append(f'<p class="bad">{html.escape(str(err))}</p>')
            continue
        first = peers.iloc[0]
        ref = str(first.get("reference", "a finer run"))
        path = sdir / "figures" / f"{slug(job.name)}_measured_{slug(e['csv'])}.png"
        f = _figure(peers, path, f"{job.scenario}: {e.get('title', '')} "
                    f"(depth at t = {first['t_end']:g} s)", dx_run)
        log(f"writing {f}")
        where = ("a fresh run of the bench in the report directory" if fresh else
                 "the committed measurement")
        parts.append(f"<h2>{html.escape(e.get('heading', 'Beside a peer, measured here'))}"
                     "</h2>")
        parts.append(f"<p>{html.escape(e.get('note', ''))} Reference: "
                     f"{html.escape(ref)}; grid {first['grid_dx']:g} m. Source: {where}, "
                     f"<code>{html.escape(rel(src, sdir))}</code>, measured "
                     f"{html.escape(str(first['date']))} on {html.escape(str(first['machine']))} "
                     f"(ANUGA {html.escape(str(first['anuga_version']))}).</p>")
        parts.append(img(rel(f, sdir), "depth error against wall time beside the peer"))
        parts.append(table(peers, _SHOWN))
    return parts

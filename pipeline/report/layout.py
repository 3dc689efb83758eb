"""Pieces of the report pages: number formatting, tables, column notes, the page frame,
atomic writes, relative links."""
from __future__ import annotations

import html
import math
import os
import pathlib
import re
from typing import Mapping, Optional

import numpy as np
import pandas as pd

#: Column notes shown under the tables (units and definitions).
COLUMN_NOTES = {
    "t": "output time (s)",
    "dx": "initial particle spacing numerics.dx (m)",
    "n_particles": "fluid particles",
    "steps": "time steps of the whole run (all output times)",
    "wall_s": "solve time of the run up to this output time (s): relaxation and steps from "
              "the start, less the time spent writing the earlier outputs' files (the "
              "peers' wall_s is solve time too); numba compilation excluded in sweeps and "
              "reports (run.json wall_s_at_output - files_wall_s_at_output); in a Runs "
              "table, the whole run",
    "wall_s_run": "wall time of the whole run to its last output time (s), from run.json, "
                  "files included",
    "wall_s_source": "'to output time'; 'to output time, files included' for a run "
                     "recorded before the file time was; 'whole run' for one recorded "
                     "before the per-output clock (then wall_s is the whole run, an upper "
                     "bound)",
    "l1_h, l2_h, linf_h": "depth errors on the output grid: relative L1 sum|h-he|/sum he, "
                          "relative L2, Linf max|h-he| (m); dry grid points count as h = 0; "
                          "over the region the exact solution judges (the exact wetted "
                          "region, or the disturbed reach [head - margin, shock + margin])",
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


# --------------------------------------------------------------------------- helpers

def fmt(v, fmt: str = ".3g") -> str:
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


def table(df: pd.DataFrame, columns: Optional[list] = None) -> str:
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


def notes(keys, extra: Optional[Mapping[str, str]] = None) -> str:
    known = {**COLUMN_NOTES, **(extra or {})}
    items = "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(known[k])}</dd>"
                    for k in keys if k in known)
    return f'<dl class="notes">{items}</dl>' if items else ""


def page(title: str, body: str, up: Optional[str] = None) -> str:
    nav = f'<p><a href="{html.escape(up)}">&larr; index</a></p>' if up else ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"{nav}<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def write(path: pathlib.Path, text: str, log) -> pathlib.Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    log(f"writing {path}")
    return path


def rel(target, start_dir) -> str:
    return pathlib.Path(os.path.relpath(target, start_dir)).as_posix()


def slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s))


def img(src: str, alt: str) -> str:
    return f'<p><img src="{html.escape(src)}" alt="{html.escape(alt)}"></p>'

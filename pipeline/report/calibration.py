"""The calibration page of the reports: Du fitted to the shipped observations.

- case 2 stations (synthetic, made by the exact solution with Du = 3 m^2/s): fitted with the
  SPH solver as forward model (dx = 100 m) and with the exact solution;
- case 3 leading edges (the paper's numbers for "Du = 1e5"): fitted with the exact 2D disk
  solution for several detection thresholds (the paper does not define its threshold).
"""
import functools
import html
import pathlib

import pandas as pd

from ..calibrate import calibrate, forward_exact, forward_solver, load_observations, plot_misfit
from ..calibrate.case3 import threshold_study
from .data import data_file, report_config



def calibration_results(scenarios_dir="scenarios"):
    """(station results by forward model, leading-edge results by threshold), as
    ``data/report/studies.toml`` sets them up."""
    cfg = report_config("studies")["calibration"]
    st, le = cfg["stations"], cfg["leading_edge"]
    obs2 = load_observations(data_file(st["observations"]))
    solver = functools.partial(forward_solver,
                               str(pathlib.Path(scenarios_dir) / f"{st['scenario']}.toml"),
                               st["case"], extra_overrides=tuple(st.get("overrides", ())))
    from distributed import Client, LocalCluster

    from ..warmup import compile_kernels

    compile_kernels()            # workers load the kernels from numba's cache
    # the coarse scan fans out through dask (one solver run per task); the bounded
    # optimiser that refines it is sequential
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        solved = calibrate(obs2, solver, bounds=tuple(st.get("bounds", (0.1, 50.0))),
                           coarse=int(st.get("coarse", 8)), client=client)
    case2 = {"SPH solver, dx = 100 m": solved,
             "exact (Ogata-Banks + slug)": calibrate(obs2, forward_exact)}
    case3 = threshold_study(data_file(le["observations"]))
    return case2, case3


def calibration_page(out_dir, log, scenarios_dir="scenarios"):
    """Write ``calibration.html`` with its misfit figures; return (page, summary lines)."""
    out_dir = pathlib.Path(out_dir)
    fig_dir = out_dir / "calibration"
    fig_dir.mkdir(parents=True, exist_ok=True)
    case2, case3 = calibration_results(scenarios_dir)
    rows, parts, lines = [], [], ["## Calibration", ""]
    parts.append("<h2>Case 2: Du from concentration time series at x = 3000 and 4500 m</h2>"
                 "<p>Observations made by the exact solution with Du = 3.0 m²/s (no noise), "
                 "fitted by a coarse scan and a bounded optimiser in log Du; the band is the "
                 "1-sigma curvature band (it measures noise, not the solver's bias).</p>")
    for i, (name, r) in enumerate(case2.items()):
        f = plot_misfit(r, fig_dir / f"case2_{i}.png", title=f"case 2, {name}")
        log(f"writing {f}")
        rows.append({"forward model": name, "Du (m2/s)": r.Du, "band low": r.band[0],
                     "band high": r.band[1], "RMS misfit": r.misfit_min,
                     "runs": r.n_evaluations, "wall (s)": r.wall_s})
        parts.append(f'<img src="calibration/{pathlib.Path(f).name}" alt="misfit {html.escape(name)}">')
        lines.append(f"- case 2, {name}: Du = {r.Du:.4g} m²/s (band {r.band[0]:.4g}-{r.band[1]:.4g}; "
                     f"true 3.0), RMS misfit {r.misfit_min:.3g}, {r.n_evaluations} runs, {r.wall_s:.1f} s")
    parts.append(pd.DataFrame(rows).to_html(index=False, float_format=lambda v: f"{v:.4g}"))
    parts.append("<h2>Case 3: Du from the paper's leading edges (exact 2D disk solution)</h2>"
                 "<p>The paper labels the series Du = 1e5 m²/s but does not define its "
                 "leading-edge threshold. With Du = 1e5 the exact disk spreads over far more "
                 "than the channel in 50 s (centre value 1e-4), so no threshold of 1e-3 or more "
                 "has an edge at all: the paper's edges correspond to Du of order 1-10 m²/s "
                 "whatever the threshold. Stated, not tuned.</p>")
    rows = []
    for i, (thr, r) in enumerate(case3.items()):
        f = plot_misfit(r, fig_dir / f"case3_{i}.png", title=f"case 3, threshold {thr:g}")
        log(f"writing {f}")
        rows.append({"threshold": thr, "Du (m2/s)": r.Du, "band low": r.band[0],
                     "band high": r.band[1], "RMS misfit (m)": r.misfit_min})
        parts.append(f'<img src="calibration/{pathlib.Path(f).name}" alt="misfit threshold {thr:g}">')
        lines.append(f"- case 3, threshold {thr:g}: Du = {r.Du:.4g} m²/s, RMS misfit "
                     f"{r.misfit_min:.3g} m")
    parts.append(pd.DataFrame(rows).to_html(index=False, float_format=lambda v: f"{v:.4g}"))
    lines.append("")
    return "\n".join(parts), lines

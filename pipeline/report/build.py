"""Build the HTML reports: run a profile, measure every run, write pages and a summary.

``build_reports(profile, data_dir, out_dir)`` runs what the profile asks for (through
:func:`pipeline.sweep.run_sweep`; finished runs on disk are skipped), measures every run
with :mod:`pipeline.compare` (each run judged by its scene's registered exact solution),
and writes

* ``<out_dir>/index.html`` -- the headline table, links to every page, failed runs;
* ``<out_dir>/<scenario>/<case>.html`` -- :mod:`.case_page`;
* ``<out_dir>/<scenario>/sweep_<name>.html`` -- :mod:`.sweep_page`;
* ``<out_dir>/SUMMARY.md`` -- the headline numbers as text (:mod:`.summary`), linking
  the long tables written to ``<out_dir>/tables/*.csv``;
* ``<out_dir>/metrics.csv`` and ``<out_dir>/runs.csv`` -- every record and run row.

Profiles, peers and studies are data under ``data/report/`` (:mod:`.data`); the peers'
tables (``data/reference/``) are copied to ``<data_dir>/reference/`` when the run data
live elsewhere.
"""
from __future__ import annotations

import datetime as _dt
import html
import pathlib
import time
from typing import Callable

import pandas as pd

from .case_page import case_page
from .extremes_page import MODES as EXTREMES_MODES
from .extremes_page import extremes_page
from .layout import COLUMN_NOTES, fmt, notes, page, rel, table, write
from .measured import Measured
from .peers import PEER_MATCH, copy_reference, load_peers
from .runs import PROFILES, plan_jobs, run_jobs
from .sensitivity_page import sensitivity_section, stations_for
from .summary import summary_markdown
from .sweep_page import sweep_page

__all__ = ["PROFILES", "PEER_MATCH", "build_reports", "copy_reference", "load_peers"]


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
    from .runs import SKIPPED

    for line in SKIPPED:
        log(f"profile entry left out (optional): {line}")
    t_run = time.perf_counter()
    run_jobs(jobs, runs_dir, scheduler=scheduler, n_workers=n_workers, progress=progress,
             log=log)
    run_s = time.perf_counter() - t_run

    measured = Measured(log)
    case_heads, sweep_heads, all_rows, all_metrics, sens_parts = [], [], [], [], []
    for job in jobs:
        df = measured.measure(job)
        if job.rows is not None and not job.rows.empty:
            all_rows.append(job.rows.assign(job=job.label, job_kind=job.kind))
        if not df.empty:
            all_metrics.append(df.assign(job=job.label, job_kind=job.kind))
        if job.kind == "case":
            _, h = case_page(job, df, out_dir, profile_name, measured, log)
            case_heads.append(h)
        else:
            _, s = sweep_page(job, df, out_dir, peers, peers_csv, log)
            sweep_heads.append(s)
            if stations_for(job.scenario) and job.rows is not None:
                sens_parts.append(sensitivity_section(job, out_dir, log))

    spill_parts = _spill_pages(jobs, out_dir, measured, log)
    ext_page, ext_lines, ext_head = extremes_page(
        out_dir, spec.get("extremes", EXTREMES_MODES.get(profile_name, "fast")), log)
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
        link = f'<a href="{html.escape(rel(h["page"], out_dir))}">{html.escape(h["case"])}</a>'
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
                    orders.append(f"{case} t = {t:g} s: L1 h order {fmt(g['fitted_order'].iloc[0], '.2f')}")
        parts.append(f'<li><a href="{html.escape(rel(s["page"], out_dir))}">'
                     f"{html.escape(s['scenario'])} / {html.escape(s['sweep'])}</a>"
                     + (": " + html.escape("; ".join(orders)) if orders else "") + "</li>")
    parts.append("</ul>" if sweep_heads else "<li>(none)</li></ul>")
    if sens_parts:
        sens = write(out_dir / "sensitivity.html",
                      page("Sensitivity", "\n".join(p for p, _ in sens_parts), "index.html"), log)
        parts.append(f'<h2>Sensitivity</h2><p><a href="{html.escape(rel(sens, out_dir))}">'
                     "Peak, arrival and duration above a threshold at stations, and the leading "
                     "edge, against Du</a></p>")
    if spill_parts:
        parts.append("<h2>Spill analysis</h2><ul>" + "".join(
            f'<li><a href="{html.escape(rel(p, out_dir))}">{html.escape(scen)}</a>: arrival, '
            "peak and exceedance at receptors, with the uncertainty band over the sweep</li>"
            for scen, p, _ in spill_parts) + "</ul>")
    if ext_page is not None:
        parts.append(f'<h2>Extremes matrix</h2><p><a href="{html.escape(rel(ext_page, out_dir))}">'
                     "Small scenes at the edges of the method's range, each with its check and "
                     f"result</a>: {html.escape(ext_head)}.</p>")
    disp_lines = []
    if spec.get("dispersion", True):
        from .dispersion_page import dispersion_page

        disp, disp_lines = dispersion_page(out_dir, log)
        parts.append(f'<h2>Wave speed on the particle lattice</h2><p><a href="'
                     f'{html.escape(rel(disp, out_dir))}">The speed of small waves against '
                     "sqrt(g d) by the linear analysis of the model, beside the solver's own "
                     "standing waves, and the step's linear stability limit</a></p>")
    cal_lines = []
    if spec.get("calibration", True):
        from .calibration import calibration_page

        body, cal_lines = calibration_page(out_dir, log, scenarios_dir)
        cal = write(out_dir / "calibration.html", page("Calibration", body, "index.html"), log)
        parts.append(f'<h2>Calibration</h2><p><a href="{html.escape(rel(cal, out_dir))}">'
                     "Du fitted to the case 2 stations and to the paper's case 3 leading edges"
                     "</a></p>")
    parts.append("<h2>Failed runs</h2>")
    parts.append(table(failed) if not failed.empty else '<p class="note">None.</p>')
    parts.append("<h2>Reference</h2><p>Finite-volume peers: "
                 f"<a href=\"{html.escape(rel(peers_csv, out_dir))}\">{html.escape(peers_csv.name)}"
                 f"</a> (<a href=\"{html.escape(rel(peers_csv.parent / 'README.md', out_dir))}\">"
                 "provenance</a>).</p>")
    parts.append(notes(list(COLUMN_NOTES)))
    index = write(out_dir / "index.html", page("SPH shallow water + solute transport: reports",
                                                 "\n".join(parts)), log)

    # ---- SUMMARY.md
    sens_lines = [line for _, lines in sens_parts for line in lines]
    sens_lines += [line for _, _, lines in spill_parts for line in lines]
    if ext_lines:
        sens_lines += ["## Extremes matrix", "", *ext_lines, ""]
    md = summary_markdown(profile_name, spec.get("description", ""), stamp, total_s, run_s,
                          case_heads, sweep_heads, sens_lines, cal_lines, failed, out_dir, log,
                          dispersion_lines=disp_lines)
    write(out_dir / "SUMMARY.md", md, log)
    total_s = time.perf_counter() - t_start
    log(f"reports built in {total_s:.1f} s: {index}")
    return index


def _spill_pages(jobs, out_dir, measured, log) -> list:
    """``[(scenario, page, summary lines)]``: the spill page of each scenario file of
    ``data/report/studies.toml``'s ``[spill]`` that the profile ran (:mod:`.spill_page`);
    a page that cannot be made is logged and listed with the failed runs."""
    from .spill_page import spill_page, spill_studies

    out = []
    for scen, entry in spill_studies().items():
        if not any(j.scenario == scen for j in jobs):
            continue
        try:
            path, lines = spill_page(scen, entry, jobs, out_dir, log)
        except Exception as exc:  # noqa: BLE001 - one page's failure is reported, not fatal
            log(f"  spill page {scen} could not be made: {type(exc).__name__}: {exc}")
            measured.failed.append({"scenario": scen, "case": entry.get("case", ""),
                                    "sweep": entry.get("sweep", ""), "key": "",
                                    "error": f"spill page: {type(exc).__name__}: {exc}"})
            continue
        out.append((scen, path, lines))
    return out

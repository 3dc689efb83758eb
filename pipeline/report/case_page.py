"""One page per case: the run, its errors and diagnostics, the sections its exact solution
declares (tables, peers, notes) and the profiles against the exact solution."""
from __future__ import annotations

import html
import pathlib

import pandas as pd

from ..exact import registry
from . import figures
from .layout import fmt, img, notes, page, rel, slug, table, write
from .peer_case6 import measured_peers_section
from .peers import case_peers_section
from .runs import Job

__all__ = ["case_page", "CASE_COLUMNS"]

CASE_COLUMNS = ["t", "dx", "n_particles", "steps", "wall_s", "wall_s_run", "l1_h", "l2_h", "linf_h",
                "l1_u", "l2_u", "linf_u", "l1_c", "l2_c", "linf_c", "exact_applies_c",
                "l1_h_domain_mean", "mass_drift", "c_min", "c_max", "c_exact_kept", "h_min",
                "volume_drift"]
_GENERIC_NOTES = ["t", "dx", "wall_s", "wall_s_run", "wall_s_source", "l1_h, l2_h, linf_h", "l1_u, l2_u, linf_u", "l1_c, l2_c, linf_c",
                  "l1_h_domain_mean", "mass_drift", "c_min, c_max", "c_exact_kept", "h_min",
                  "volume_drift"]


def _spec(exact):
    return registry.get(exact).report if exact else registry.ReportSpec()


def case_page(job: Job, df: pd.DataFrame, out_dir: pathlib.Path, profile_name: str,
              measured, log) -> tuple[pathlib.Path, dict]:
    """Write ``<out_dir>/<scenario>/<case>.html``; return it and the case's headline."""
    sdir = out_dir / job.scenario
    path = sdir / f"{slug(job.name)}.html"
    scene = measured.scene(job, job.name)
    parts = []
    title = f"{job.scenario}: case {job.name}"
    if scene is not None and scene.description:
        parts.append(f"<p>{html.escape(scene.description)}</p>")
    exact = scene.compare.exact if scene is not None else None
    inferred = exact is None and scene is not None and registry.infer(scene) is not None
    if inferred:
        exact = registry.infer(scene)
    given = scene.compare.given() if scene is not None else {}
    sol = registry.get(exact) if exact else None
    spec = _spec(exact)
    shown = html.escape(f"{exact} ({sol.describe()})" if sol else str(exact))
    parts.append(f"<p>Exact solution: <b>{shown}</b>"
                 + (" (inferred from the scene: it names none)" if inferred else "")
                 + (" with " + ", ".join(f"<code>{html.escape(k)} = {html.escape(str(v))}</code>"
                                         for k, v in given.items()) if given else "")
                 + f". Profile <code>{html.escape(profile_name)}</code>"
                 + (": overrides " + ", ".join(f"<code>{html.escape(k)} = {html.escape(str(v))}"
                                               f"</code>" for k, v in job.overrides.items())
                    if job.overrides else ": the scenario's own values") + ".</p>")
    headline: dict = {"scenario": job.scenario, "case": job.name, "exact": exact,
                      "page": path, "records": []}
    failed = job.rows[job.rows["status"] == "failed"] if job.rows is not None else None
    if job.error:
        parts.append(f'<p class="bad">This case could not run: {html.escape(job.error)}</p>')
    if failed is not None and not failed.empty:
        parts.append('<h2 class="bad">Failed run</h2>' + table(failed, ["key", "error"]))
    if df.empty:
        parts.append('<p class="bad">No finished run to show.</p>')
        write(path, page(title, "\n".join(parts), "../index.html"), log)
        return path, headline
    df = df.sort_values("t")
    first = df.iloc[0]
    terms = str(first.get("terms", ""))
    parts.append(f"<p>dx = {fmt(first['dx'])} m, output grid spacing "
                 f"{fmt(first.get('grid_dx'))} m, {fmt(first.get('n_particles'), 'g')} particles, "
                 f"{fmt(first.get('steps'), 'g')} steps, {fmt(first.get('wall_s_run'))} s "
                 f"wall time for the whole run ({_to_times(df)}). Run "
                 f"<a href=\"{html.escape(rel(pathlib.Path(first['run_dir']) / 'run.json', sdir))}\">"
                 f"{html.escape(str(first['key']))}</a>.</p>")
    parts.append("<h2>Terms the run used</h2><ul>" + "".join(
        f"<li><code>{html.escape(t.strip())}</code></li>" for t in terms.split(",") if t.strip())
        + "</ul>")
    parts.append("<h2>Errors and diagnostics</h2>" + table(df, CASE_COLUMNS))
    if spec.peers == "case":
        parts.append(case_peers_section(exact, df, job, out_dir, log))
    parts.extend(measured_peers_section(job, df, out_dir, log))
    for tab in spec.tables:
        note = f"<p>{html.escape(tab.note)}</p>" if tab.note else ""
        parts.append(f"<h2>{html.escape(tab.title)}</h2>{note}" + table(df, list(tab.columns)))
    if "exact_applies_c" in df and not bool(first.get("exact_applies_c", True)):
        parts.append(f'<p class="note">Du = {fmt(first.get("Du"))} m²/s: the tracer is '
                     "diffused; no closed form covers C, so its position and C errors "
                     "are measured against the Du = 0 solution only as a guide "
                     "(exact_applies_c = False). The resolution sweep's finest run is "
                     "the reference for C where a sweep covers this case.</p>")
    parts.append(notes(_GENERIC_NOTES + list(spec.notes), spec.notes))
    if _is_2d(first["run_dir"]):
        parts.extend(_plane_figures(job, df, sdir, exact, given, spec, log))
        headline["records"] = df.to_dict("records")
        write(path, page(title, "\n".join(parts), "../index.html"), log)
        return path, headline
    parts.append("<h2>Profiles</h2>")
    for _, rec in df.iterrows():
        t = float(rec["t"])
        fig = sdir / "figures" / f"{slug(job.name)}_t{slug(f'{t:g}')}.png"
        figures.profile_figure(rec["run_dir"], t, exact, rec.to_dict(), fig,
                               title=f"{job.scenario} / {job.name}, dx = {rec['dx']:g} m",
                               given=given)
        log(f"writing {fig}")
        parts.append(img(rel(fig, sdir), f"profiles of {job.name} at t = {t:g} s"))
    parts.append('<p class="note">Lines: SPH fields interpolated on the output grid; '
                 "markers: the particles; black: the exact solution. "
                 + html.escape(spec.caption) + "</p>")
    headline["records"] = df.to_dict("records")
    write(path, page(title, "\n".join(parts), "../index.html"), log)
    return path, headline


def _to_times(df: pd.DataFrame) -> str:
    """"to t = 50 s: 3.28 s; ..." (each output time's own wall time), or what they are."""
    if "wall_s_source" in df and (df["wall_s_source"] == "whole run").any():
        return "recorded before wall_s_at_output: every output time charged the whole run"
    return "to " + "; ".join(f"t = {fmt(r['t'], 'g')} s: {fmt(r['wall_s'])} s"
                             for _, r in df.iterrows())


def _is_2d(run_dir) -> bool:
    from ..compare import load_run

    try:
        return load_run(run_dir).ndim == 2
    except (FileNotFoundError, ValueError, OSError):
        return False


def _plane_figures(job: Job, df: pd.DataFrame, sdir: pathlib.Path, exact, given, spec,
                   log) -> list[str]:
    """The figures of a 2D case: maps of depth and each tracer at every output time, and
    per judged time the centre line against the exact solution."""
    from . import figures2d

    first = df.iloc[0]
    parts = ["<h2>Maps</h2>"]
    base = sdir / "figures" / f"{slug(job.name)}_map"
    for fig in figures2d.map_figures(first["run_dir"], base,
                                     title=f"{job.scenario} / {job.name}, dx = {first['dx']:g} m"):
        log(f"writing {fig}")
        parts.append(img(rel(fig, sdir), f"map {fig.stem} of {job.name}"))
    parts.append('<p class="note">SPH fields interpolated on the output grid, one panel per '
                 "output time on one colour scale; blank: dry.</p>")
    parts.append("<h2>Centre-line profiles</h2>")
    for _, rec in df.iterrows():
        t = float(rec["t"])
        fig = sdir / "figures" / f"{slug(job.name)}_centre_t{slug(f'{t:g}')}.png"
        figures2d.centreline_figure(rec["run_dir"], t, exact, rec.to_dict(), fig,
                                    title=f"{job.scenario} / {job.name}, dx = {rec['dx']:g} m",
                                    given=given)
        log(f"writing {fig}")
        parts.append(img(rel(fig, sdir), f"centre line of {job.name} at t = {t:g} s"))
    parts.append('<p class="note">Line: the grid along the centre line; markers: particles '
                 "within two particle spacings of it; black: the exact solution where there "
                 "is one. " + html.escape(spec.caption) + "</p>")
    return parts

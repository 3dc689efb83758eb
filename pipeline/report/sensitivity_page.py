"""The sensitivity section of a sweep: station quantities (peak, arrival, duration above
a threshold, leading edge) against the swept value, for the scenario files that
``data/report/studies.toml`` gives stations for."""
from __future__ import annotations

import html
import pathlib
from typing import Optional

from .data import report_config
from .layout import fmt, img, rel, slug, table
from .summary import write_table

__all__ = ["stations_for", "sensitivity_section"]


def stations_for(scenario: str) -> Optional[tuple[dict, tuple]]:
    """``(stations, thresholds)`` of a scenario file's sweeps, or None."""
    entry = report_config("studies").get("sensitivity", {}).get(scenario)
    if not entry:
        return None
    return ({str(k): float(v) for k, v in entry["stations"].items()},
            tuple(float(v) for v in entry.get("thresholds", (0.5,))))


def sensitivity_section(job, out_dir: pathlib.Path, log):
    """``(html, summary lines)``: a table and a figure per threshold; the tables also go
    to CSV files that the summary links."""
    from ..compare.sensitivity import sensitivity_figure, sensitivity_table

    stations, thresholds = stations_for(job.scenario)
    swept = [c for c in job.rows.columns if "." in c]
    parts = [f"<h2>{html.escape(job.scenario)} / sweep {html.escape(job.name)}</h2>"]
    lines = [f"## Sensitivity: {job.scenario} / sweep {job.name}", ""]
    for thr in thresholds:
        tab = sensitivity_table(job.rows, stations, threshold=thr)
        cols = swept + ["station", "x", "peak", "t_peak", "arrival", "duration", "still_above",
                        "leading_edge_final"]
        cols = [c for c in cols if c in tab]
        fig = out_dir / "sensitivity" / f"{slug(job.scenario)}_{slug(job.name)}_{thr:g}.png"
        fig.parent.mkdir(parents=True, exist_ok=True)
        if swept:
            sensitivity_figure(tab, swept[0], fig)
            log(f"writing {fig}")
            parts.append(img(rel(fig, out_dir), f"station quantities, threshold {thr:g}"))
        parts.append(f"<h3>Threshold C = {thr:g} kg/m³</h3>" + table(tab, cols))
        link = write_table(tab[cols], out_dir, f"sensitivity_{job.scenario}_{job.name}_{thr:g}",
                           log)
        heads = []
        if swept and not tab.empty:
            for st, g in tab.groupby("station", sort=False):
                g = g.sort_values(swept[0])
                a, b = g.iloc[0], g.iloc[-1]
                heads.append(f"{st}: arrival {fmt(a['arrival'], '.4g')} → {fmt(b['arrival'], '.4g')} s, "
                             f"peak {fmt(a['peak'], '.3g')} → {fmt(b['peak'], '.3g')}")
            rng = f"{swept[0]} from {fmt(tab[swept[0]].min(), 'g')} to {fmt(tab[swept[0]].max(), 'g')}"
            lines.append(f"- threshold {thr:g} kg/m³, {rng}: " + "; ".join(heads)
                         + f" ([table]({link}))")
        else:
            lines.append(f"- threshold {thr:g} kg/m³: [table]({link})")
    lines.append("")
    return "\n".join(parts), lines

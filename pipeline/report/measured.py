"""Measuring a profile's runs once each (:class:`Measured`), with the compare settings
of the scenario file the job ran."""
from __future__ import annotations

import json
import pathlib
from typing import Any

import pandas as pd

from ..compare import run_metrics
from .runs import Job

__all__ = ["Measured"]


class Measured:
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

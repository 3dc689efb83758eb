"""Tests of ``pipeline.report``: the quick profile end to end, links, failed runs."""
import html.parser
import pathlib
import time

import pandas as pd
import pytest

from pipeline.report import PROFILES, build_reports
from pipeline.report import runs as report_runs

CASES = ("dry_bed", "wet_bed", "wet_bed_du100")


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.img, self.a = [], []

    def handle_starttag(self, tag, attrs):
        d = dict(attrs)
        if tag == "img" and "src" in d:
            self.img.append(d["src"])
        if tag == "a" and "href" in d:
            self.a.append(d["href"])


def _local(target: str) -> bool:
    return not (target.startswith(("http:", "https:", "mailto:", "#", "data:")))


def _check_links(out: pathlib.Path) -> int:
    n = 0
    for page in out.rglob("*.html"):
        p = _Links()
        p.feed(page.read_text(encoding="utf-8"))
        for src in p.img:
            assert _local(src), src
            f = (page.parent / src).resolve()
            assert f.is_file(), f"{page}: missing image {src}"
            assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
            n += 1
        for href in p.a:
            if not _local(href):
                continue
            f = (page.parent / href.split("#")[0]).resolve()
            assert f.exists(), f"{page}: broken link {href}"
    return n


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    root = tmp_path_factory.mktemp("quick")
    t0 = time.perf_counter()
    index = build_reports(profile="quick", data_dir=root / "data", out_dir=root / "reports")
    return root, index, time.perf_counter() - t0


def test_quick_profile_end_to_end(quick):
    root, index, elapsed = quick
    out = root / "reports"
    assert index == out / "index.html" and index.is_file()
    assert (out / "SUMMARY.md").is_file()
    for case in CASES:
        assert (out / "case5_dambreak" / f"{case}.html").is_file()
    assert (out / "case5_dambreak" / "sweep_dx_quick.html").is_file()
    n_img = _check_links(out)
    assert n_img >= len(CASES) + 3          # one profile figure per case and time, sweep figures
    text = index.read_text()
    assert "Failed runs" in text and "dry_bed" in text
    assert elapsed < 120


def test_quick_summary_and_metrics(quick):
    root, _, _ = quick
    out = root / "reports"
    md = (out / "SUMMARY.md").read_text()
    assert "total build time" in md
    for case in CASES:
        assert case in md
    assert "L1 h" in md and "middle depth" in md and "shock error" in md and "contact error" in md
    assert "fitted order" in md
    m = pd.read_csv(out / "metrics.csv")
    assert set(CASES) <= set(m["case"])
    closed = m[m["exact"].isin(["ritter", "stoker"])]          # case 5: walls only
    assert closed["l1_h"].notna().all()
    dry = m[(m["case"] == "dry_bed") & (m["job"] == "case5_dambreak/dry_bed")]
    assert len(dry) == 1 and bool(dry["c_exact_kept"].iloc[0])
    assert closed["mass_drift"].abs().max() < 1e-10
    open_ = m[m["exact"].isin(["tophat", "unit_step"])]        # cases 1, 2: open sections
    assert len(open_) >= 1 and open_["l1_c_particles"].notna().all()
    assert open_["balance_residual"].abs().max() < 1e-10
    # each record is charged its wall time to its output time, never more than the run
    assert set(m["wall_s_source"]) == {"to output time"}
    assert (m["wall_s"] <= m["wall_s_run"]).all()
    # the time-to-accuracy table: 5a's two-point sweep beside peers case A
    assert "Time to accuracy" in md
    tta = pd.read_csv(out / "tables" / "time_to_accuracy.csv")
    assert set(tta["case"]) == {"5a dry-bed dam break (Ritter)"}
    assert list(tta["level"]) == [1e-2, 1e-3, 2e-4]
    assert set(tta["peer_version"]) <= {"Clawpack 5.14.0", "ANUGA 4.2.0"}
    assert (tta["sph_wall"] == "solve time to output time").all()


def test_reference_copy(quick):
    root, _, _ = quick
    ref = root / "data" / "reference"
    peers = pd.read_csv(ref / "fv_peers_dambreak.csv")
    assert set(peers["case"]) == {"A", "B"}
    assert len(peers) > 20
    readme = (ref / "README.md").read_text()
    assert "fv_peers.csv" in readme and "domain-mean" in readme


def test_rebuild_skips_finished_runs_with_fallback(quick, monkeypatch):
    root, _, _ = quick
    monkeypatch.setattr(report_runs, "get_run_sweep",
                        lambda: (report_runs.fallback_run_sweep, False))
    lines = []
    # nothing is run again: every run of the table is "skipped" (a wall-time bound here
    # failed on a loaded machine; speed belongs in bench/)
    index = build_reports(profile="quick", data_dir=root / "data", out_dir=root / "reports2",
                          log=lines.append)
    assert any("fallback" in s for s in lines)
    assert any(s.startswith("running case") for s in lines)
    assert any(s.startswith("writing") for s in lines)
    assert lines[-1].startswith("reports built in")
    runs = pd.read_csv(root / "reports2" / "runs.csv")
    assert set(runs["status"]) == {"skipped"}
    _check_links(index.parent)


def test_failed_runs_are_listed(tmp_path, monkeypatch):
    monkeypatch.setattr(report_runs, "get_run_sweep",
                        lambda: (report_runs.fallback_run_sweep, False))
    profile = {
        "name": "broken",
        "description": "a run that fails and a job with bad input",
        "scenarios": {"case5_dambreak": {
            "cases": {"dry_bed": {"numerics.dx": 2.0, "numerics.max_steps": 1},
                      "wet_bed": {"numerics.dxx": 2.0}},
        }},
    }
    index = build_reports(profile=profile, data_dir=tmp_path / "d", out_dir=tmp_path / "r",
                          log=lambda s: None)
    text = index.read_text()
    assert "max_steps" in text          # the SimulationError message
    assert "dxx" in text                # the ScenarioError of the bad override
    page = (tmp_path / "r" / "case5_dambreak" / "dry_bed.html").read_text()
    assert "Failed run" in page
    assert "max_steps" in (tmp_path / "r" / "SUMMARY.md").read_text()
    _check_links(tmp_path / "r")


def test_profiles_are_data():
    assert {"quick", "default", "full"} <= set(PROFILES)
    default = PROFILES["default"]["scenarios"]["case5_dambreak"]
    assert set(default["cases"]) == set(CASES)
    assert default["sweeps"]["dx_wet"]["cases"] is None        # Du = 0 and Du = 100 (RKL2)
    assert "bump" in PROFILES["default"]["scenarios"]["lake_at_rest"]["cases"]
    jobs = report_runs.plan_jobs("default", pathlib.Path(__file__).resolve().parents[1] / "scenarios")
    kinds = [(j.kind, j.name) for j in jobs]
    assert ("sweep", "dx") in kinds and ("sweep", "dx_wet") in kinds
    full = report_runs.plan_jobs("full", pathlib.Path(__file__).resolve().parents[1] / "scenarios")
    assert {j.name for j in full if j.kind == "sweep"} >= {"dx", "dx_wet"}


def test_each_output_time_is_charged_its_own_wall_time(tmp_path):
    """run.json's wall_s_at_output and the grid file's wall_time agree and grow with the
    output time; the records' wall_s is that less the time spent writing files on the way
    (files_wall_s_at_output); the whole run is wall_s_run. A run recorded before the file
    time is charged its files, one before the per-output clock its whole run, and each
    says so."""
    import json

    import netCDF4
    import numpy as np

    from pipeline.compare import load_run, run_metrics
    from pipeline.runner import run_to_files
    from pipeline.scenario import load_scene

    scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                       ["numerics.dx=4.0", "output.times=[25.0, 50.0, 100.0]"])
    paths = run_to_files(scene, tmp_path, progress=False)
    d = paths["grid"].parent
    summary = json.loads((d / "run.json").read_text())
    at = summary["diagnostics"]["wall_s_at_output"]
    with netCDF4.Dataset(paths["grid"]) as ds:
        w = ds["wall_time"][:].filled(np.nan)
        assert ds["wall_time"].units == "s"
    np.testing.assert_array_equal(w, at)                  # t = 0, 25, 50, 100 s
    assert np.all(np.diff(w) > 0) and w[-1] <= summary["diagnostics"]["wall_s"]
    assert "wall_time" not in load_run(d).grid            # not a field
    # the time in writing files before each output (the writers of the earlier outputs):
    # none before the first, growing after; each record is charged the rest, as the
    # peers' solve times are
    files = summary["diagnostics"]["files_wall_s_at_output"]
    assert files[0] == 0.0 and np.all(np.diff(files) > 0) and np.all(np.array(files) < at)
    recs = run_metrics(d)
    times = sorted(recs)
    np.testing.assert_allclose([recs[t]["wall_s"] for t in times],
                               np.array(at[1:]) - np.array(files[1:]), rtol=0, atol=1e-15)
    assert [recs[t]["wall_s_files"] for t in times] == files[1:]
    assert all(recs[t]["wall_s_run"] == summary["diagnostics"]["wall_s"] for t in times)
    assert {recs[t]["wall_s_source"] for t in times} == {"to output time"}
    # a run recorded before the file time: charged its files
    del summary["diagnostics"]["files_wall_s_at_output"]
    (d / "run.json").write_text(json.dumps(summary))
    mid = run_metrics(d)
    assert [mid[t]["wall_s"] for t in times] == at[1:]
    assert {mid[t]["wall_s_source"] for t in times} == {"to output time, files included"}
    # an old run: no wall_s_at_output in run.json, no wall_time in the grid file
    del summary["diagnostics"]["wall_s_at_output"]
    (d / "run.json").write_text(json.dumps(summary))
    with netCDF4.Dataset(paths["grid"], "a") as ds:
        ds.renameVariable("wall_time", "unused_clock")
    old = run_metrics(d)
    assert {old[t]["wall_s_source"] for t in times} == {"whole run"}
    assert all(old[t]["wall_s"] == summary["diagnostics"]["wall_s"] for t in times)

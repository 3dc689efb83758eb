"""Sweeps through dask: resume after a kill, failed runs, the run table, combine_runs."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.scenario import ScenarioError

PY = sys.executable

# A small 1D dam break: channel [0, 20] m, 1 m of water over [0, 8] m, walls.
# Sweep "du_dx": the dx = 0.5 runs take milliseconds, the dx = 0.0075 runs about 2 s, so
# a kill right after the first run.json appears lands while the fine runs are going.
TINY = """\
title = "tiny dam break"
[[case]]
name = "dam"
[case.domain]
x = [0.0, 20.0]
left = "wall"
right = "wall"
[[case.water]]
x = [0.0, 8.0]
depth = 1.0
[case.tracer.C]
Du = 0.0
[[case.tracer.C.initial]]
x = [0.0, 8.0]
value = 1.0
[case.numerics]
dx = 0.5
[case.output]
times = [0.5, 1.0, 1.5]
t_end = 2.0
grid_dx = 0.1

[[case]]
name = "short"
[case.domain]
x = [0.0, 20.0]
[[case.water]]
x = [0.0, 8.0]
depth = 1.0
[case.numerics]
dx = 0.5
[case.output]
t_end = 0.5

[[sweep]]
name = "du_dx"
cases = ["dam"]
[sweep.values]
"tracer.C.Du" = [0.0, 0.01]
"numerics.dx" = [0.5, 0.0075]

[[sweep]]
name = "steps"
cases = ["dam"]
[sweep.values]
"numerics.max_steps" = [3, 100000]

[[sweep]]
name = "dx"
cases = ["short"]
[sweep.values]
"numerics.dx" = [0.5, 0.25]
"""


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    d = tmp_path_factory.mktemp("scen")
    path = d / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(autouse=True)
def _no_external_scheduler(monkeypatch):
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)


@pytest.fixture(scope="module")
def client():
    """One LocalCluster of two single-threaded processes shared by the in-process tests
    (run_sweep also accepts a Client)."""
    from distributed import Client, LocalCluster

    import logging

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           env={"NUMBA_NUM_THREADS": "1"}, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def _env():
    env = dict(os.environ)
    env.pop("DASK_SCHEDULER_ADDRESS", None)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _run_files(run_dir: Path) -> list[Path]:
    return sorted([run_dir / "run.json", *run_dir.glob("*.nc")])


def _wait_gone(pgid: int, timeout: float = 20.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


# --------------------------------------------------------------------------- resume

def test_sweep_resumes_after_kill(tmp_path, scenario):
    out = tmp_path / "runs"
    cmd = [PY, "-m", "pipeline", "sweep", str(scenario), "--sweep", "du_dx",
           "--out", str(out), "--workers", "2"]
    t0 = time.monotonic()
    with open(tmp_path / "first.log", "wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=_env(),
                                start_new_session=True)
    try:
        first = None
        while time.monotonic() - t0 < 120:
            found = list(out.glob("*/run.json")) if out.exists() else []
            if found:
                first = found
                break
            assert proc.poll() is None, (tmp_path / "first.log").read_text()
            time.sleep(0.02)
        assert first, "no run finished within 120 s"
        t_first = time.monotonic() - t0
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI, its scheduler and its workers
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert _wait_gone(proc.pid), "worker processes survived the kill of their group"

    done = {p.parent.name: p.parent for p in out.glob("*/run.json")}
    assert 1 <= len(done) < 4, f"the kill did not land mid-sweep: {len(done)} runs done"
    for d in done.values():
        assert json.loads((d / "run.json").read_text())["status"] == "completed"
    before = {f: f.stat().st_mtime_ns for d in done.values() for f in _run_files(d)}
    assert len(before) == 3 * len(done)

    t1 = time.monotonic()
    res = subprocess.run(cmd, capture_output=True, text=True, env=_env(), timeout=180)
    t_second = time.monotonic() - t1
    assert res.returncode == 0, res.stdout + res.stderr

    csv = out / "tiny.du_dx.runs.csv"
    assert f"runs table: {csv}" in res.stdout
    table = pd.read_csv(csv, keep_default_na=False)
    assert len(table) == 4
    assert list(table.columns[:8]) == ["scenario", "case", "sweep", "key", "status", "error",
                                       "wall_s", "run_dir"]
    assert list(table.columns[8:]) == ["tracer.C.Du", "numerics.dx"]
    assert sorted(zip(table["tracer.C.Du"], table["numerics.dx"])) == \
        sorted([(0.0, 0.5), (0.0, 0.0075), (0.01, 0.5), (0.01, 0.0075)])
    status = dict(zip(table["key"], table["status"]))
    assert {k for k, s in status.items() if s == "skipped"} == set(done)
    assert {k for k, s in status.items() if s == "completed"} == set(status) - set(done)
    assert (table["sweep"] == "du_dx").all() and (table["error"] == "").all()
    for _, row in table.iterrows():
        d = Path(row["run_dir"])
        summary = json.loads((d / "run.json").read_text())
        assert summary["status"] == "completed"
        assert (d / "grid.nc").is_file() and (d / "particles.nc").is_file()
        assert row["wall_s"] == pytest.approx(summary["diagnostics"]["wall_s"])
    after = {f: f.stat().st_mtime_ns for f in before}
    assert after == before, "a run finished before the kill was rewritten"
    print(f"\nfirst run.json after {t_first:.1f} s ({len(done)} of 4 done at the kill); "
          f"resume {t_second:.1f} s")


# --------------------------------------------------------------------------- failures

def test_failed_run_is_recorded_and_others_complete(tmp_path, scenario, client):
    from pipeline.sweep import run_sweep

    out = tmp_path / "runs"
    table = run_sweep(scenario, "steps", out_dir=out, scheduler=client.scheduler.address,
                      progress=False)
    assert list(table["numerics.max_steps"]) == [3, 100000]
    bad, good = table.iloc[0], table.iloc[1]
    assert bad["status"] == "failed"
    assert "max_steps = 3 reached" in bad["error"]
    assert good["status"] == "completed" and good["error"] == ""
    assert Path(good["run_dir"], "grid.nc").is_file()
    summary = json.loads(Path(bad["run_dir"], "run.json").read_text())
    assert summary["status"] == "failed" and "max_steps" in summary["error"]

    csv = Path(table.attrs["csv"])
    assert csv == out.resolve() / "tiny.steps.runs.csv"
    back = pd.read_csv(csv, keep_default_na=False)
    assert list(back["status"]) == ["failed", "completed"]
    assert "max_steps = 3 reached" in back["error"][0]
    assert not list(out.glob("*.part"))

    # a rerun retries the failed run only
    again = run_sweep(scenario, "steps", out_dir=out, scheduler=client, progress=False)
    assert list(again["status"]) == ["failed", "skipped"]


def test_cases_mode_and_bad_input(tmp_path, scenario, client, monkeypatch):
    from pipeline.sweep import run_sweep

    out = tmp_path / "runs"
    with pytest.raises(ScenarioError, match="no sweep 'nope'"):
        run_sweep(scenario, "nope", out_dir=out)
    with pytest.raises(ScenarioError, match="numerics.dx"):
        run_sweep(scenario, cases=["short"], overrides=["numerics.dx=-1"], out_dir=out)
    with pytest.raises(ScenarioError, match="sweep 'dx' varies"):
        run_sweep(scenario, "dx", overrides=["dx=0.1"], out_dir=out)
    with pytest.raises(ScenarioError, match="cases: dam, short"):
        run_sweep(scenario, cases=["nope"], out_dir=out)
    assert not out.exists()

    # DASK_SCHEDULER_ADDRESS: an existing scheduler instead of a new LocalCluster
    def transitions():
        return client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.transition_counter)

    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", client.scheduler.address)
    n0 = transitions()
    table = run_sweep(scenario, cases=["short"], overrides=["output.t_end=0.25"],
                      out_dir=out, progress=False)
    assert transitions() > n0  # the task went through the existing scheduler
    assert list(table.columns) == ["scenario", "case", "sweep", "key", "status", "error",
                                   "wall_s", "run_dir"]
    assert list(table["status"]) == ["completed"] and table["sweep"][0] == ""
    assert (out / "tiny.cases.runs.csv").is_file()
    summary = json.loads(Path(table["run_dir"][0], "run.json").read_text())
    assert summary["parameters"]["output"]["t_end"] == 0.25


# --------------------------------------------------------------------------- combine

def test_combine_runs(tmp_path, scenario, client):
    import xarray as xr

    from pipeline.sweep import combine_runs, run_sweep

    out = tmp_path / "runs"
    # grid_dx left to dx: the two runs' grids differ, aligned with join="outer"
    table = run_sweep(scenario, "dx", out_dir=out, scheduler=client, progress=False)
    assert list(table["status"]) == ["completed", "completed"]
    ds = combine_runs(table, variable="h")
    assert ds["h"].dims[0] == "numerics.dx"
    assert list(ds["numerics.dx"].values) == [0.5, 0.25]
    assert ds.sizes["x"] == 81  # the union of the 0.5 m and 0.25 m grids on [0, 20]
    with xr.open_dataset(Path(table["run_dir"][1], "grid.nc")) as fine:
        np.testing.assert_allclose(ds["h"].sel({"numerics.dx": 0.25}).values,
                                   fine["h"].values, equal_nan=True)
    coarse = ds["h"].sel({"numerics.dx": 0.5})
    assert np.isnan(coarse.sel(x=0.25).values).all()  # not a point of the 0.5 m grid
    assert np.isfinite(coarse.sel(x=0.5).values).all()

    # fixed output grid: same x for both, from the CSV as well
    table2 = run_sweep(scenario, "dx", overrides=["output.grid_dx=0.25"], out_dir=out,
                       scheduler=client, progress=False)
    ds2 = combine_runs(table2.attrs["csv"])
    assert set(ds2.data_vars) >= {"h", "u"}
    assert ds2.sizes["numerics.dx"] == 2 and ds2.sizes["x"] == 81
    assert np.isfinite(ds2["h"].sel(x=0.25).isel(time=0).values).all()


# --------------------------------------------------------------------------- compile once

def test_workers_load_the_compiled_kernels_and_never_recompile(tmp_path):
    """As run_sweep does: the parent compiles every kernel into numba's cache, then a fresh
    worker process loads them all (no signature compiled there) and its first real run
    compiles nothing either."""
    import logging

    from distributed import Client, LocalCluster

    from pipeline.runner import run_to_files
    from pipeline.scenario import load_scene
    from pipeline.warmup import compile_kernels, kernel_cache_stats

    compile_kernels()
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                           env={"NUMBA_NUM_THREADS": "1"}, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    try:
        fresh = next(iter(c.run(kernel_cache_stats).values()))
        assert all(v == (0, 0) for v in fresh.values())
        wall = next(iter(c.run(compile_kernels).values()))
        warm = next(iter(c.run(kernel_cache_stats).values()))
        assert {k: v for k, v in warm.items() if v[1]} == {}
        loaded = {k.rsplit(".", 1)[1] for k, v in warm.items() if v[0]}
        assert loaded >= {"pair_pass", "bed_at_particles", "diffusion_rate", "kick",
                          "kick_with_friction", "drift", "stable_dt", "mirror_walls",
                          "scatter_sums", "find_crossings", "rkl2_stage", "first_bad_particle"}
        scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed_du100",
                           ["numerics.dx=20.0", "output.times=[20.0]"])
        c.submit(run_to_files, scene, str(tmp_path), False, pure=False).result()
        after = next(iter(c.run(kernel_cache_stats).values()))
        assert {k: v for k, v in after.items() if v[1]} == {}
        print(f"first run in a fresh worker (every kernel from the cache): {wall:.2f} s")
    finally:
        c.close()
        cluster.close()

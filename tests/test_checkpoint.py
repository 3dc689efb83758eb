"""Checkpoints and --resume (issue 9): a run stopped after a checkpoint and resumed writes
the same numbers as a run never stopped (at the same thread count), whether it was
interrupted (KeyboardInterrupt: writers closed as partial files) or killed outright
(SIGKILL: nothing closed), in 1D with open sections and diffusion, in 2D with walls,
particle splitting and the implicit diffusion solve."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from pipeline.runner import run_to_files
from pipeline.scenario import Scene, load_scene
from pipeline.simulation import checkpoint as ck

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: what an interrupted run cannot repeat: the wall clock
CLOCK = {"wall_s", "particle_steps_per_s", "wall_s_at_output", "files_wall_s_at_output",
         "resumed_from_step", "checkpoints_taken"}


def _scene(name, case, *overrides):
    return load_scene(os.path.join(ROOT, "scenarios", name), case, list(overrides))


def assert_same_run(a, b):
    """Every variable of both files and every diagnostic but the clock, bit for bit."""
    for k in ("grid", "particles"):
        with xr.open_dataset(a[k]) as da, xr.open_dataset(b[k]) as db:
            names = [v for v in da.variables if v != "wall_time"]
            assert sorted(names) == sorted(v for v in db.variables if v != "wall_time")
            for v in names:
                assert np.array_equal(da[v].values, db[v].values, equal_nan=True), (k, v)
    ja = json.loads(open(a["summary"]).read())
    jb = json.loads(open(b["summary"]).read())
    assert ja["times"] == jb["times"] and ja["terms"] == jb["terms"]
    for key, val in ja["diagnostics"].items():
        if key not in CLOCK:
            assert jb["diagnostics"][key] == val, key


def _interrupt_after(n):
    """A Checkpoints.save that raises KeyboardInterrupt right after its ``n``-th checkpoint."""
    orig = ck.Checkpoints.save
    taken = []

    def save(cps, sim):
        orig(cps, sim)
        taken.append(sim.step)
        if len(taken) == n:
            raise KeyboardInterrupt

    return save


def _film_merging():
    """A 1 m dam break over a 1e-6 m film carrying a tracer: film particles merge into the
    bore (``sph.merge``) between checkpoints."""
    return Scene.model_validate({
        "name": "film_merging", "domain": {"x": [0.0, 50.0], "left": "wall", "right": "wall"},
        "water": [{"x": [0.0, 25.0], "depth": 1.0}, {"x": [25.0, 50.0], "depth": 1e-6}],
        "tracer": {"C": {"initial": [{"x": [20.0, 30.0], "value": 1.0}]}},
        "numerics": {"dx": 0.25}, "output": {"times": [0.5, 1.0], "grid_dx": 0.25}})


SCENES = [
    ("1d_merging", _film_merging, None, ()),
    ("1d_open_diffusion", "case2_unit_step.toml", "du2", ("numerics.dx=400",)),
    ("2d_walls_splitting", "dambreak_2d.toml", None, ("numerics.dx=0.1",)),
    ("2d_open_implicit", "case3_disk.toml", "du1e5", ("numerics.dx=20", "output.times=[20.0]")),
    # more than simulation.run.SERIAL_BELOW particles: the loops run on every numba thread
    ("2d_threads", "case6_mound.toml", "du10", ("numerics.dx=0.1", "output.times=[0.05, 0.1]")),
]


@pytest.mark.parametrize("label,name,case,overrides", SCENES, ids=[s[0] for s in SCENES])
def test_interrupted_run_resumes_bit_for_bit(tmp_path, monkeypatch, label, name, case, overrides):
    scene = name() if callable(name) else _scene(name, case, *overrides)
    whole = run_to_files(scene, tmp_path / "whole", progress=False)
    if label == "1d_merging":       # merges happen after the resume point too
        d = json.loads(open(whole["summary"]).read())["diagnostics"]
        assert 0 < d["merged_by_output"][1] < d["merged_by_output"][-1]
    monkeypatch.setattr(ck.Checkpoints, "save", _interrupt_after(2))
    with pytest.raises(KeyboardInterrupt):
        run_to_files(scene, tmp_path / "cut", progress=False, checkpoint_every_steps=4)
    monkeypatch.undo()
    run = tmp_path / "cut" / scene.key()
    assert (run / "checkpoint" / ck.STATE).is_file()
    assert json.loads((run / "run.json").read_text())["status"] == "interrupted"
    again = run_to_files(scene, tmp_path / "cut", progress=False, resume=True,
                         checkpoint_every_steps=4)
    assert again["resumed_from"] == 8
    assert_same_run(whole, again)
    assert not (run / "checkpoint").exists()        # a finished run removes its checkpoint


def test_killed_run_resumes_bit_for_bit(tmp_path):
    """``pipeline run`` killed with SIGKILL (no writer closed, no run.json) after its first
    checkpoint; ``pipeline run --resume`` finishes it as if it had never stopped."""
    args = [os.path.join(ROOT, "scenarios", "case5_dambreak.toml"), "--case", "wet_bed",
            "--set", "numerics.dx=1.0"]
    scene = load_scene(args[0], "wet_bed", ["numerics.dx=1.0"])
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "pipeline", "run", *args]
    subprocess.run([*cmd, "--out", str(tmp_path / "whole")], check=True, env=env, cwd=ROOT,
                   capture_output=True)
    out = tmp_path / "cut"
    state = out / scene.key() / "checkpoint" / ck.STATE
    proc = subprocess.Popen([*cmd, "--out", str(out), "--checkpoint-steps", "100"], env=env,
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while not state.is_file() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, "the run ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (out / scene.key() / "run.json").exists()
    r = subprocess.run([*cmd, "--out", str(out), "--resume", "--checkpoint-steps", "100"],
                       env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    assert "resuming from the checkpoint at step" in r.stderr
    d = out / scene.key()
    whole = tmp_path / "whole" / scene.key()
    assert_same_run({"grid": whole / "grid.nc", "particles": whole / "particles.nc",
                     "summary": whole / "run.json"},
                    {"grid": d / "grid.nc", "particles": d / "particles.nc",
                     "summary": d / "run.json"})


def test_checkpoint_of_another_run_is_refused(tmp_path):
    a = _scene("case2_unit_step.toml", "du2", "numerics.dx=400")
    b = _scene("case2_unit_step.toml", "du50", "numerics.dx=400")
    from pipeline.runner import file_writers
    from pipeline.simulation import Simulation

    sim = Simulation(a, progress=False)
    sim.checkpoints = ck.Checkpoints(tmp_path / "checkpoint", every_s=None, every_steps=3)
    sim.max_steps = 10_000

    class Stop(Exception):
        pass

    def stop_after(cps, s):
        ck.save(s, cps.directory)
        raise Stop

    sim.checkpoints.save = stop_after.__get__(sim.checkpoints)
    sim.output_writers.update(file_writers(sim, tmp_path / "out"))
    with pytest.raises(Stop):
        sim.run()
    other = Simulation(b, progress=False)
    with pytest.raises(ck.CheckpointMismatch, match="key"):
        ck.restore(other, tmp_path / "checkpoint")


def test_a_checkpoint_that_cannot_be_written_does_not_stop_the_run(tmp_path, capsys):
    """A state that does not pickle (here a callback holding a lambda): said once, no more
    checkpoints, and the run completes as it would have."""
    from pipeline.simulation import Callback, IterationInterval, Simulation

    scene = _scene("case2_unit_step.toml", "du2", "numerics.dx=400")
    sim = Simulation(scene, progress=False)
    sim.callbacks["unpicklable"] = Callback(lambda s: None, IterationInterval(1))
    sim.checkpoints = ck.Checkpoints(tmp_path / "checkpoint", every_s=None, every_steps=3)
    sim.run()
    assert sim.status == "completed"
    assert "not written" in sim.diagnostics["checkpoint_error"]
    assert capsys.readouterr().err.count("no more checkpoints") == 1
    assert ck.latest(tmp_path / "checkpoint") is None

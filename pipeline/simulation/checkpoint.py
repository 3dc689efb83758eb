"""Checkpoints of a running Simulation, and the resume from one (no physics).

A checkpoint is a directory ``<run dir>/checkpoint/`` holding ``state.pkl`` (the model
with every particle array, scratch array and boundary, diffusion, wall and splitting
state; the step, time and which output stop the loop was working towards; the
diagnostics and callbacks so far; the wall time spent; each writer's own state) and a
copy of each streaming writer's file as it stood (``<writer>.nc``). It is taken between
steps, after every callback of the step, so the state is one the step loop passes
through; a run resumed from it at the same numba thread count takes the same steps and
writes the same numbers as a run never stopped (``tests/test_checkpoint.py``).

Written atomically: the new checkpoint goes to ``checkpoint.tmp/`` (``state.pkl`` last),
the old one is moved aside to ``checkpoint.old/`` and the new one into place, so a run
killed at any moment leaves one complete checkpoint (``latest`` prefers ``checkpoint/``
and falls back to ``checkpoint.old/``). A finished run removes them.

``state.pkl`` is a pickle: load only checkpoints this package wrote (the run key and the
package version are checked before anything is used).
"""
from __future__ import annotations

import os
import pathlib
import pickle
import shutil
import sys
import time as _time

import numba

from .. import __version__

FORMAT = 1
STATE = "state.pkl"
#: a run takes a checkpoint after this many seconds of wall time since the last one
#: (the cost of one is that of pickling the particle arrays and copying the output files:
#: case 6 at dx = 0.05 m, 35k particles, about 0.1 s)
EVERY_S = 300.0


def threads_in_use(sim=None):
    """The numba threads a run may use: ``sim``'s (the caller's setting when its ``run``
    began; a small scene uses one, the same way every time), or, before a run, the
    calling thread's setting, which ``run`` will take."""
    return int(sim.threads_allowed if sim is not None else numba.get_num_threads())


class Checkpoints:
    """Takes checkpoints of a Simulation into ``directory`` every ``every_s`` seconds of
    wall time or every ``every_steps`` steps, whichever comes first (None: never by that
    rule). The step loop asks ``due(sim)`` at the end of every step."""

    def __init__(self, directory, every_s=EVERY_S, every_steps=None):
        self.directory = pathlib.Path(directory)
        self.every_s = None if every_s is None or every_s <= 0 else float(every_s)
        self.every_steps = None if not every_steps else int(every_steps)
        self.taken = 0
        self._last_wall = _time.perf_counter()
        self._last_step = 0

    def due(self, sim):
        if self.every_steps is not None and sim.step - self._last_step >= self.every_steps:
            return True
        return self.every_s is not None and _time.perf_counter() - self._last_wall >= self.every_s

    def save(self, sim):
        """Take a checkpoint now. One that cannot be written (a full disk, a state that
        does not pickle) is said once and checkpoints stop; the run itself goes on."""
        try:
            save(sim, self.directory)
        except (OSError, pickle.PicklingError, AttributeError, TypeError) as exc:
            msg = f"checkpoint at step {sim.step} not written ({exc}); no more checkpoints"
            print(f"warning: {sim.scene.name}: {msg}", file=sys.stderr)
            sim.diagnostics["checkpoint_error"] = msg
            self.every_s = self.every_steps = None
            return
        self.taken += 1
        sim.diagnostics["checkpoints_taken"] = self.taken
        self._last_wall = _time.perf_counter()
        self._last_step = sim.step

    def remove(self):
        for d in _dirs(self.directory):
            shutil.rmtree(d, ignore_errors=True)


def _dirs(directory):
    directory = pathlib.Path(directory)
    return (directory, directory.with_name(directory.name + ".old"),
            directory.with_name(directory.name + ".tmp"))


def save(sim, directory):
    """Write the checkpoint of ``sim`` (between steps) into ``directory``, atomically."""
    final, old, tmp = _dirs(directory)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    writers = {}
    for name, w in sim.output_writers.items():
        writers[name] = w.checkpoint(tmp, name) if hasattr(w, "checkpoint") else w
    state = {
        "format": FORMAT, "version": __version__, "key": sim.scene.key(),
        "threads": threads_in_use(sim),
        "step": sim.step, "time": sim.time, "stop_index": sim.stop_index,
        "times": list(sim.times), "terms": list(sim.terms),
        "diagnostics": sim.diagnostics, "wall_elapsed": _time.perf_counter() - sim.wall0,
        "files_wall": sim.files_wall,
        "model": sim.model, "splitting": sim.splitting, "merging": sim.merging,
        "callbacks": sim.callbacks, "writers": writers,
    }
    part = tmp / (STATE + ".part")
    with open(part, "wb") as f:
        pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(part, tmp / STATE)
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        os.replace(final, old)
    os.replace(tmp, final)
    shutil.rmtree(old, ignore_errors=True)


def latest(directory):
    """The directory of the newest complete checkpoint under ``directory``, or None."""
    final, old, _ = _dirs(directory)
    for d in (final, old):
        if (d / STATE).is_file():
            return d
    return None


class CheckpointMismatch(RuntimeError):
    """A checkpoint that does not belong to this run (another key, version or format)."""


def restore(sim, directory):
    """Put ``sim`` (a Simulation of the same scene, its writers attached, not yet run) in
    the state of the newest checkpoint under ``directory``; returns the checkpoint's
    directory, or None if there is none. The writers reopen their files as they stood."""
    d = latest(directory)
    if d is None:
        return None
    with open(d / STATE, "rb") as f:
        state = pickle.load(f)
    for k, want in (("format", FORMAT), ("version", __version__), ("key", sim.scene.key())):
        if state.get(k) != want:
            raise CheckpointMismatch(f"checkpoint {d}: {k} {state.get(k)!r}, this run {want!r}")
    if state["threads"] != threads_in_use():
        print(f"warning: {sim.scene.name}: resuming with {threads_in_use()} numba threads where "
              f"the checkpoint was taken with {state['threads']}: the sums run in another "
              "order, so the result differs from an uninterrupted run by round-off",
              file=sys.stderr)
    sim.model = state["model"]
    sim.splitting = state["splitting"]
    sim.merging = state["merging"]
    sim.callbacks = state["callbacks"]
    for k in ("step", "time", "stop_index", "times", "terms", "diagnostics"):
        setattr(sim, k, state[k])
    sim.wall_elapsed = state["wall_elapsed"]
    sim.files_wall = state.get("files_wall", 0.0)
    for name, w in sim.output_writers.items():
        saved = state["writers"].get(name)
        if hasattr(w, "restore"):
            w.restore(d, name, saved)
        elif saved is not None:
            sim.output_writers[name] = saved
    sim.resumed = True
    return d

"""Dam breaks in either direction: a scene whose deep side is on the right of the dam is the
mirror image, x -> 2 x0 - x and u -> -u, of one whose deep side is on the left. The
shallow-water equations are invariant under that reflection, so Ritter's and Stoker's
solutions (written for water deep on the left, ``pipeline.exact.dambreak``) give the
mirrored scene's exact state at x as the left-deep state at 2 x0 - x with u negated.

The judges of ``judge_dambreak`` work in the frame where the water runs towards +x: a
left-running scene's run is mirrored (:func:`mirrored_run`), judged with the sides swapped
(:func:`swapped`), and the positions it records are mapped back to the scene's own x
(:func:`unmirror_positions`). Distances stay signed along the flow: a front, shock or
contact error is positive where the simulated one is ahead of the exact one.
"""
from __future__ import annotations

import numpy as np

__all__ = ["EitherDirection", "runs_left", "swapped", "mirrored_run", "unmirror_positions"]

#: the fields of a run's grid and particle records that are velocities along x
VELOCITY_FIELDS = ("u",)
#: the grid's other coordinates (fields are (time, [y,] x): reversed along their last axis)
OTHER_AXES = ("y",)


def runs_left(p) -> bool:
    """Whether the dam break of parameters ``p`` runs towards -x (deeper on the right)."""
    return float(p.h_right or 0.0) > float(p.h_left or 0.0)


def swapped(p):
    """``p`` with its left and right states exchanged (the mirrored scene's Riemann data)."""
    q = p.model_copy(update={"h_left": p.h_right, "h_right": p.h_left,
                             "C_left": p.C_right, "C_right": p.C_left})
    q._scene = getattr(p, "_scene", None)
    return q


def mirrored_run(run, x0: float):
    """The run seen in the mirror about ``x0``: grid x ascending again (fields reversed along
    x, their last axis, on a line or in a plane), particle x reflected, u negated (v, y
    kept). Made once per run and kept on it."""
    cache = getattr(run, "_mirrored", None)
    if cache is not None and cache[0] == x0:
        return cache[1]
    from ..compare.runs import Run

    grid = {}
    for k, v in run.grid.items():
        if k == "x":
            grid[k] = (2.0 * x0 - np.asarray(v))[::-1].copy()
        elif k in OTHER_AXES:
            grid[k] = v
        else:
            a = np.asarray(v)[..., ::-1].copy()
            grid[k] = -a if k in VELOCITY_FIELDS else a
    particles = {}
    for k, v in run.particles.items():
        a = np.asarray(v)
        if k == "x":
            a = 2.0 * x0 - a
        elif k in VELOCITY_FIELDS:
            a = -a
        particles[k] = a
    out = Run(run.path, run.summary, run.times, grid, particles, getattr(run, "_wall_time", None))
    run._mirrored = (x0, out)
    return out


def unmirror_positions(rec: dict, x0: float, keys, ranges=()) -> None:
    """Map positions recorded in the mirror back to the scene's x: each of ``keys`` present
    in ``rec`` with a number becomes 2 x0 - value; each ``(lo, hi)`` pair of ``ranges`` is
    reflected and exchanged (lo stays the lower end)."""
    for key in keys:
        v = rec.get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            rec[key] = 2.0 * x0 - float(v)
    for lo, hi in ranges:
        if lo in rec and hi in rec:
            rec[lo], rec[hi] = 2.0 * x0 - float(rec[hi]), 2.0 * x0 - float(rec[lo])


class EitherDirection:
    """Mixin of an exact solution written for water deep on the left (``_profiles``,
    ``_metrics``): its ``profiles`` and ``metrics`` for either direction, a left-running
    break (``h_right > h_left``) judged in the mirror about ``x0``."""

    #: the positions (m) ``_metrics`` records, per tracer too (``key_<name>``)
    positions: tuple = ()
    #: the (lo, hi) pairs of positions ``_metrics`` records
    ranges: tuple = ()

    def profiles(self, p, x, t, tracer=None):
        if not runs_left(p):
            return self._profiles(p, np.asarray(x, float), t, tracer)
        h, u, c = self._profiles(swapped(p), 2.0 * p.x0 - np.asarray(x, float), t, tracer)
        return h, -u, c

    def metrics(self, rec, run, i, t, p):
        if not runs_left(p):
            self._metrics(rec, run, i, t, p)
            rec["direction"] = 1
            return
        self._metrics(rec, mirrored_run(run, p.x0), i, t, swapped(p))
        names = run.tracer_names
        unmirror_positions(rec, p.x0, self.positions + tuple(
            f"{k}_{n}" for k in self.positions for n in names), self.ranges)
        for a, b in [("h_left", "h_right"), ("C_left", "C_right")] + [
                (f"C_left_{n}", f"C_right_{n}") for n in names]:
            if a in rec and b in rec:
                rec[a], rec[b] = rec[b], rec[a]
        rec["direction"] = -1

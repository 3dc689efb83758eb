"""The rectangular dam break over a dry bed in the plane (``scenarios/dambreak_2d.toml``),
judged by two exact properties of the flow rather than by the grid's centre-line norm
(that one is in ``tests/test_plane.py``):

- Ritter's particle paths. A fluid element starting at rest at ``a < x0`` is reached by the
  rarefaction head at ``t_a = (x0 - a) / c0`` and then follows
  ``x - x0 = 2 c0 t - 3 c0 t_a^(1/3) t^(2/3)`` (from ``dx/dt = u = 2/3 (c0 + (x - x0)/t)``).
  The particle columns away from the tip move along these paths: measured at dx = 0.05 m,
  t = 0.5 s, within 0.26 dx for every column starting 3.5 dx or more behind the dam (the
  four front columns lag 0.2 - 1.9 dx: a particle is the centre of its mass, and the
  front's mass centre trails the wet tip). So the depth errors of the centre line (depth
  5 % high over 2.25 - 3 m, issue 8) are not mass held back: the particles are where the
  water is, and what reads high is the kernel sum of their arrangement.
- Scale invariance. Over a flat frictionless bed the dam break has no length scale but dx:
  the run at dx/2 to t/2 is the run at dx to t shrunk by 2 about the dam (until the head
  reaches the back wall). Measured: column positions agree to 4e-3 dx. The centre-line
  error is therefore a function of c0 t / dx alone (the rel. L1 differs only through its
  denominator, the still column behind the head).
"""
import math
import tempfile

import numpy as np

from pipeline.output import read_particles
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

DAM2D = "scenarios/dambreak_2d.toml"
X0, H0, G = 2.0, 0.7, 9.81


def _columns(dx, t):
    """Initial x of each particle column and the mean x of its original particles at t."""
    scene = load_scene(DAM2D, "dry_bed", [f"numerics.dx={dx}", f"output.times=[{t}]"])
    with tempfile.TemporaryDirectory() as d:
        paths = run_to_files(scene, d, progress=False)
        ds = read_particles(paths["particles"], decode_times=False)
        x = ds["x"].values
    a = x[:, 0]
    ok = np.isfinite(a) & np.isfinite(x[:, -1])      # the centre daughter keeps its id
    a, xt = a[ok], x[ok, -1]
    cols = np.unique(np.round(a, 9))
    return cols, np.array([xt[np.isclose(a, c)].mean() for c in cols])


def ritter_path(a, t):
    """x at t of the fluid element that starts at rest at a (Ritter, dam at X0)."""
    c0 = math.sqrt(G * H0)
    ta = (X0 - np.asarray(a, float)) / c0
    inside = ta < t
    return np.where(inside, X0 + 2 * c0 * t - 3 * c0 * np.cbrt(np.where(inside, ta, 0.0))
                    * t ** (2.0 / 3.0), a)


def test_particle_columns_follow_ritter_particle_paths():
    dx, t = 0.05, 0.5
    a, x = _columns(dx, t)
    lag = (x - ritter_path(a, t)) / dx
    behind = a <= X0 - 3.5 * dx
    assert behind.sum() >= 30
    assert np.abs(lag[behind]).max() < 0.5            # within half a spacing (measured 0.26)
    assert lag[~behind].min() > -3.0                  # the tip's mass centre (measured -1.9)


def test_dam_break_is_scale_invariant():
    dx, t = 0.05, 0.5
    a1, x1 = _columns(dx, t)
    a2, x2 = _columns(dx / 2, t / 2)
    # (x - x0) at (dx, t) against 2 (x - x0) at (dx/2, t/2), column by column (x0 - a scaled)
    s1, s2 = X0 - a1, 2 * (X0 - a2)
    j = np.argmin(np.abs(s2[None, :] - s1[:, None]), axis=1)
    near = np.abs(s2[j] - s1) < 1e-9
    assert near.sum() >= 30
    d = np.abs((x1[near] - X0) - 2 * (x2[j[near]] - X0)) / dx
    assert d.max() < 0.02                             # measured 4e-3 dx

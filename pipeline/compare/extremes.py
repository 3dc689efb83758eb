"""The extremes matrix (issue 9): small scenes at the edges of the method's range, each
judged by an exact solution or an invariant; a row passes when the run meets its check, or
when it stops with a clear error where the row allows one.

Each :class:`Row` is a scene (the dict a scenario case holds, validated by
:class:`pipeline.scenario.Scene`) and a check of its in-memory result. ``run_row`` runs one
and returns a :class:`Verdict`; ``matrix_table`` runs them all (the report page,
``pipeline.report.extremes_page``); ``tests/test_extremes_matrix.py`` asserts every row.

Groups: diffusion (Du from 0 to 1e8, explicit and stiff paths against the exact cosine
series of a closed pool), friction (Manning n = 0, 0.1, 1 on a slope against the exact
acceleration to normal flow), dam breaks (h_r / h_l from 0 to 0.99 against Ritter or
Stoker, speeds against the exact bound), thin films, wetting and drying, sloshing in a
parabolic basin (Thacker), supercritical inflow, a dead-end wall (the reflected bore),
resolution (5 particles across a column; 1e5 particles), CFL from 0.05 to 1, and a
long run's mass drift against round-off growth.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

from .extreme_scenes import (
    _check_bore, _check_column, _check_dambreak, _check_film, _check_fine, _check_long,
    _check_pool, _check_slope, _check_still, _check_thacker, _check_uniform, _check_unchanged,
    _column, _dambreak, _dead_end, _dry_crest, _film_slope, _fine, _long, _pool,
    _pool_bound_mixed, _pool_bound_uniform, _slope, _supercritical, _thacker,
    pool_exact, slope_velocity,
)
from .extreme_scenes_2d import rows_2d

__all__ = ["ROWS", "Row", "Verdict", "matrix_table", "pool_exact", "run_row", "slope_velocity"]


@dataclass
class Verdict:
    ok: bool
    measured: str
    status: str = "completed"
    steps: Optional[int] = None
    wall_s: float = float("nan")


@dataclass(frozen=True)
class Row:
    group: str
    name: str
    scene: dict
    check: Callable          # (result, scene) -> (ok, measured text)
    what: str                # the check in words
    #: the row also passes if the run stops with a SimulationError whose message has all
    #: of these words (a clear refusal), e.g. ("numerics.cfl",)
    may_stop: tuple = ()
    slow: bool = False       # left out of the default test run (kept in the report)
    tags: dict = field(default_factory=dict)


# The dam break h_r / h_l = 1e-6 failed until the overrun film was merged into the bore
# (numerics.merge, sph.merge; measured at dx = 0.1 m, 6 s): max |u| 7.52 m/s against the exact
# bound 6.26 (+5 % allowed), 6,894 steps; now 5.33 m/s, 598 steps (the dry bed's), depth
# error / change 0.009 either way. The cause, traced by following one film particle: held at
# its floor h = 0.2 h0 = 0.026 m, it summed the deep front particle (m = 100, h = 3.25 m)
# as a point mass in its own small kernel: at closest approach its depth read 0.56 m beside
# a deep particle of 0.027 m. The viscosity (approaching pairs only) stopped the approach
# and the stored g d / 2 was given back as they parted: 0.63 -> 7.30 m/s in 0.02 s, off a
# front moving at 4.97 m/s. Tried before and not kept: summing a heavier neighbour with the
# kernel at 0.1 of its h (7.5 -> 6.05 m/s at 6 s, but 6.56-6.68 m/s at 2 s, the depth error
# 0.009 -> 0.013 and the 0.05 row's overshoot 9.7 -> 12.8 %; 0.2 or 1 of its h puts the
# 1e-3, 0.05 and 0.99 rows over their bounds); a floor h_i >= 0.1-0.5 of the heavier
# neighbours' h (the 1e-3 row to 0.022-0.025, bound 0.02). The merge costs the 1e-3 row
# some sharpness at the bore: 0.013 -> 0.016 (bound 0.02; the compressed film particles had
# made a steeper front than the deep particles' 1.5 m spacing there), in 598 steps instead
# of 5,164 (merge = 100 or 1,000 alike; merging by the film particle's own kernel only:
# 0.019; a heavy share of 0.9 / 0.99 instead of 0.5: 0.016 / 0.013, but the 2D 1e-3 row
# then reads 0.050 / 0.052 against its bound 0.05, 0.047 at 0.5).


ROWS: list[Row] = [
    Row("diffusion", "Du = 0", _pool(0.0, "explicit", 1.0), _check_unchanged(0.0),
        "each particle keeps its C exactly; no diffusion term"),
    Row("diffusion", "Du = 1e-9", _pool(1e-9, "explicit", 1.0), _check_unchanged(4.0),
        "C changes by at most 4 Du t / dx^2 (one SPH exchange across the step)"),
    Row("diffusion", "Du = 1e2, explicit", _pool(1e2, "explicit", 0.5),
        _check_pool(_pool_bound_mixed), "max |C - exact cosine series| <= 1e-3, C in [0, 1], "
        "solute to 1e-12"),
    Row("diffusion", "Du = 1e2, chebyshev", _pool(1e2, "chebyshev", 0.5),
        _check_pool(_pool_bound_mixed), "as explicit"),
    # uniform 1/2 to 1e-6 once the slowest mode has decayed. Backward Euler damps a mode by
    # 1 / (1 + dt lambda) a step, not exp(-dt lambda): after its one step to 0.05 s, C is
    # still 0.47 ... 0.53 at Du = 1e5 (dt lambda = 20 for the slowest mode), so it is judged
    # after 10 steps (0.5 s)
    *[Row("diffusion", f"Du = {label}, {scheme}", _pool(du, scheme, t),
          _check_pool(_pool_bound_uniform), f"uniform 1/2 to 1e-6 at {t:g} s, solute to 1e-12")
      for label, du in (("1e5", 1e5), ("1e8", 1e8))
      for scheme, t in (("chebyshev", 0.05), ("implicit", 0.5))],
    Row("friction", "n = 0 on a slope", _slope(0.0, 30.0), _check_slope,
        "interior u = g S t within 0.1 %, u > 0, depth > 0"),
    Row("friction", "n = 0.1 on a slope", _slope(0.1, 30.0), _check_slope,
        "interior u = u_n tanh(g S t / u_n) within 0.1 %, never reversed, depth > 0"),
    Row("friction", "n = 1.0 on a slope", _slope(1.0, 30.0), _check_slope, "as n = 0.1"),
    *[Row("dam break", f"h_r / h_l = {q:g}", _dambreak(q), _check_dambreak(b),
          "sum |h - exact| / sum |exact - h(0)| <= bound at dx = 0.1 m, every |u| within 5 % "
          f"of 2 sqrt(g h_l), volume to 1e-12; bound {b:g}")
      for q, b in ((0.0, 0.02), (1e-6, 0.02), (1e-3, 0.02), (0.05, 0.02), (0.5, 0.02),
                   (0.99, 0.05))],
    # without merging, film particles of 1e-6 m overrun by the bore rebound off it at up to
    # 7.5 m/s; holding h at h0 (h_min_factor = 1) keeps them at 6.40 m/s, the depth error 0.013:
    Row("dam break", "h_r / h_l = 1e-6, no merging, h_min_factor = 1",
        {**_dambreak(1e-6), "name": "dambreak_ratio_1e-6_hmin1",
         "numerics": {"dx": 0.1, "h_min_factor": 1.0, "merge": 0.0}}, _check_dambreak(0.02),
        "as h_r / h_l = 1e-6"),
    Row("thin film", "1e-5 m film down a 1 % slope", _film_slope(), _check_film,
        "interior u = g S t within 2 %, no |u| above it by 5 %, depth > 0, < 20,000 steps"),
    Row("wetting and drying", "lake at rest, bump crest dry", _dry_crest(),
        _check_still(5e-3), "max |u| <= 5e-3 m/s after 20 s from a plain start, depth > 0"),
    Row("wetting and drying", "sloshing in a parabolic basin (Thacker)", _thacker(),
        _check_thacker, "depth rel. L1 <= 1 % and both shorelines within 2 dx at T/4 ... T"),
    Row("boundaries", "supercritical inflow, Froude 2", _supercritical(2.0), _check_uniform,
        "uniform depth and velocity within 1 % after two transits"),
    Row("boundaries", "supercritical inflow, Froude 5", _supercritical(5.0), _check_uniform,
        "as Froude 2"),
    Row("boundaries", "flow driven into a dead-end wall", _dead_end(), _check_bore,
        "reflected bore: depth behind within 0.5 %, position within 3 dx"),
    Row("resolution", "5 particles across a column", _column(0.2), _check_column,
        "runs; speeds within 5 % of 2 sqrt(g h), volume to 1e-12, depth > 0"),
    Row("resolution", "1e5 particles (1D)", _fine(), _check_fine,
        "rel. L1 depth of the wave <= 1 %", slow=True),
    Row("CFL", "CFL 0.05", _dambreak(0.5, cfl=0.05, name="cfl_0.05"), _check_dambreak(0.02),
        "as the dam break h_r / h_l = 0.5"),
    Row("CFL", "CFL 0.5", _dambreak(0.5, cfl=0.5, name="cfl_0.5"), _check_dambreak(0.02),
        "as the dam break h_r / h_l = 0.5"),
    Row("CFL", "CFL 1.0 (the largest allowed)", _dambreak(0.5, cfl=1.0, name="cfl_1"),
        _check_dambreak(0.02), "as h_r / h_l = 0.5, or a clear stop naming numerics.cfl",
        may_stop=("numerics.cfl",)),
    Row("long run", "1e5 steps", _long(1e5), _check_long,
        "water and solute drift within round-off growth"),
    Row("long run", "1e6 steps", _long(1e6), _check_long,
        "water and solute drift within round-off growth", slow=True),
]
# the same groups in a plane (pipeline/compare/extreme_scenes_2d.py)
ROWS += rows_2d(Row)


def run_row(row: Row) -> Verdict:
    """Run a row in memory and judge it."""
    from ..runner import run_scene
    from ..scenario import Scene
    from ..simulation import SimulationError

    scene = Scene.model_validate(row.scene)
    t0 = time.perf_counter()
    try:
        r = run_scene(scene, progress=False)
    except SimulationError as exc:
        msg = str(exc)
        ok = bool(row.may_stop) and all(w in msg for w in row.may_stop)
        return Verdict(ok, f"stopped: {msg}", "failed", wall_s=time.perf_counter() - t0)
    ok, measured = row.check(r, scene)
    return Verdict(bool(ok), measured, r.status, r.diagnostics.get("steps"),
                   time.perf_counter() - t0)


def matrix_table(rows=None, log=None):
    """Run every row; a pandas DataFrame with group, name, check, result, measured, status,
    steps and wall time."""
    import pandas as pd

    out = []
    for row in rows if rows is not None else ROWS:
        v = run_row(row)
        if log:
            log(f"extremes: {row.group} / {row.name}: {'pass' if v.ok else 'FAIL'}")
        out.append({"group": row.group, "row": row.name, "check": row.what,
                    "result": "pass" if v.ok else "FAIL", "measured": v.measured,
                    "status": v.status, "steps": v.steps, "wall_s": round(v.wall_s, 2)})
    return pd.DataFrame(out)

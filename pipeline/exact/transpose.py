"""A 2D channel running along y judged as one along x: the centre-line judges (``ritter_2d``,
``stoker_2d``, ``riemann_2d``) take the channel along x; a scene whose water and tracer
regions span the box across x and end along y is the same flow turned by a quarter, so it
is judged in its transposed frame (x <-> y, u <-> v): :class:`AlongEitherAxis`.

The transposed scene is the scene's own parameters with the axes swapped and validated
again (``transposed_scene``): the box's sides stay walls, formulas in (x, y) have their
variables swapped; a scene with walls inside the box, open sections or a tabulated field is
not transposed (the judges then say the channel runs along y). The transposed run swaps
the grid's axes and the particles' coordinates and velocities (``transposed_run``).
Records say ``axis`` ("x" or "y"); positions in them are along the channel (y for "y").
"""
from __future__ import annotations

import copy
import re

import numpy as np

from .detect import regions, spans
from .registry import ParameterError

__all__ = ["channel_axis", "transposed_scene", "transposed_run", "AlongEitherAxis"]

_VAR = re.compile(r"\b([xy])\b")


def channel_axis(scene) -> str:
    """"y" for a 2D scene whose water and tracer regions all span the box across x while
    some end inside it along y; else "x"."""
    if getattr(scene, "ndim", 1) != 2:
        return "x"
    xa, xb = (float(v) for v in scene.domain.x)
    ya, yb = (float(v) for v in scene.domain.y)
    rs = regions(scene)
    across = all(spans(r, xa, xb, "x") for r in rs)
    ends_y = any(not spans(r, ya, yb, "y") for r in rs)
    return "y" if across and ends_y else "x"


def _swap_field(v, key):
    """A field spec with x and y swapped: a number as it is, a formula with its variables
    swapped; anything else (a table, a file) is refused."""
    if v is None or isinstance(v, (int, float)):
        return v
    if isinstance(v, str):
        return _VAR.sub(lambda m: "y" if m.group(1) == "x" else "x", v)
    raise ParameterError("axis", f"{key} is a table or a file: a channel along y is judged "
                         "only with numbers or formulas", "transposed")


def transposed_scene(scene):
    """The scene turned so that its channel runs along x (module docstring)."""
    from ..scenario import Scene

    d = scene.domain
    if d.left != "wall" or d.right != "wall" or getattr(scene, "walls", ()) or \
            getattr(scene, "release", ()) or getattr(scene, "receptor", ()):
        raise ParameterError("axis", "a channel along y is judged only in a closed box with no "
                             "walls inside it, releases or receptors", "transposed")
    p = copy.deepcopy(scene.params())
    p["domain"]["x"], p["domain"]["y"] = p["domain"]["y"], p["domain"]["x"]
    for k in ("elevation", "manning_n"):
        p["bed"][k] = _swap_field(p["bed"][k], f"bed.{k}")
    for w in p["water"]:
        w["x"], w["y"] = w.get("y") or list(d.y), w["x"]
        w["velocity"], w["velocity_y"] = w.get("velocity_y", 0.0), w.get("velocity", 0.0)
        for k in ("depth", "surface", "velocity", "velocity_y"):
            w[k] = _swap_field(w.get(k), f"water.{k}")
    for tr in p["tracer"].values():
        for r in tr["initial"]:
            r["x"], r["y"] = r.get("y") or list(d.y), r["x"]
            r["value"] = _swap_field(r["value"], "tracer value")
    p.pop("walls", None)
    return Scene.model_validate(p)


def transposed_run(run, scene):
    """A plane run with its axes swapped (grid fields (time, y, x) -> (time, x, y), x <-> y
    and u <-> v at the grid and the particles); its ``scene()`` is ``scene``."""
    from ..compare.runs import Run

    swap = {"x": "y", "y": "x", "u": "v", "v": "u"}
    grid = {}
    for k, v in run.grid.items():
        a = np.asarray(v)
        grid[swap.get(k, k)] = a.transpose(0, 2, 1) if a.ndim == 3 else a
    particles = {swap.get(k, k): v for k, v in run.particles.items()}
    out = Run(run.path, run.summary, run.times, grid, particles,
              getattr(run, "_wall_time", None))
    out.scene = lambda: scene
    return out


class AlongEitherAxis:
    """Mixin of the centre-line judges: a channel along y is resolved, detected and judged
    in its transposed frame (the parameters' ``axis``). The judge gives ``detect_along_x``
    and ``metrics_along_x`` for a channel along x."""

    def resolve(self, scene, given=None):
        if channel_axis(scene) == "y":
            p = super().resolve(transposed_scene(scene), given)
            return p.model_copy(update={"axis": "y"})
        return super().resolve(scene, given)

    def detect(self, scene):
        return self.detect_along_x(transposed_scene(scene) if channel_axis(scene) == "y"
                                   else scene)

    def frame(self, run, p):
        """The run in the frame the parameters are in (transposed for a channel along y,
        made once per run and kept on it)."""
        if getattr(p, "axis", None) != "y":
            return run
        t = getattr(run, "_transposed", None)
        if t is None:
            t = run._transposed = transposed_run(run, p.scene)
        return t

    def metrics(self, rec, run, i, t, p):
        self.metrics_along_x(rec, self.frame(run, p), i, t, p)
        rec["axis"] = getattr(p, "axis", None) or "x"


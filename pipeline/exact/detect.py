"""What a scene evidently is, for :func:`registry.infer` (a scene that names no exact
solution): its initial state sampled on a lattice over the box, and the facts the
solutions' ``detect`` methods ask for (a flat frictionless bed, still or uniform water, a
level surface, a uniform or varying tracer). Sampled, not proved: a detection is only a
first guess, and :func:`registry.infer` still resolves the solution's parameters."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["facts", "Facts"]

#: relative tolerance of "uniform" on the samples
TOL = 1e-9


@dataclass(frozen=True)
class Facts:
    flat: bool              # bed level everywhere
    frictionless: bool      # Manning n = 0 everywhere
    at_rest: bool           # no initial velocity
    uniform: bool           # depth and velocity the same over every sample (all wet)
    level: bool             # the free surface level over the wet samples, no dry bed below it
    open: bool              # an inflow or outflow section
    walls_inside: bool      # [[case.walls]]
    releases: bool          # [[case.release]]
    tracers_varying: tuple  # names of the tracers whose initial value varies
    tracers_diffusing: tuple    # names of those with Du > 0


def _same(v) -> bool:
    v = np.asarray(v, float)
    return v.size > 0 and bool(np.all(np.isfinite(v))) and \
        float(np.ptp(v)) <= TOL * max(1.0, float(np.max(np.abs(v))))


def _samples(scene):
    a, b = (float(v) for v in scene.domain.x)
    if getattr(scene, "ndim", 1) == 1:
        return np.linspace(a, b, 401), None
    ya, yb = (float(v) for v in scene.domain.y)
    X, Y = np.meshgrid(np.linspace(a, b, 81), np.linspace(ya, yb, 41))
    return X.ravel(), Y.ravel()


def facts(scene) -> Facts:
    """The :class:`Facts` of a scene."""
    from ..scenario import bed_elevation, initial_tracer, initial_water, manning_n

    x, y = _samples(scene)
    depth, vel, wet = initial_water(scene, x, y)
    wet = np.asarray(wet, bool) & (np.asarray(depth) > 0.0)
    bed = np.asarray(bed_elevation(scene, x, y), float) * np.ones_like(x)
    n = np.asarray(manning_n(scene, x, y), float) * np.ones_like(x)
    vel = np.asarray(vel, float).reshape(x.size, -1)
    speed = np.abs(vel).max(axis=1)
    eta = (np.asarray(depth) + bed)[wet]
    # level: one surface over the water, and no dry bed below it (a dam's column is not)
    level = bool(wet.any()) and _same(eta) and bool(
        np.all(bed[~wet] >= float(eta.max()) - TOL * max(1.0, abs(float(eta.max())))))
    uniform = bool(wet.all()) and _same(depth) and all(_same(vel[:, k]) for k in range(vel.shape[1]))
    varying = tuple(k for k in scene.tracer_names if not _same(initial_tracer(scene, k, x, y)))
    ends = (scene.domain.left, scene.domain.right)
    return Facts(flat=_same(bed), frictionless=bool(np.all(n == 0.0)),
                 at_rest=bool(np.all(speed == 0.0)),
                 uniform=uniform, level=level,
                 open=any(e in ("inflow", "outflow") for e in ends),
                 walls_inside=bool(getattr(scene, "walls", ())),
                 releases=bool(getattr(scene, "release", ())),
                 tracers_varying=varying,
                 tracers_diffusing=tuple(k for k in varying if float(scene.tracer[k].Du) > 0.0))


def regions(scene) -> list:
    """The scene's water and tracer regions."""
    return list(scene.water) + [r for t in scene.tracer.values() for r in t.initial]


def spans(r, lo, hi, key) -> bool:
    """Whether region ``r`` covers [lo, hi] along ``key`` ("x" or "y"; None: the whole box)."""
    v = getattr(r, key)
    return v is None or (float(v[0]) <= lo and float(v[1]) >= hi)


def spans_channel(scene) -> bool:
    """Every water and tracer region of a 2D scene spans the box across (y), so the state
    varies along x only (True on a line)."""
    if getattr(scene, "ndim", 1) == 1:
        return True
    ya, yb = (float(v) for v in scene.domain.y)
    return all(spans(r, ya, yb, "y") for r in regions(scene))


def two_states(scene) -> bool:
    """A Riemann problem's setting: flat, frictionless, no walls inside the box, no
    releases, the state varying along x only."""
    f = facts(scene)
    return f.flat and f.frictionless and not f.walls_inside and not f.releases and \
        spans_channel(scene)


def uniform_stream(scene) -> bool:
    """A uniform flow over a flat frictionless bed, no walls inside, no releases."""
    f = facts(scene)
    return f.uniform and f.flat and f.frictionless and not f.walls_inside and not f.releases


def at_rest_states(scene) -> bool:
    """:func:`two_states` with the water at rest (a dam break)."""
    return two_states(scene) and facts(scene).at_rest


def moving_states(scene) -> bool:
    """:func:`two_states` with some water moving (a Riemann problem that is no dam break)."""
    return two_states(scene) and not facts(scene).at_rest


def mirror_symmetric(scene) -> bool:
    """A 2D scene whose initial depth, bed, roughness, u and tracers are even and v odd about
    the box's centre line y = (y_min + y_max) / 2 (its walls inside too, by sampling)."""
    if getattr(scene, "ndim", 1) != 2:
        return False
    from ..scenario import bed_elevation, initial_tracer, initial_water, manning_n

    x, y = _samples(scene)
    ya, yb = (float(v) for v in scene.domain.y)
    ym = ya + yb - y

    def even(f, odd=False):
        a, b = np.asarray(f(y), float), np.asarray(f(ym), float)
        a, b = np.broadcast_to(a, x.shape), np.broadcast_to(b, x.shape)
        scale = max(1.0, float(np.max(np.abs(a))))
        return bool(np.all(np.abs(a + b if odd else a - b) <= TOL * scale))

    def water(k):
        return lambda yy: np.asarray(initial_water(scene, x, yy)[k], float)

    vel = lambda k: (lambda yy: water(1)(yy).reshape(x.size, -1)[:, k])     # noqa: E731
    return (even(water(0)) and even(vel(0)) and even(vel(1), odd=True)
            and even(lambda yy: bed_elevation(scene, x, yy))
            and even(lambda yy: manning_n(scene, x, yy))
            and all(even(lambda yy, k=k: initial_tracer(scene, k, x, yy))
                    for k in scene.tracer_names)
            and all(_mirror_walls(w.vertices, ya + yb) for w in getattr(scene, "walls", ())))


def _mirror_walls(v, y_sum) -> bool:
    """Whether a wall's vertices, mirrored about y = y_sum / 2, are its own (as a set)."""
    v = np.asarray(v, float)
    m = np.column_stack([v[:, 0], y_sum - v[:, 1]])
    return all(np.min(np.hypot(*(v - q).T)) <= 1e-9 * max(1.0, float(np.abs(v).max()))
               for q in m)

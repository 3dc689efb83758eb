"""The initial state of a run, built from a scene: bed, roughness, water and tracers.

Each builder evaluates the scene's series (:class:`~pipeline.scenario.series.SeriesX`)
at positions ``x`` (m).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..scenario.sections import region_mask
from ..scenario.series import SeriesX

if TYPE_CHECKING:  # pragma: no cover
    from ..scenario.model import Scene

__all__ = ["bed_elevation", "manning_n", "initial_water", "initial_tracer", "interior_reference_density"]


def _at(spec, x, y):
    s = SeriesX.of(spec)
    return s.at(x) if y is None else s.at(x, y)


def _mask(region, x, y):
    m = region_mask(region.x, x)
    if y is not None and region.y is not None:
        m &= region_mask(region.y, y)
    return m


def bed_elevation(scene: "Scene", x: Any, y: Any = None) -> np.ndarray:
    """Bed elevation b(x) (b(x, y) in 2D), m."""
    return _at(scene.bed.elevation, x, y)


def manning_n(scene: "Scene", x: Any, y: Any = None) -> np.ndarray:
    """Manning roughness n(x) (n(x, y) in 2D), s m^-1/3."""
    return _at(scene.bed.manning_n, x, y)


def initial_water(scene: "Scene", x: Any, y: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial ``(depth, velocity, wet_mask)`` at positions ``x`` (and ``y`` in 2D, where
    the velocity is (n, 2): ``velocity`` along x, ``velocity_y`` along y).

    Water regions are applied in order, later ones overriding earlier ones where they
    overlap. A region given by ``surface`` gets ``depth = max(surface - bed, 0)``.
    Outside every region (and wherever the depth is 0) the water is absent: depth 0 and
    velocity 0.
    """
    xa = np.asarray(x, dtype=np.float64)
    ya = None if y is None else np.asarray(y, dtype=np.float64)
    depth = np.zeros(xa.shape)
    velocity = np.zeros(xa.shape if ya is None else xa.shape + (2,))
    bed = None
    for region in scene.water:
        m = _mask(region, xa, ya)
        if not m.any():
            continue
        xm = xa[m]
        ym = None if ya is None else ya[m]
        if region.depth is not None:
            d = _at(region.depth, xm, ym)
        else:
            if bed is None:
                bed = bed_elevation(scene, xa, ya)
            d = _at(region.surface, xm, ym) - bed[m]
        depth[m] = np.clip(d, 0.0, None)
        if ya is None:
            velocity[m] = _at(region.velocity, xm, None)
        else:
            velocity[m, 0] = _at(region.velocity, xm, ym)
            velocity[m, 1] = _at(region.velocity_y, xm, ym)
    wet = depth > 0.0
    velocity[~wet] = 0.0
    return depth, velocity, wet


def initial_tracer(scene: "Scene", name: str, x: Any, y: Any = None) -> np.ndarray:
    """Initial concentration (kg m^-3) of tracer ``name`` at positions ``x`` (and ``y``)."""
    try:
        tracer = scene.tracer[name]
    except KeyError:
        known = ", ".join(scene.tracer) or "none"
        raise KeyError(f"scene {scene.name!r} has no tracer {name!r} (tracers: {known})") from None
    xa = np.asarray(x, dtype=np.float64)
    ya = None if y is None else np.asarray(y, dtype=np.float64)
    c = np.full(xa.shape, float(tracer.background))
    for region in tracer.initial:
        m = _mask(region, xa, ya)
        if m.any():
            c[m] = _at(region.value, xa[m], None if ya is None else ya[m])
    return c


#: sub-samples per particle spacing (per axis) of the declared tracer mass
SUBSAMPLES = 8


def tracer_mass_lost(scene: "Scene", name: str, x: Any, y: Any, depth: Any, dx: float) -> float:
    """Fraction of the declared solute of tracer ``name`` (its concentration integrated
    over each particle's cell, ``SUBSAMPLES`` points per spacing and axis, times the
    particle's depth) that the particles miss by taking the value at their centres
    (positive: lost; a region narrower than dx between centres loses all of it)."""
    xa = np.asarray(x, float)
    ya = None if y is None else np.asarray(y, float)
    d = np.asarray(depth, float)
    k = (np.arange(SUBSAMPLES) + 0.5) / SUBSAMPLES - 0.5
    if ya is None:
        sub = [initial_tracer(scene, name, xa + o * dx) for o in k]
    else:
        sub = [initial_tracer(scene, name, xa + ox * dx, ya + oy * dx) for ox in k for oy in k]
    declared = float((np.mean(sub, axis=0) * d).sum())
    carried = float((initial_tracer(scene, name, xa, ya) * d).sum())
    return (declared - carried) / declared if declared > 0.0 else 0.0


def interior_reference_density(model, d0, b0, tol=1e-9):
    """Where the water is still a lake at rest on the lattice (the kernel support at h0 full
    of lattice particles and the declared surface d0 + b level over it), set each particle's
    reference density rho0 to its summation density at h = h0, so that it starts at h = h0
    exactly. Elsewhere (fronts, steps in the surface, next to walls or open sections) rho0
    stays rho_w d0, the standard h = h_factor (m / rho)^(1 / d_m).

    Why: with rho0 = rho_w d0, h = h0 (rho0 / rho)^(1/d_m) is below h0 wherever the
    kernel-smoothed depth exceeds d0, at a depth minimum: 1.13 dx over the apex of case 6's
    cone, where the square lattice has a static mode (still water at h = 1.16 dx: force
    Jacobian eigenvalue +15 s^-2; at 1.2 dx none), which grew to 4.1e-3 m/s at 20 s. Not
    everywhere: a particle next to a front or a step keeps its initial summation error in
    rho0 and carries it into new surroundings (a helper measured Stoker's L-inf depth error
    +50 % that way). ``d0``, ``b0``: declared depth and bed at the lattice particles
    ``0..d0.size-1``. Returns how many particles changed."""
    from scipy.spatial import cKDTree

    p = model.p
    n0 = d0.size
    x = p.x[:n0].reshape(n0, -1)
    h0 = p.h0[:n0].copy()
    radius = 2.0 * float(h0.max()) * (1.0 - 1e-9)
    tree = cKDTree(x)
    counts = np.asarray(tree.query_ball_point(x, radius, return_length=True))
    k = np.arange(-int(radius / model.dx0) - 1, int(radius / model.dx0) + 2) * model.dx0
    lattice = np.abs(k) if x.shape[1] == 1 else np.hypot(*np.meshgrid(k, k))
    full = int(np.count_nonzero(lattice < radius))
    eta = d0 + b0
    pairs = tree.query_pairs(radius, output_type="ndarray")
    uneven = np.zeros(n0, bool)
    if pairs.size:
        step = np.abs(eta[pairs[:, 0]] - eta[pairs[:, 1]]) > tol * max(1.0, float(np.abs(eta).max()))
        uneven[pairs[step, 0]] = True
        uneven[pairs[step, 1]] = True
    sel = (counts == full) & ~uneven
    if not sel.any():
        return 0
    # the plain summation at h = h0: h held at a cap of h0 (rho0 -> infinity asks for more)
    cap, rho0, rho = p.h_cap[:n0].copy(), p.rho0[:n0].copy(), p.rho[:n0].copy()
    p.h_cap[:n0] = h0
    p.rho0[:n0] = 1e30
    model.update()
    s0 = p.rho[:n0].copy()
    p.h_cap[:n0] = cap
    p.rho0[:n0] = np.where(sel, s0, rho0)
    p.rho[:n0] = np.where(sel, s0, rho)
    p.h[:n0] = h0
    p.capped[:n0] = False
    return int(sel.sum())

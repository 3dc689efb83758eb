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

__all__ = ["bed_elevation", "manning_n", "initial_water", "initial_tracer"]


def bed_elevation(scene: "Scene", x: Any) -> np.ndarray:
    """Bed elevation b(x), m."""
    return SeriesX.of(scene.bed.elevation).at(x)


def manning_n(scene: "Scene", x: Any) -> np.ndarray:
    """Manning roughness n(x), s m^-1/3."""
    return SeriesX.of(scene.bed.manning_n).at(x)


def initial_water(scene: "Scene", x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial ``(depth, velocity, wet_mask)`` at positions ``x``.

    Water regions are applied in order, later ones overriding earlier ones where they
    overlap. A region given by ``surface`` gets ``depth = max(surface - bed, 0)``.
    Outside every region (and wherever the depth is 0) the water is absent: depth 0 and
    velocity 0.
    """
    xa = np.asarray(x, dtype=np.float64)
    depth = np.zeros(xa.shape)
    velocity = np.zeros(xa.shape)
    bed = None
    for region in scene.water:
        m = region_mask(region.x, xa)
        if not m.any():
            continue
        xm = xa[m]
        if region.depth is not None:
            d = SeriesX.of(region.depth).at(xm)
        else:
            if bed is None:
                bed = bed_elevation(scene, xa)
            d = SeriesX.of(region.surface).at(xm) - bed[m]
        depth[m] = np.clip(d, 0.0, None)
        velocity[m] = SeriesX.of(region.velocity).at(xm)
    wet = depth > 0.0
    velocity[~wet] = 0.0
    return depth, velocity, wet


def initial_tracer(scene: "Scene", name: str, x: Any) -> np.ndarray:
    """Initial concentration (kg m^-3) of tracer ``name`` at positions ``x``."""
    try:
        tracer = scene.tracer[name]
    except KeyError:
        known = ", ".join(scene.tracer) or "none"
        raise KeyError(f"scene {scene.name!r} has no tracer {name!r} (tracers: {known})") from None
    xa = np.asarray(x, dtype=np.float64)
    c = np.full(xa.shape, float(tracer.background))
    for region in tracer.initial:
        m = region_mask(region.x, xa)
        if m.any():
            c[m] = SeriesX.of(region.value).at(xa[m])
    return c

"""Particle splitting at thinning fronts in a plane (``sph.plane.split``): in each step,
after the drift and before the rates at the new positions, every fluid particle whose area
m / rho (rho the drift's prediction) exceeds ``(factor dx0)^2`` is split into seven, so the
step's one evaluation of the rates is that of the new particle set (splitting after the
step and evaluating the rates again cost case 6 a second evaluation in 12 % of its steps,
and in 45 % once the bed term is left out over flat bed). A particle a daughter of
which would land in a wall's solid (an island, behind a bank) is not split.

Only particles at least ``MASS_FLOOR`` times as heavy as the lightest initial particle
split: where the initial depth is uniform a particle splits once at most. The tip of a
dry-bed front thins without bound (Ritter's depth goes to zero) and a cascade of ever
lighter daughters would follow it; the smoothing-length cap acts there instead. The run
records how many particles were split (``diagnostics["split_particles"]``).

Measured (2D dam break over a dry bed, ``scenarios/dambreak_2d.toml``, grid centre line
against Ritter at t = 0.5 s, ``tests/test_plane.py``): rel. L1 of depth 2.7 / 1.6 / 0.9 %
at dx = 0.1 / 0.05 / 0.025 m with splitting, 6.0 / 5.5 / 5.4 % without. Daughters with
the smoothing length their own mass asks for (h_factor sqrt(m / rho)) instead of the
paper's 0.9 h_parent: 3.8 % at 0.05 m. More generations (a lower ``MASS_FLOOR``, or a new
split once a particle's depth falls 2.25x since it was made), other thresholds, a turned
hexagon and a split in two along the flow were measured no better (issue 8: the numbers
and what limits the centre line, the stretched daughters' kernel sum and the split
interface standing at the dam, are in ``scenarios/dambreak_2d.toml``). A split along the
principal axes of each particle's deformed cell, in two or four, generations unbounded (commit
47b673d, reverted), reads 1.13 / 1.27 % at 0.05 m (t = 0.25 / 0.5 s) but refines the tip
without bound and fails when the front meets a wall (the same file has the numbers).
"""
import numpy as np

from ..sph.plane.split import EPS, split_candidates, split_particles
from .walls import fluid_mask

MASS_FLOOR = 0.99


class Splitting:
    """Splits the fluid particles of a plane model whose spacing has grown past
    ``factor`` times the initial one."""

    def __init__(self, model, factor):
        p = model.p
        n = p.n
        self.area_max = (float(factor) * model.dx0) ** 2
        self.m_min = MASS_FLOOR * float(p.m[:n].min()) if n else 0.0
        d = model.scene.domain
        self.box = np.array([float(d.x[0]), float(d.x[1]), float(d.y[0]), float(d.y[1])])
        self.walls = np.array([d.left == "wall", d.right == "wall", d.south == "wall",
                               d.north == "wall"], np.bool_)
        self.segment_walls = bool(getattr(model.scene, "walls", ()))
        self.out = np.zeros(256, np.int64)
        self.count = 0

    def _keep_off_walls(self, model, k):
        """Drop the candidates a daughter of which would lie in a wall's solid (an island,
        behind a bank): they stay whole. Returns the count kept (first in ``out``)."""
        p = model.p
        idx = self.out[:k]
        ang = np.arange(6) * (np.pi / 3.0)
        r = (EPS * p.h[idx])[:, None]
        dx = p.x[idx, 0][:, None] + r * np.cos(ang)
        dy = p.x[idx, 1][:, None] + r * np.sin(ang)
        ok = fluid_mask(model.scene, dx, dy).all(axis=1)
        kept = idx[ok]
        self.out[:kept.size] = kept
        return int(kept.size)

    def __call__(self, model):
        """Split what needs splitting; returns the number of parents split this call."""
        p = model.p
        k = split_candidates(p.n, p.kind, p.m, p.rho, self.area_max, self.m_min, self.out)
        if k == 0:
            return 0
        if k > self.out.size:
            self.out = np.zeros(2 * k, np.int64)
            k = split_candidates(p.n, p.kind, p.m, p.rho, self.area_max, self.m_min, self.out)
        if self.segment_walls:
            k = self._keep_off_walls(model, k)
            if k == 0:
                return 0
        model.ensure_room(6 * k)
        p = model.p
        p.n = split_particles(p.n, p.state, self.out, k, model.next_id, self.box, self.walls)
        model.next_id += 6 * k
        self.count += k
        return k


def scene_splitting(model):
    """The splitting of a scene's model, or None (on a line, or ``numerics.split = 0``)."""
    factor = float(getattr(model.scene.numerics, "split", 0.0) or 0.0)
    if model.ndim != 2 or factor <= 0.0:
        return None
    return Splitting(model, factor)

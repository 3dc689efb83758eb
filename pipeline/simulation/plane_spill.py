"""Spill terms in a plane (issue 11, 2D): how a release is shared among the particles and
which particles crossed a section segment. Used by :class:`.releases.Spill`.

- A release over a disk or a polygon: each fluid particle stands for the square of area
  ``A_i = m_i / rho_i`` (its share of the plane, side ``sqrt(A_i)``) centred on it; its
  weight is the area of that square inside the shape (shapely), the weights normalised to
  sum 1. So a shape narrower than the particle spacing still gives its whole mass to the
  particles whose squares it touches. A shape that touches no square (between them) and
  a point release take the kernel at the point (the shape's representative point):
  ``w_i = A_i W(|x_r - x_i|, h_i)``, the 2D cubic spline, normalised (Shepard).
- A section, the segment from ``a`` to ``b`` with the unit normal
  ``n = (b_y - a_y, -(b_x - a_x)) / |b - a|`` (the right of the direction a -> b): a
  particle crossed it in a step when its straight path from the position it had to the
  one it has now meets the segment (the two positions on opposite sides of the segment's
  line, the meeting point between a and b); the sign is +1 when it went to the side n
  points to. A particle new this step (an inflow's, a split daughter) has no path and
  crosses nothing.
"""
import math

import numpy as np

from ..sph.state import FLUID

#: the 2D cubic spline's normalisation times h^2 (W = NORM / h^2 * w_shape(r / h))
NORM_2D = 15.0 / (7.0 * math.pi)


def _kernel_weights(p, idx, xr, yr):
    """(indices, weights) of the particles ``idx`` whose kernel reaches ``(xr, yr)``."""
    h = p.h[idx]
    r = np.hypot(p.x[idx, 0] - xr, p.x[idx, 1] - yr)
    near = r < 2.0 * h
    idx, r, h = idx[near], r[near], h[near]
    q = r / h
    t2, t1 = np.maximum(2.0 - q, 0.0), np.maximum(1.0 - q, 0.0)
    w = (t2 ** 3 - 4.0 * t1 ** 3) / 6.0 * NORM_2D / h ** 2 * p.m[idx] / p.rho[idx]
    keep = w > 0.0
    if not keep.any():
        raise ValueError(f"no water at (x, y) = ({xr:g}, {yr:g}) m")
    return idx[keep], w[keep] / w[keep].sum()


def plane_release_weights(model, shape):
    """(indices, weights) of the fluid particles sharing a release over the shapely
    geometry ``shape`` (a Point, or a Polygon: a disk or a polygon); the weights sum to 1
    (module docstring). Raises ``ValueError`` where no particle is there."""
    import shapely

    p = model.p
    n = p.n
    idx = np.nonzero(p.kind[:n] == FLUID)[0]
    if shape.geom_type != "Point":
        side = np.sqrt(p.m[idx] / p.rho[idx])
        x, y = p.x[idx, 0], p.x[idx, 1]
        x0, y0, x1, y1 = shape.bounds
        near = (x + side > x0) & (x - side < x1) & (y + side > y0) & (y - side < y1)
        cand, s = idx[near], 0.5 * side[near]
        if cand.size:
            cx, cy = p.x[cand, 0], p.x[cand, 1]
            boxes = shapely.box(cx - s, cy - s, cx + s, cy + s)
            shapely.prepare(shape)
            area = shapely.area(shapely.intersection(boxes, shape))
            if area.sum() > 0.0:
                keep = area > 0.0
                return cand[keep], area[keep] / area[keep].sum()
        pt = shape.representative_point()
        return _kernel_weights(p, idx, pt.x, pt.y)
    return _kernel_weights(p, idx, shape.x, shape.y)


def section_normals(ends):
    """Unit normals (k, 2) of the segments ``ends`` (k, 4): x_a, y_a, x_b, y_b."""
    e = np.asarray(ends, float).reshape(-1, 4)
    d = e[:, 2:] - e[:, :2]
    return np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]


def segment_crossings(ends, prev, now):
    """(k, n) signs: +1 / -1 where the path of each particle from ``prev`` to ``now``
    ((n, 2); NaN rows: no path) crosses segment k of ``ends`` (k, 4) along / against its
    normal, else 0. A path that ends exactly on the segment's line counts as on one side
    of it, the same for both orientations of the segment (the side the normal of its
    canonical orientation, ends in lexicographic order, points to), so a particle resting
    on the line and leaving it counts once, and a segment and its reverse count the same
    crossings with opposite signs, at the same steps."""
    e = np.asarray(ends, float).reshape(-1, 4)
    out = np.zeros((e.shape[0], now.shape[0]))
    ok = np.isfinite(prev[:, 0])
    p0, p1 = prev[ok], now[ok]
    for k, (ax, ay, bx, by) in enumerate(e):
        flip = 1.0
        if (bx, by) < (ax, ay):                 # the canonical orientation: a before b
            ax, ay, bx, by, flip = bx, by, ax, ay, -1.0
        ux, uy = bx - ax, by - ay
        s0 = ux * (p0[:, 1] - ay) - uy * (p0[:, 0] - ax)     # > 0: left of a -> b
        s1 = ux * (p1[:, 1] - ay) - uy * (p1[:, 0] - ax)
        side0, side1 = s0 <= 0.0, s1 <= 0.0                    # the side n points to
        moved = side0 != side1
        if not moved.any():
            continue
        f = np.where(moved, s0 / np.where(moved, s0 - s1, 1.0), 0.0)
        cx = p0[:, 0] + f * (p1[:, 0] - p0[:, 0])
        cy = p0[:, 1] + f * (p1[:, 1] - p0[:, 1])
        t = ((cx - ax) * ux + (cy - ay) * uy) / (ux * ux + uy * uy)
        hit = moved & (t >= 0.0) & (t < 1.0)
        sign = np.where(side1, flip, -flip)
        row = np.zeros(ok.sum())
        row[hit] = sign[hit]
        out[k, ok] = row
    return out

"""The walls of a scene, by dimension: mirror points at the ends of a channel, mirror
images across the sides of a box (``sph.line.walls``, ``sph.plane.walls``), and across
straight segments in a plane, the sides of islands, basins and banks (``[[case.walls]]``,
``sph.plane.segments``). ``fluid_mask`` says where the initial water may be."""
import numpy as np

from ..sph.line import walls as line_walls
from ..sph.plane import segments as plane_segments
from ..sph.plane import walls as plane_walls


class ChannelWalls:
    """Walls at x_min and/or x_max of a channel; a particle within ``reach_i`` of a wall
    (``sph.ghosts.wall_reach``: twice its cap on h at the start) is mirrored."""

    #: margin of ``sph.ghosts.wall_reach`` (each particle's own reach, set by the pair pass)
    image_margin = 1.5

    def __init__(self, scene):
        x_min, x_max = (float(v) for v in scene.domain.x)
        walls = []
        if scene.domain.left == "wall":
            walls.append((x_min, 1.0))
        if scene.domain.right == "wall":
            walls.append((x_max, -1.0))
        self.wall_x = np.array([w[0] for w in walls], float)
        self.wall_normal = np.array([w[1] for w in walls], float)
        self.ghosts_per_particle = len(walls)

    def __bool__(self):
        return self.wall_x.size > 0

    def mirror(self, model):
        p = model.p
        return line_walls.mirror_walls(p.n, p.state, p.scratch, self.wall_x, self.wall_normal)


class BoxWalls:
    """Wall sides of a box (x0, x1, y0, y1); a particle within its ``reach_i``
    (``sph.ghosts.wall_reach``) of a side, and within twice the largest smoothing length
    with a margin for its growth within the step, is mirrored, and across both sides near
    a corner."""

    MARGIN = 1.5
    image_margin = MARGIN

    def __init__(self, scene):
        d = scene.domain
        self.box = (float(d.x[0]), float(d.x[1]), float(d.y[0]), float(d.y[1]))
        self.flags = np.array([d.left == "wall", d.right == "wall", d.south == "wall",
                               d.north == "wall"], np.bool_)
        self.ghosts_per_particle = 3

    def __bool__(self):
        return bool(self.flags.any())

    def mirror(self, model):
        p = model.p
        n = p.n
        h = p.h[:n]
        reach = 2.0 * float(min(self.MARGIN * h.max(), p.h_cap[:n].max()))
        return plane_walls.mirror_walls(n, p.state, p.scratch, self.box, self.flags, reach)


def _wall_sign(w):
    """A wall's kind and side for the kernels: +1 an island (water outside), -1 a basin,
    +2 a line dry on its left, -2 dry on its right."""
    if w.closed:
        return 1.0 if w.fluid_side == "outside" else -1.0
    return 2.0 if w.dry == "left" else -2.0


def _split_at_touching_ends(segs, owner, tol):
    """Split segments where an end of another one lies inside them (a T-junction, a
    polygon side along a box side), so that walls meeting there share a vertex; then drop
    repeated segments (either direction). Returns (segments, their owners)."""
    out = [tuple(s) for s in segs]
    own = list(owner)
    changed = True
    while changed:
        changed = False
        ends = [(s[0], s[1]) for s in out] + [(s[2], s[3]) for s in out]
        for a, s in enumerate(out):
            ax, ay, bx, by = s
            ux, uy = bx - ax, by - ay
            length = np.hypot(ux, uy)
            for ex, ey in ends:
                t = ((ex - ax) * ux + (ey - ay) * uy) / length ** 2
                off = abs(ux * (ey - ay) - uy * (ex - ax)) / length
                if off <= tol and tol / length < t < 1.0 - tol / length:
                    out[a:a + 1] = [(ax, ay, ex, ey), (ex, ey, bx, by)]
                    own[a:a + 1] = [own[a], own[a]]
                    changed = True
                    break
            if changed:
                break
    keep, kept_own = [], []
    for s, o in zip(out, own):
        a = np.array(s)
        if any(np.abs(a - np.array(k)).max() <= tol
               or np.abs(a - np.array(k)[[2, 3, 0, 1]]).max() <= tol for k in keep):
            continue
        keep.append(s)
        kept_own.append(o)
    return np.array(keep, float).reshape(-1, 4), np.array(kept_own, np.int64)


def _segment_distance(s, t):
    """Distance between segments s and t (rows x_a, y_a, x_b, y_b)."""
    from ..scenario.walls import segments_cross

    if segments_cross(s[:2], s[2:], t[:2], t[2:], 0.0):
        return 0.0

    def point_seg(px, py, q):
        ux, uy = q[2] - q[0], q[3] - q[1]
        tt = min(max(((px - q[0]) * ux + (py - q[1]) * uy) / (ux * ux + uy * uy), 0.0), 1.0)
        return float(np.hypot(px - q[0] - tt * ux, py - q[1] - tt * uy))

    return min(point_seg(s[0], s[1], t), point_seg(s[2], s[3], t),
               point_seg(t[0], t[1], s), point_seg(t[2], t[3], s))


class SegmentWalls:
    """Walls along straight segments in a 2D box (``[[case.walls]]``: polygons, lines)
    together with the box sides that are walls (as segments too, so corners between them
    and the walls are handled alike); mirror images by ``sph.plane.segments``.

    A particle within ``reach`` of a segment (the distance to its closest point) is
    mirrored, ``reach`` twice the largest smoothing length with the box's margin for its
    growth within the step. ``ghosts_per_particle`` is an upper bound of the images of one
    particle: the segments and corners within twice the largest reach of any one segment
    (h at its cap). ``reflections`` counts the particles put back by the safety net over
    the run (also returned to the model, ``Model.wall_reflections``)."""

    MARGIN = 1.5
    #: none: the scene-wide reach, on which the images' handling of thin solids depends
    image_margin = 0.0

    def __init__(self, scene):
        d = scene.domain
        x0, x1 = (float(v) for v in d.x)
        y0, y1 = (float(v) for v in d.y)
        scale = max(1.0, abs(x0), abs(x1), abs(y0), abs(y1))
        self.tol = 1e-10 * scale
        num = scene.numerics
        reach_max = 2.0 * num.h_max_factor * num.h_factor * float(num.dx)
        # the side walls go on past an open section along the buffer zone (and the reach of
        # its particles), so that buffer particles get their images across them as the
        # fluid does: without them the first particles inside the corner miss those
        # neighbours (a 2D inflow 4 rows wide delivered 4.9 % less than it imposed)
        xa = x0 - self._open_extent(scene, "left", reach_max)
        xb = x1 + self._open_extent(scene, "right", reach_max)
        box = [(d.south, (xa, y0, xb, y0)), (d.right, (x1, y0, x1, y1)),
               (d.north, (xb, y1, xa, y1)), (d.left, (x0, y1, x0, y0))]
        segs = [s for kind, s in box if kind == "wall"]
        owner = [-1] * len(segs)
        psign = []
        for w in scene.walls:
            rows = [tuple(r) for r in w.segments()]
            segs.extend(rows)
            owner.extend([len(psign)] * len(rows))
            psign.append(_wall_sign(w))
        self.psign = np.array(psign, float)
        seg, own = _split_at_touching_ends(segs, owner, self.tol)
        self.seg = np.ascontiguousarray(seg)
        self.owner = own
        u = self.seg[:, 2:] - self.seg[:, :2]
        length = np.hypot(u[:, 0], u[:, 1])
        self.nrm = np.ascontiguousarray(np.stack([-u[:, 1], u[:, 0]], axis=1) / length[:, None])
        corners, cvert = [], []
        ns = len(self.seg)
        for k in range(ns):
            for j in range(k + 1, ns):
                for pk in (self.seg[k, :2], self.seg[k, 2:]):
                    for pj in (self.seg[j, :2], self.seg[j, 2:]):
                        if np.hypot(*(pk - pj)) <= self.tol and \
                                abs(u[k, 0] * u[j, 1] - u[k, 1] * u[j, 0]) > \
                                1e-9 * length[k] * length[j]:
                            corners.append((k, j))
                            cvert.append(0.5 * (pk + pj))
        self.corners = np.array(corners, np.int64).reshape(-1, 2)
        self.cvert = np.array(cvert, float).reshape(-1, 2)
        near = [[j for j in range(ns) if _segment_distance(self.seg[k], self.seg[j])
                 < 2.0 * reach_max] for k in range(ns)]
        self.ghosts_per_particle = max(
            (len(nk) + sum(1 for a, b in self.corners if a in nk and b in nk) for nk in near),
            default=0)
        self.box = (x0, x1, y0, y1)
        self.box_arr = np.array(self.box, float)
        self.flags = np.array([d.left == "wall", d.right == "wall", d.south == "wall",
                               d.north == "wall"], np.bool_)
        self.reflections = 0
        self._x_prev = np.zeros((0, 2))
        self._id_prev = np.zeros(0, np.int64)
        self._offsets = np.zeros(0, np.int64)
        self.vmap = np.zeros((0, 4))

    def __bool__(self):
        return self.seg.shape[0] > 0

    @staticmethod
    def _open_extent(scene, side, reach):
        """How far past an open section at ``side`` the side walls go: its buffer zone and
        the reach of its particles (0 where the side is a wall)."""
        if getattr(scene.domain, side) not in ("inflow", "outflow"):
            return 0.0
        layers = int(getattr(scene.boundary, side).buffer_layers)
        return (layers + 1.0) * float(scene.numerics.dx) + reach

    def _storage(self, cap):
        """Per-slot arrays for ``cap`` particles (kept, grown with the model's storage)."""
        if self._offsets.shape[0] < cap:
            old = self._x_prev.shape[0]
            x_prev = np.zeros((cap, 2))
            id_prev = np.full(cap, -2, np.int64)
            x_prev[:old] = self._x_prev
            id_prev[:old] = self._id_prev
            self._x_prev, self._id_prev = x_prev, id_prev
            self._offsets = np.zeros(cap, np.int64)
            self.vmap = np.zeros((cap, 4))

    def mirror(self, model):
        p = model.p
        n = p.n
        self._storage(p.capacity)
        h = p.h[:n]
        reach = 2.0 * float(min(self.MARGIN * h.max(), p.h_cap[:n].max()))
        reflected = plane_segments.reflect_crossings(n, p.state, self.seg, self.nrm,
                                                     self._x_prev, self._id_prev)
        # what history cannot tell (a particle just entered, or started on a side)
        if self.psign.size:
            reflected += plane_segments.reflect_out_of_solids(n, p.state, self.seg, self.nrm,
                                                              self.owner, self.psign)
        if self.flags.any():
            reflected += plane_walls.reflect_through_walls(n, p.state, self.box, self.flags)
        plane_segments.remember_positions(n, p.state, self._x_prev, self._id_prev)
        ng = plane_segments.make_segment_ghosts(n, n, p.state, p.scratch, self.seg, self.nrm,
                                                self.owner, self.psign, self.box_arr,
                                                self.corners, self.cvert, reach, self.tol,
                                                self._offsets, self.vmap)
        self.reflections += int(reflected)
        return int(reflected), int(ng)

    def ghost_velocities(self, model):
        """The ghosts' velocities from their sources' present velocities, (ng, 2): the
        reflections of oblique walls are not the sign flips of ``gsign``."""
        p = model.p
        out = np.empty((p.ng, 2))
        plane_segments.ghost_velocities(p.n, p.ng, p.v, p.src, self.vmap, out)
        return out


def _inside_polygon(v, x, y):
    """Points (x, y) inside the polygon v ((k, 2)), by the crossing number."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    inside = np.zeros(np.broadcast(x, y).shape, bool)
    for (xa, ya), (xb, yb) in zip(v, np.roll(v, -1, axis=0)):
        straddle = (ya > y) != (yb > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = xa + (y - ya) * (xb - xa) / (yb - ya)
        inside ^= straddle & (x < xc)
    return inside


def _dry_behind_line(seg, dry, x, y):
    """Points on the dry side of a line (its segments ``seg``): the side of the segment
    closest to each point (``dry`` "left" or "right", looking from the first vertex)."""
    best = np.full(np.shape(x), np.inf)
    side = np.zeros(np.shape(x))
    for ax, ay, bx, by in seg:
        ux, uy = bx - ax, by - ay
        t = np.clip(((x - ax) * ux + (y - ay) * uy) / (ux * ux + uy * uy), 0.0, 1.0)
        d = np.hypot(x - ax - t * ux, y - ay - t * uy)
        closer = d < best
        best = np.where(closer, d, best)
        side = np.where(closer, ux * (y - ay) - uy * (x - ax), side)
    return side > 0.0 if dry == "left" else side < 0.0


def fluid_mask(scene, x, y):
    """Where water may start: outside every island polygon (``fluid = "outside"``),
    inside every basin polygon (``"inside"``), off the dry side of every line; everywhere
    on a line and without walls."""
    walls = getattr(scene, "walls", ())
    if y is None or not walls:
        return np.ones(np.shape(x), bool)
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.ones(np.broadcast(x, y).shape, bool)
    for w in walls:
        if w.closed:
            inside = _inside_polygon(w.vertices, x, y)
            ok &= inside if w.fluid_side == "inside" else ~inside
        else:
            ok &= ~_dry_behind_line(w.segments(), w.dry, x, y)
    return ok


def scene_walls(scene):
    if scene.ndim == 1:
        return ChannelWalls(scene)
    return SegmentWalls(scene) if getattr(scene, "walls", ()) else BoxWalls(scene)


def off_lattice_note(scene, dx, at_rest):
    """A note for run.json where a segment of ``[[case.walls]]`` does not lie on a line of
    the particle lattice (cell edges of the dx lattice from x_min, y_min): the particles next
    to it start too deep (a particle and its mirror image nearly coincide along the
    staircase), so water there moves until they settle; None where every segment lies on one.
    For water starting at rest, the note suggests the relaxation that settles them first."""
    walls = getattr(scene, "walls", ())
    if not walls or scene.ndim != 2:
        return None
    x0, y0 = float(scene.domain.x[0]), float(scene.domain.y[0])

    def on_line(v, o):
        k = (v - o) / dx
        return abs(k - round(k)) <= 1e-9 * max(1.0, abs(k))

    for w in walls:
        for xa, ya, xb, yb in w.segments():
            if (xa == xb and on_line(xa, x0)) or (ya == yb and on_line(ya, y0)):
                continue
            hint = (" numerics.relax_time = 2 (s) settles them first (in a still lake inside a "
                    "rectangle turned 30 degrees: 3 mm and 0.02 m/s against 0.23 m and 0.046 "
                    "m/s)" if at_rest and not scene.numerics.relax_time else "")
            return (f"walls: the segment ({xa:g}, {ya:g})-({xb:g}, {yb:g}) (and any other) is off "
                    f"the particle lattice's lines (dx = {dx:g} m from x_min, y_min): the "
                    "particles next to it start too deep, and the water there moves until "
                    f"they settle.{hint}")
    return None

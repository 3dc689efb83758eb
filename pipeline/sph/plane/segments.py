"""Walls along straight segments in a plane by mirror images (MODEL.md section 7): the
sides of an island (a polygon with the water outside), of a basin, a bank.

Segments are rows ``(x_a, y_a, x_b, y_b)`` of ``seg`` with unit normals ``nrm``;
``corners`` lists the pairs of segments (k, j) that share a vertex ``cvert`` and are not
collinear. A fluid particle P within ``reach`` of a segment gets the image across the
segment's line, and within ``reach`` of a corner the image across both lines (the box's
corner trick). An image is kept only where it lies in the part of the solid that the
feature it came from owns, the feature whose closest point to the image is nearest:

- the image across k is kept when its foot lies on k (0 <= t <= 1) and no other segment is
  closer to it; where others are as close (an island corner's bisector, on a lattice
  aligned with the island) the images of the tied sides coincide and each carries its
  share of the mass (1/2 at a corner), which keeps the choice symmetric;
- the image across k and j is kept when the closest point of both k and j to it is their
  shared vertex and no other segment is closer;
- an image must lie on the dry side of the wall its segment belongs to (inside an island,
  outside a basin, behind a bank): none lands in the water beyond a small island;
- a segment j competes only where the particle it would mirror to the image can be water
  (``_is_fluid``: inside the box, on the wet side of every wall; ``owner`` is a segment's
  wall, -1 for a box side; ``psign`` per wall: +1 an island, -1 a basin, +2 a line dry on
  its left, -2 on its right): the solid between a basin and the box beyond it is filled
  from the basin's side however thin it is.

So every point of the solid within reach of the water is the image of at most one fluid
particle: at a concave corner of the water (a basin's corner, right angle) the three images
fill the three quadrants beyond it exactly as ``walls.make_ghosts`` does for a box; at a
convex corner (an island's corner) the images across the two sides split the solid corner
between them along its bisector (images on the bisector shared), and a particle in the wedge beyond the vertex, which faces
neither side, gets none (its neighbours' images already fill the corner). Images beyond
the middle of a solid thinner than twice the reach with water on both sides are dropped
the same way (their closest segment is the far side); the pair terms themselves still see
through such a solid (no visibility test in the pair loops): a wall with water on both
sides must be thicker than the kernel support. On a lattice whose lines hold the segments (an island aligned
with the particle lattice) the images are lattice points, each counted once, and still
water stays still to round-off. At corners that are not right angles the corner image
covers the vertex wedge only in part.

A ghost has its particle's mass (times its share) and velocity M v_i, M the reflection (I - 2 n n^T) or the product of two;
``vmap[g]`` holds M (m00, m01, m10, m11) and ``sc.gsign[g]`` its diagonal (exact for
walls along the axes). The state of a ghost is synced from ``sc.src`` as for the box.

The safety net (``reflect_crossings``): a fluid particle whose path since the last call
(``x_prev``, kept with its id ``id_prev``) crosses a segment is reflected back across it,
position and velocity, as often as its path crosses one (a corner), and counted; then
(``reflect_out_of_solids``) one still on the dry side of a wall (a particle that has just
entered or been split, or started on a side) is mirrored back across its nearest side.

The pair terms of a particle and a ghost cancel those of the ghost's particle and the
particle's ghost (what makes the wall a zero-flux boundary for the tracer) only where both
ghosts exist: at an island's corner, where the two sides split the solid, the diffusive
flux across the bisector is not exactly antisymmetric, and solute mass with Du > 0 is kept
there to the size of that flux, not to round-off (volume is exact; measured: -3e-4 of the
mass in 1 s for a 0.4 m island in a 2 m x 1 m sloshing box at dx = 0.1 m, h = 1.2 dx,
Du = 0.01 m2/s; a basin's concave corners keep it to round-off). Line images and pair visibility
cannot both be exact at a convex corner: exact density needs the split, exact pairing
needs every particle near a side's line to have its image across it.

Cost: O(particles x segments) per step (no spatial index of the segments).
"""
import math

from numba import njit, prange


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _foot(seg, k, px, py):
    """(t, distance): the unclamped parameter of the foot of P along segment k and the
    distance from P to the segment (its closest point)."""
    ax = seg[k, 0]
    ay = seg[k, 1]
    ux = seg[k, 2] - ax
    uy = seg[k, 3] - ay
    t = ((px - ax) * ux + (py - ay) * uy) / (ux * ux + uy * uy)
    tc = min(max(t, 0.0), 1.0)
    dx = px - (ax + tc * ux)
    dy = py - (ay + tc * uy)
    return t, math.sqrt(dx * dx + dy * dy)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _reflect(seg, nrm, k, px, py):
    """P mirrored across the line of segment k."""
    d = (px - seg[k, 0]) * nrm[k, 0] + (py - seg[k, 1]) * nrm[k, 1]
    return px - 2.0 * d * nrm[k, 0], py - 2.0 * d * nrm[k, 1]


@njit(cache=True, nogil=True, error_model="numpy")
def _inside_polygon(seg, owner, q, px, py):
    """Whether P is inside polygon q (the segments ``owner == q``), by the crossing number."""
    inside = False
    for k in range(seg.shape[0]):
        if owner[k] != q:
            continue
        ya = seg[k, 1]
        yb = seg[k, 3]
        if (ya > py) != (yb > py):
            xc = seg[k, 0] + (py - ya) * (seg[k, 2] - seg[k, 0]) / (yb - ya)
            if px < xc:
                inside = not inside
    return inside


@njit(cache=True, nogil=True, error_model="numpy")
def _dry_of(seg, owner, psign, w, px, py):
    """Whether P is on the dry side of wall w: inside an island (``psign[w]`` +1), outside
    a basin (-1), on the dry side of a line (+2 left, -2 right, looking from its first
    vertex to its last; the side of its segment closest to P; on the line is wet)."""
    if abs(psign[w]) == 1.0:
        return _inside_polygon(seg, owner, w, px, py) == (psign[w] > 0.0)
    best = 1e300
    side = 0.0
    for k in range(seg.shape[0]):
        if owner[k] != w:
            continue
        d = _foot(seg, k, px, py)[1]
        if d < best:
            best = d
            side = (seg[k, 2] - seg[k, 0]) * (py - seg[k, 1]) - (seg[k, 3] - seg[k, 1]) * (px - seg[k, 0])
    return side * psign[w] > 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _is_fluid(px, py, seg, owner, psign, box):
    """Whether water may be at P: inside the box and on the wet side of every wall (a
    segment's wall is ``owner``, -1 for a box side)."""
    if px < box[0] or px > box[1] or py < box[2] or py > box[3]:
        return False
    for w in range(psign.shape[0]):
        if _dry_of(seg, owner, psign, w, px, py):
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _in_solid_of(seg, owner, psign, k, qx, qy):
    """Whether Q is on the dry side of the wall segment k belongs to (true for a box
    side: its images lie outside the box)."""
    q = owner[k]
    if q < 0:
        return True
    return _dry_of(seg, owner, psign, q, qx, qy)


@njit(cache=True, nogil=True, error_model="numpy")
def _competes(seg, nrm, owner, psign, box, j, qx, qy):
    """Whether segment j could also make the image Q: only when the particle that j would
    mirror to Q can be water (else Q is j's in name only, as beyond a thin solid whose far
    side is dry)."""
    rx, ry = _reflect(seg, nrm, j, qx, qy)
    return _is_fluid(rx, ry, seg, owner, psign, box)


@njit(cache=True, nogil=True, error_model="numpy")
def _owns_single(seg, nrm, owner, psign, box, k, qx, qy, tol):
    """The share of the image Q across segment k that is k's: 0 unless its foot lies on k
    and no competing segment is closer; 1 / (1 + ties) when competing segments are as
    close (to ``tol``: the bisector of an island's corner), so that the images of both
    sides there count once together and the choice is symmetric."""
    t, dk = _foot(seg, k, qx, qy)
    if t < 0.0 or t > 1.0 or not _in_solid_of(seg, owner, psign, k, qx, qy):
        return 0.0
    ties = 0
    for j in range(seg.shape[0]):
        if j == k:
            continue
        dj = _foot(seg, j, qx, qy)[1]
        if dj <= dk + tol and _competes(seg, nrm, owner, psign, box, j, qx, qy):
            if dj < dk - tol:
                return 0.0
            ties += 1
    return 1.0 / (1.0 + ties)


@njit(cache=True, nogil=True, error_model="numpy")
def _owns_corner(seg, nrm, owner, psign, box, k, j, vx, vy, qx, qy, tol):
    """Whether the image Q across segments k and j lies in the wedge of their shared
    vertex V: the closest point of k and of j to Q is V and no competing segment is
    closer."""
    if not (_in_solid_of(seg, owner, psign, k, qx, qy)
            and _in_solid_of(seg, owner, psign, j, qx, qy)):
        return False
    dv = math.sqrt((qx - vx) ** 2 + (qy - vy) ** 2)
    for s in range(seg.shape[0]):
        t, ds = _foot(seg, s, qx, qy)
        if s == k or s == j:
            if -1e-12 <= t <= 1.0 + 1e-12:      # foot on the segment: a side's image
                return False
        elif ds < dv - tol and _competes(seg, nrm, owner, psign, box, s, qx, qy):
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _emit(x, v, m, src, gsign, vmap, g, i, qx, qy, a, b, c, d, share):
    x[g, 0] = qx
    x[g, 1] = qy
    vx = v[i, 0]
    vy = v[i, 1]
    v[g, 0] = a * vx + b * vy
    v[g, 1] = c * vx + d * vy
    m[g] = share * m[i]
    src[g] = i
    gsign[g, 0] = a
    gsign[g, 1] = d
    vmap[g, 0] = a
    vmap[g, 1] = b
    vmap[g, 2] = c
    vmap[g, 3] = d


@njit(cache=True, nogil=True, error_model="numpy")
def _images(i, x, v, m, src, gsign, vmap, seg, nrm, owner, psign, box, corners, cvert, reach,
            tol, g, write):
    """The images of particle i (written from slot g when ``write``); returns how many."""
    px = x[i, 0]
    py = x[i, 1]
    count = 0
    for k in range(seg.shape[0]):
        if _foot(seg, k, px, py)[1] >= reach:
            continue
        qx, qy = _reflect(seg, nrm, k, px, py)
        share = _owns_single(seg, nrm, owner, psign, box, k, qx, qy, tol)
        if share == 0.0:
            continue
        if write:
            nx = nrm[k, 0]
            ny = nrm[k, 1]
            _emit(x, v, m, src, gsign, vmap, g + count, i, qx, qy, 1.0 - 2.0 * nx * nx,
                  -2.0 * nx * ny, -2.0 * nx * ny, 1.0 - 2.0 * ny * ny, share)
        count += 1
    for c in range(corners.shape[0]):
        vx = cvert[c, 0]
        vy = cvert[c, 1]
        if (px - vx) ** 2 + (py - vy) ** 2 >= reach * reach:
            continue
        k = corners[c, 0]
        j = corners[c, 1]
        rx, ry = _reflect(seg, nrm, k, px, py)
        qx, qy = _reflect(seg, nrm, j, rx, ry)
        if not _owns_corner(seg, nrm, owner, psign, box, k, j, vx, vy, qx, qy, tol):
            continue
        if write:
            # M = R_j R_k, R = I - 2 n n^T
            ax = 1.0 - 2.0 * nrm[k, 0] * nrm[k, 0]
            ab = -2.0 * nrm[k, 0] * nrm[k, 1]
            ad = 1.0 - 2.0 * nrm[k, 1] * nrm[k, 1]
            bx = 1.0 - 2.0 * nrm[j, 0] * nrm[j, 0]
            bb = -2.0 * nrm[j, 0] * nrm[j, 1]
            bd = 1.0 - 2.0 * nrm[j, 1] * nrm[j, 1]
            _emit(x, v, m, src, gsign, vmap, g + count, i, qx, qy, bx * ax + bb * ab,
                  bx * ab + bb * ad, bb * ax + bd * ab, bb * ab + bd * ad, 1.0)
        count += 1
    return count


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def make_segment_ghosts(n, g0, p, sc, seg, nrm, owner, psign, box, corners, cvert, reach, tol,
                        offsets, vmap):
    """Append the images of the active particles ``0..n-1`` (fluid and the buffer particles
    of open sections, which are water beside the section) from slot ``g0`` on (after the
    active particles and any ghosts already there), in particle order; return their
    number (-1 when the storage is full). ``offsets`` (capacity) is scratch."""
    x = p.x
    v = p.v
    m = p.m
    kind = p.kind
    src = sc.src
    gsign = sc.gsign
    cap = x.shape[0]
    for i in prange(n):
        offsets[i] = 0
        if kind[i] >= 0:
            offsets[i] = _images(i, x, v, m, src, gsign, vmap, seg, nrm, owner, psign, box,
                                 corners, cvert, reach, tol, 0, False)
    total = 0
    for i in range(n):
        c = offsets[i]
        offsets[i] = total
        total += c
    if g0 + total > cap:
        return -1
    for i in prange(n):
        last = total if i == n - 1 else offsets[i + 1]
        if kind[i] >= 0 and last > offsets[i]:      # only the particles that have images
            _images(i, x, v, m, src, gsign, vmap, seg, nrm, owner, psign, box, corners, cvert,
                    reach, tol, g0 + offsets[i], True)
    return total


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _crossing(seg, k, ax, ay, bx, by):
    """Where the path a -> b crosses segment k, as its parameter s in (0, 1); 2 if it does
    not (a start or an end on the segment's line is no crossing)."""
    wx = seg[k, 0]
    wy = seg[k, 1]
    ux = seg[k, 2] - wx
    uy = seg[k, 3] - wy
    da = ux * (ay - wy) - uy * (ax - wx)
    db = ux * (by - wy) - uy * (bx - wx)
    if not ((da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0)):
        return 2.0
    s = da / (da - db)
    cx = ax + s * (bx - ax)
    cy = ay + s * (by - ay)
    w = ((cx - wx) * ux + (cy - wy) * uy) / (ux * ux + uy * uy)
    if w < 0.0 or w > 1.0:
        return 2.0
    return s


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def reflect_crossings(n, p, seg, nrm, x_prev, id_prev):
    """Safety net: a fluid particle whose path from ``x_prev`` (the same particle: ids
    equal) crosses a segment is reflected back across it, position and velocity (free
    slip), at each crossing in turn (at most 8); returns the number of reflections."""
    x = p.x
    v = p.v
    kind = p.kind
    ids = p.ids
    count = 0
    for i in prange(n):
        if kind[i] != 0 or ids[i] < 0 or id_prev[i] != ids[i]:
            continue
        ax = x_prev[i, 0]
        ay = x_prev[i, 1]
        bx = x[i, 0]
        by = x[i, 1]
        vx = v[i, 0]
        vy = v[i, 1]
        hits = 0
        last = -1
        for _ in range(8):
            best = 2.0
            kb = -1
            for k in range(seg.shape[0]):
                if k == last:       # the reflected path leaves the line it just hit
                    continue        # (its start on that line is round-off either side)
                s = _crossing(seg, k, ax, ay, bx, by)
                if s < best:
                    best = s
                    kb = k
            if kb < 0:
                break
            last = kb
            cx = ax + best * (bx - ax)
            cy = ay + best * (by - ay)
            dn = (bx - seg[kb, 0]) * nrm[kb, 0] + (by - seg[kb, 1]) * nrm[kb, 1]
            bx -= 2.0 * dn * nrm[kb, 0]
            by -= 2.0 * dn * nrm[kb, 1]
            dn = vx * nrm[kb, 0] + vy * nrm[kb, 1]
            vx -= 2.0 * dn * nrm[kb, 0]
            vy -= 2.0 * dn * nrm[kb, 1]
            ax = cx
            ay = cy
            hits += 1
        if hits > 0:
            x[i, 0] = bx
            x[i, 1] = by
            v[i, 0] = vx
            v[i, 1] = vy
            count += hits
    return count


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def reflect_out_of_solids(n, p, seg, nrm, owner, psign):
    """Safety net that needs no history: a fluid particle on the dry side of a wall (inside
    an island, outside a basin, behind a bank where its closest point of the bank is not an
    end) is mirrored back across the wall's segment closest to it, position and velocity;
    returns how many."""
    x = p.x
    v = p.v
    kind = p.kind
    count = 0
    for i in prange(n):
        if kind[i] != 0:
            continue
        for q in range(psign.shape[0]):
            px = x[i, 0]
            py = x[i, 1]
            best = 1e300
            tb = 0.5
            kb = -1
            for k in range(seg.shape[0]):
                if owner[k] == q:
                    f = _foot(seg, k, px, py)
                    if f[1] < best:
                        best = f[1]
                        tb = f[0]
                        kb = k
            if kb < 0 or not _dry_of(seg, owner, psign, q, px, py):
                continue
            if abs(psign[q]) != 1.0 and (tb < 0.0 or tb > 1.0):
                continue                    # beyond a bank's end: no side to trust
            dn = (px - seg[kb, 0]) * nrm[kb, 0] + (py - seg[kb, 1]) * nrm[kb, 1]
            x[i, 0] = px - 2.0 * dn * nrm[kb, 0]
            x[i, 1] = py - 2.0 * dn * nrm[kb, 1]
            dn = v[i, 0] * nrm[kb, 0] + v[i, 1] * nrm[kb, 1]
            v[i, 0] -= 2.0 * dn * nrm[kb, 0]
            v[i, 1] -= 2.0 * dn * nrm[kb, 1]
            count += 1
    return count


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def remember_positions(n, p, x_prev, id_prev):
    """Keep the positions and ids of particles ``0..n-1`` for the next crossing test."""
    x = p.x
    ids = p.ids
    for i in prange(n):
        x_prev[i, 0] = x[i, 0]
        x_prev[i, 1] = x[i, 1]
        id_prev[i] = ids[i]


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def ghost_velocities(n, ng, v, src, vmap, out):
    """The velocities of the ghosts ``n..n+ng-1`` mapped from their sources' present
    velocities (``out``, (ng, 2)): what a grid interpolation should use."""
    for k in prange(ng):
        g = n + k
        i = src[g]
        vx = v[i, 0]
        vy = v[i, 1]
        out[k, 0] = vmap[g, 0] * vx + vmap[g, 1] * vy
        out[k, 1] = vmap[g, 2] * vx + vmap[g, 3] * vy

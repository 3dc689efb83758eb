"""Walls along the sides of a box [x0, x1] x [y0, y1] by mirror images (MODEL.md section 7).

A fluid particle within ``reach`` of a wall side has a ghost mirrored across it, with its
mass and the velocity component normal to that side reversed (no penetration, free slip);
near a corner the image across both sides is added too, so a corner particle's
neighbourhood is complete. The buffer particles of an open section (beyond an open end of
the box, between the side walls) are mirrored across the side walls as the fluid is: they
are water next to the section, and without their images the fluid particles in the corner
where the section meets a side wall miss those neighbours (measured: a subcritical inflow
imposing 1 m/s at 1 m into a channel 4 rows wide settled at h = 0.981 m, u = 0.987 m/s,
the first particle by the wall at h = 0.922, u = 0.666; with them the imposed state
exactly). ``sc.src[g]`` is the particle ghost g mirrors and
``sc.gsign[g]`` the signs (+-1, +-1) that map its velocity to the ghost's; density,
smoothing length, beta and concentrations are copied after the density solve
(``sph.ghosts``). ``walls`` holds which sides are walls: (x0, x1, y0, y1) as 0/1.
"""
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _ghost(p, sc, g, i, gx, gy, sx, sy):
    p.x[g, 0] = gx
    p.x[g, 1] = gy
    p.v[g, 0] = sx * p.v[i, 0]
    p.v[g, 1] = sy * p.v[i, 1]
    p.m[g] = p.m[i]
    sc.src[g] = i
    sc.gsign[g, 0] = sx
    sc.gsign[g, 1] = sy


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _mirrors(c, lo, hi, wall_lo, wall_hi, reach):
    """Along one axis: how many wall sides within ``reach`` of coordinate c mirror it (0, 1
    or 2) and the mirrored coordinates."""
    k = 0
    m0 = 0.0
    m1 = 0.0
    if wall_lo and c - lo < reach:
        m0 = 2.0 * lo - c
        k = 1
    if wall_hi and hi - c < reach:
        if k == 0:
            m0 = 2.0 * hi - c
        else:
            m1 = 2.0 * hi - c
        k += 1
    return k, m0, m1


@njit(cache=True, nogil=True, error_model="numpy")
def make_ghosts(n, p, sc, box, walls, reach):
    """Append the ghosts after the ``n`` active particles; return their number (-1 when
    the storage is full). ``box`` = (x0, x1, y0, y1); a particle within the lesser of
    ``reach`` and its ``p.reach`` of a side is mirrored across it."""
    cap = p.x.shape[0]
    x0, x1, y0, y1 = box
    g = n
    for i in range(n):
        if p.kind[i] < 0:
            continue
        xi = p.x[i, 0]
        yi = p.x[i, 1]
        r_i = min(reach, p.reach[i])            # its own need (sph.ghosts.wall_reach)
        nx, mx0, mx1 = _mirrors(xi, x0, x1, walls[0], walls[1], r_i)
        ny, my0, my1 = _mirrors(yi, y0, y1, walls[2], walls[3], r_i)
        if g + nx + ny + nx * ny > cap:
            return -1
        for a in range(nx):
            _ghost(p, sc, g, i, mx0 if a == 0 else mx1, yi, -1.0, 1.0)
            g += 1
        for b in range(ny):
            gy = my0 if b == 0 else my1
            _ghost(p, sc, g, i, xi, gy, 1.0, -1.0)
            g += 1
            for a in range(nx):                 # near a corner: the image across both
                _ghost(p, sc, g, i, mx0 if a == 0 else mx1, gy, -1.0, -1.0)
                g += 1
    return g - n


@njit(cache=True, nogil=True, error_model="numpy")
def reflect_through_walls(n, p, box, walls):
    """Safety net: a fluid or buffer particle that crossed a wall side is reflected back
    (position and normal velocity); returns how many. (A buffer particle lies beyond an
    open side, which is no wall: only the side walls along its section can turn it.)"""
    x0, x1, y0, y1 = box
    count = 0
    for i in range(n):
        if p.kind[i] < 0:
            continue
        if walls[0] and p.x[i, 0] < x0:
            p.x[i, 0] = 2.0 * x0 - p.x[i, 0]
            p.v[i, 0] = -p.v[i, 0]
            count += 1
        if walls[1] and p.x[i, 0] > x1:
            p.x[i, 0] = 2.0 * x1 - p.x[i, 0]
            p.v[i, 0] = -p.v[i, 0]
            count += 1
        if walls[2] and p.x[i, 1] < y0:
            p.x[i, 1] = 2.0 * y0 - p.x[i, 1]
            p.v[i, 1] = -p.v[i, 1]
            count += 1
        if walls[3] and p.x[i, 1] > y1:
            p.x[i, 1] = 2.0 * y1 - p.x[i, 1]
            p.v[i, 1] = -p.v[i, 1]
            count += 1
    return count


@njit(cache=True, nogil=True, error_model="numpy")
def mirror_walls(n, p, sc, box, walls, reach):
    """Reflect particles that crossed a wall, then make the ghosts: (reflected, ghosts)."""
    reflected = reflect_through_walls(n, p, box, walls)
    return reflected, make_ghosts(n, p, sc, box, walls, reach)

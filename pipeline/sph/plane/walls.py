"""Walls along the sides of a box [x0, x1] x [y0, y1] by mirror images (MODEL.md section 7).

A fluid particle within ``reach`` of a wall side has a ghost mirrored across it, with its
mass and the velocity component normal to that side reversed (no penetration, free slip);
near a corner the image across both sides is added too, so a corner particle's
neighbourhood is complete. ``sc.src[g]`` is the particle ghost g mirrors and
``sc.gsign[g]`` the signs (+-1, +-1) that map its velocity to the ghost's; density,
smoothing length, beta and concentrations are copied after the density solve
(``sph.ghosts``). ``walls`` holds which sides are walls: (x0, x1, y0, y1) as 0/1.
"""
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _ghost(p, sc, g, i, gx, gy, sx, sy):
    p.x[g, 0] = gx
    p.x[g, 1] = gy
    p.v[g, 0] = sx * p.v[i, 0]
    p.v[g, 1] = sy * p.v[i, 1]
    p.m[g] = p.m[i]
    sc.src[g] = i
    sc.gsign[g, 0] = sx
    sc.gsign[g, 1] = sy


@njit(cache=True, nogil=True)
def make_ghosts(n, p, sc, box, walls, reach):
    """Append the ghosts after the ``n`` active particles; return their number (-1 when
    the storage is full). ``box`` = (x0, x1, y0, y1)."""
    cap = p.x.shape[0]
    x0, x1, y0, y1 = box
    g = n
    for i in range(n):
        if p.kind[i] != 0:
            continue
        xi = p.x[i, 0]
        yi = p.x[i, 1]
        # the mirror x positions (and their sign) this particle needs, the same for y
        nx = 0
        mx0 = 0.0
        mx1 = 0.0
        if walls[0] and xi - x0 < reach:
            mx0 = 2.0 * x0 - xi
            nx += 1
        if walls[1] and x1 - xi < reach:
            if nx == 0:
                mx0 = 2.0 * x1 - xi
            else:
                mx1 = 2.0 * x1 - xi
            nx += 1
        ny = 0
        my0 = 0.0
        my1 = 0.0
        if walls[2] and yi - y0 < reach:
            my0 = 2.0 * y0 - yi
            ny += 1
        if walls[3] and y1 - yi < reach:
            if ny == 0:
                my0 = 2.0 * y1 - yi
            else:
                my1 = 2.0 * y1 - yi
            ny += 1
        need = nx + ny + nx * ny
        if g + need > cap:
            return -1
        for a in range(nx):
            gx = mx0 if a == 0 else mx1
            _ghost(p, sc, g, i, gx, yi, -1.0, 1.0)
            g += 1
        for b in range(ny):
            gy = my0 if b == 0 else my1
            _ghost(p, sc, g, i, xi, gy, 1.0, -1.0)
            g += 1
            for a in range(nx):
                gx = mx0 if a == 0 else mx1
                _ghost(p, sc, g, i, gx, gy, -1.0, -1.0)
                g += 1
    return g - n


@njit(cache=True, nogil=True)
def reflect_through_walls(n, p, box, walls):
    """Safety net: a fluid particle that crossed a wall side is reflected back (position
    and normal velocity); returns how many."""
    x0, x1, y0, y1 = box
    count = 0
    for i in range(n):
        if p.kind[i] != 0:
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


@njit(cache=True, nogil=True)
def mirror_walls(n, p, sc, box, walls, reach):
    """Reflect particles that crossed a wall, then make the ghosts: (reflected, ghosts)."""
    reflected = reflect_through_walls(n, p, box, walls)
    return reflected, make_ghosts(n, p, sc, box, walls, reach)

"""Wall boundaries on a line: mirror points (MODEL.md section 7).

For straight walls the paper's modified virtual boundary particles reduce to mirror
(ghost) particles: each fluid particle within ``reach_i`` of a wall at x_w has a ghost at
2 x_w - x_i with its mass, density, smoothing length, beta and concentration, and the
opposite normal velocity. Ghosts stop penetration (pressure and artificial viscosity of
the approaching mirror pair) and give free slip; the solute pair terms of a particle and a
ghost cancel in the total, so the wall is a zero-flux boundary for the tracer.
"""
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def make_ghosts(n, p, sc, wall_x, wall_normal):
    """Append ghosts after the ``n`` active particles; return their number (-1 when the
    storage is full).

    ``wall_normal`` is +1 for a wall bounding the fluid on its left (fluid at x > x_w) and
    -1 for one on its right. ``sc.src[g]`` is the fluid particle ghost ``g`` mirrors.
    """
    cap = p.x.shape[0]
    g = n
    for w_ in range(wall_x.shape[0]):
        xw = wall_x[w_]
        nrm = wall_normal[w_]
        for i in range(n):
            if p.kind[i] != 0:
                continue
            dist = (p.x[i] - xw) * nrm
            if dist < p.reach[i]:
                if g >= cap:
                    return -1
                p.x[g] = 2.0 * xw - p.x[i]
                p.v[g] = -p.v[i]
                p.m[g] = p.m[i]
                sc.src[g] = i
                sc.gsign[g] = -1.0
                g += 1
    return g - n


@njit(cache=True, nogil=True, error_model="numpy")
def reflect_through_walls(n, p, wall_x, wall_normal):
    """Safety net: a fluid particle that crossed a wall is reflected back; returns how many."""
    count = 0
    for w_ in range(wall_x.shape[0]):
        xw = wall_x[w_]
        nrm = wall_normal[w_]
        for i in range(n):
            if p.kind[i] == 0 and (p.x[i] - xw) * nrm < 0.0:
                p.x[i] = 2.0 * xw - p.x[i]
                p.v[i] = -p.v[i]
                count += 1
    return count


@njit(cache=True, nogil=True, error_model="numpy")
def mirror_walls(n, p, sc, wall_x, wall_normal):
    """Reflect particles that crossed a wall, then make the ghosts: (reflected, ghosts)."""
    reflected = reflect_through_walls(n, p, wall_x, wall_normal)
    return reflected, make_ghosts(n, p, sc, wall_x, wall_normal)

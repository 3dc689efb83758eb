"""Wall boundaries by mirror particles (MODEL.md section 7).

For straight walls the paper's modified virtual boundary particles reduce to mirror
(ghost) particles: each fluid particle within ``reach_i`` of a wall at x_w has a ghost at
2 x_w - x_i with its mass, density, smoothing length, beta and concentration, and the
opposite normal velocity. Ghosts stop penetration (pressure and artificial viscosity of
the approaching mirror pair) and give free slip; the solute pair terms of a particle and a
ghost cancel in the total, so the wall is a zero-flux boundary for the tracer.
"""
from numba import njit


@njit(cache=True, nogil=True)
def make_ghosts(n, kind, x, v, m, reach, wall_x, wall_normal, src):
    """Append ghosts after the ``n`` fluid particles; return their number.

    ``wall_normal`` is +1 for a wall bounding the fluid on its left (fluid at x > x_w) and
    -1 for one on its right. ``src[g]`` is the fluid particle ghost ``g`` mirrors.
    """
    cap = x.shape[0]
    g = n
    for w_ in range(wall_x.shape[0]):
        xw = wall_x[w_]
        nrm = wall_normal[w_]
        for i in range(n):
            if kind[i] != 0:
                continue
            dist = (x[i] - xw) * nrm
            if dist < reach[i]:
                if g >= cap:
                    return -1
                x[g] = 2.0 * xw - x[i]
                v[g] = -v[i]
                m[g] = m[i]
                src[g] = i
                g += 1
    return g - n


@njit(cache=True, nogil=True)
def sync_ghosts(n, ng, src, rho, h, beta):
    """Copy density, smoothing length and beta from the mirrored particles to the ghosts."""
    for g in range(n, n + ng):
        i = src[g]
        rho[g] = rho[i]
        h[g] = h[i]
        beta[g] = beta[i]


@njit(cache=True, nogil=True)
def sync_ghost_field(n, ng, src, f):
    """Copy a scalar field (a concentration) to the ghosts."""
    for g in range(n, n + ng):
        f[g] = f[src[g]]


@njit(cache=True, nogil=True)
def reflect_through_walls(n, kind, x, v, wall_x, wall_normal):
    """Safety net: a fluid particle that crossed a wall is reflected back; returns how many."""
    count = 0
    for w_ in range(wall_x.shape[0]):
        xw = wall_x[w_]
        nrm = wall_normal[w_]
        for i in range(n):
            if kind[i] == 0 and (x[i] - xw) * nrm < 0.0:
                x[i] = 2.0 * xw - x[i]
                v[i] = -v[i]
                count += 1
    return count

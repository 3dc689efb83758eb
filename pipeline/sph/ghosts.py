"""Wall ghosts take the state of the particle they mirror (``sc.src``), whatever the wall
geometry (mirror points on a line, mirror segments in a plane); and how near a wall a
particle must be to need one (``wall_reach``)."""
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def sync_ghosts(n, ng, p, sc):
    """Copy density, smoothing length and beta from the mirrored particles to the ghosts."""
    for g in range(n, n + ng):
        i = sc.src[g]
        p.rho[g] = p.rho[i]
        p.h[g] = p.h[i]
        p.beta[g] = p.beta[i]


@njit(cache=True, nogil=True, error_model="numpy")
def sync_ghost_field(n, ng, src, f):
    """Copy a scalar field (a concentration) to the ghosts."""
    for g in range(n, n + ng):
        f[g] = f[src[g]]


@njit(cache=True, nogil=True, error_model="numpy")
def wall_reach(n, p, cells, margin):
    """p.reach_i = 2 margin max(h_i, H_i), H_i the largest smoothing length of any particle
    whose support reaches the cell of i (``cells.reach``, of this step's cell list): the
    distance from a straight wall within which particle i needs its image there, with
    ``margin`` for the motion and growth of h until the next step's images are made.

    A fluid particle k pairs with the image i' of i only if |x_k - x_i'| < 2 max(h_k, h_i),
    and for k and i on the same side of the wall's line |x_k - x_i| <= |x_k - x_i'| (a
    reflection moves a point away from every point on its own side) while
    |x_k - x_i'| >= d_i, i's distance to the line: so h_k <= H_i where h_k > h_i, and the
    image is needed only if d_i < 2 max(h_i, H_i). Far from a drying front this is a few
    spacings, where twice the largest h of the scene (what the box walls used) mirrored
    every particle within 2 h_cap of a wall: case 6 at t = 2 s had 10,842 images of which
    3,430 paired with any particle."""
    reach = p.reach
    h = p.h
    cell_of = cells.cell_of
    hr = cells.reach
    for i in range(n):
        reach[i] = 2.0 * margin * max(h[i], hr[cell_of[i]])

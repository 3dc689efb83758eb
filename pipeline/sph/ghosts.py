"""Wall ghosts take the state of the particle they mirror (``sc.src``), whatever the wall
geometry (mirror points on a line, mirror segments in a plane)."""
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

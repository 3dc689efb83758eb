"""The pair pass of a step, in one compiled call: neighbour list, density, smoothing length
and beta, ghost states, and the internal acceleration (the terms' own modules hold the
physics; this only sequences them so that a step pays one dispatch, not ten)."""
from numba import njit

from .bed import BED_POINT
from .density import summation_density
from .ghosts import sync_ghosts, wall_reach
from .momentum import gather_pair_fields, internal_acceleration
from .neighbours import build_cells, cell_max_h, gather_sorted


@njit(cache=True, nogil=True, error_model="numpy")
def pair_pass(n, ng, p, sc, cells, g, rho_w, eta, viscosity, tol, max_iter, lattice_sum,
              bed_form, wall_margin):
    """Density (Newton-Raphson, ``density``) then pressure and viscosity (``momentum``) of
    particles ``0..n-1`` with ``ng`` wall ghosts after them. Returns the largest number
    of Newton iterations. ``bed_form``: ``sph.bed.BED_*``; a pair form needs ``p.b`` of the
    fluid particles at these positions. ``wall_margin`` > 0: the distance from a wall
    within which each particle needs an image at the next step (``ghosts.wall_reach``)."""
    n_all = n + ng
    build_cells(p.x, n_all, cells)
    gather_sorted(n_all, cells.order, p.x, sc.xs)
    gather_sorted(n_all, cells.order, p.m, sc.ms)
    it = summation_density(n, n_all, p, sc, cells, tol, max_iter, lattice_sum)
    sync_ghosts(n, ng, p, sc)
    cell_max_h(n_all, p.h, cells)
    if wall_margin > 0.0:
        wall_reach(n, p, cells, wall_margin)
    gather_pair_fields(n, n_all, cells.order, p, sc, g, rho_w, bed_form != BED_POINT,
                       lattice_sum)
    internal_acceleration(n, n_all, p, sc, cells, g, rho_w, eta, viscosity, bed_form)
    return it

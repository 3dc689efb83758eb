"""Bed-slope source term of the momentum equation (paper eq. 11, MODEL.md section 3):

    dv_i/dt += -g grad(b)_i

with grad(b)_i from the bottom particles (``line.bottom`` on a line)."""
from numba import njit, prange

from .geometry import add_to, point


@njit(cache=True, nogil=True, parallel=True)
def add_bed_slope(n, p, acc, g):
    """a_i -= g grad(b)_i for particles 0..n-1."""
    grad_b = p.grad_b     
    for i in prange(n):
        add_to(acc, i, -g, point(grad_b, i))

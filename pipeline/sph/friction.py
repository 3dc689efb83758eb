"""Manning bed friction, integrated semi-implicitly in each half kick (MODEL.md section 3).

    S_f = n^2 v |v| / d^(4/3)
    v <- (v + dt/2 a) / (1 + dt/2 g n^2 |v| / d^(4/3))

The explicit form blows up as d -> 0; the implicit denominator is >= 1, so friction can
only slow a particle down, never reverse it, however thin the water.
"""
from numba import njit, prange


@njit(cache=True, nogil=True, parallel=True)
def kick_with_friction(n, v, acc, half_dt, g, nman, depth):
    """Half kick ``v += half_dt * acc`` with implicit Manning friction, in place."""
    for i in prange(n):
        nn = nman[i]
        k = half_dt * g * nn * nn * abs(v[i]) / depth[i] ** (4.0 / 3.0)
        v[i] = (v[i] + half_dt * acc[i]) / (1.0 + k)


@njit(cache=True, nogil=True, parallel=True)
def kick(n, v, acc, half_dt):
    """Half kick ``v += half_dt * acc`` (no friction), in place."""
    for i in prange(n):
        v[i] += half_dt * acc[i]

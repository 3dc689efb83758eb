"""Leap-frog updates (kick, drift, time step; MODEL.md section 6) and Manning bed friction,
integrated semi-implicitly in each half kick (MODEL.md section 3).

    S_f = n^2 v |v| / d^(4/3)
    v <- (v + dt/2 a) / (1 + dt/2 g n^2 |v| / d^(4/3))

The explicit form blows up as d -> 0; the implicit denominator is >= 1, so friction can
only slow a particle down, never reverse it, however thin the water.

These kernels run once or twice a step on a few arrays each and take them as arrays (a
named tuple costs a few microseconds more to dispatch than its arrays, which shows in the
step time of small scenes); the pair terms take the state bundles.
"""
import math

import numpy as np
from numba import njit, prange

from .geometry import add_to, point, quotient, speed, store


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def kick_with_friction(n, kind, v, acc, half_dt, g, nman, rho, rho_w):
    """Half kick ``v += half_dt * acc`` with implicit Manning friction, in place (fluid only)."""
    for i in prange(n):
        if kind[i] != 0:
            continue
        nn = nman[i]
        k = half_dt * g * nn * nn * speed(v, i) / (rho[i] / rho_w) ** (4.0 / 3.0)
        add_to(v, i, half_dt, point(acc, i))
        store(v, i, quotient(point(v, i), 1.0 + k))


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def kick(n, kind, v, acc, half_dt):
    """Half kick ``v += half_dt * acc`` (no friction), in place (fluid only; buffers move
    with their boundary's state)."""
    for i in prange(n):
        if kind[i] != 0:
            continue
        add_to(v, i, half_dt, point(acc, i))


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def drift(n, x, v, dt, rho, drho):
    """Drift x += dt v (the particles' own motion: advection of everything they carry), and
    predict rho += dt D rho/Dt as the starting guess of the next density solve."""
    for i in prange(n):
        add_to(x, i, dt, point(v, i))
        r = rho[i] + dt * drho[i]
        if r > 0.5 * rho[i]:
            rho[i] = r
        else:
            rho[i] *= 0.5


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def kick_scalar(n, c, dcdt, half_dt):
    """Half kick of a carried scalar (a concentration), c += half_dt * dc/dt."""
    for i in prange(n):
        c[i] += half_dt * dcdt[i]


#: bits of +inf, and the mask of all bits but the sign (``stable_dt``)
_INF_BITS = np.float64(np.inf).view(np.int64).item()
_MAGNITUDE = 0x7FFFFFFFFFFFFFFF


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def stable_dt(n, kind, h, rho, v, g, rho_w, cfl, du_max, dt_i):
    """Paper eq. 34: min_i [C_CFL h_i / (sqrt(g d_i) + |v_i|), 0.125 h_i^2 / Du] over the
    fluid and buffer particles (1e300 when there are none); NaN when any limit is NaN.

    Two passes, each of which vectorises: the limits into the scratch ``dt_i``, then their
    least, taken on their bit patterns (non-negative doubles order as the integers their
    bits spell, and an integer min is exact in any order; a float min reduction vectorises
    only under fast-math, which would lose the NaN). 5b at dx = 0.25 m: 7-12 us a step
    against 40 us for one scalar pass. The same at any thread count."""
    if n == 0:
        return 1e300
    for i in prange(n):
        hi = h[i]
        d = cfl * hi / (math.sqrt(g * rho[i] / rho_w) + speed(v, i))
        if du_max > 0.0:
            d = min(d, 0.125 * hi * hi / du_max)
        dt_i[i] = d if kind[i] >= 0 else 1e300
    bits = dt_i[:n].view(np.int64)
    least = _INF_BITS
    top = 0
    for i in range(n):
        b = bits[i] & _MAGNITUDE             # a NaN's sign cleared: above +inf's bits
        least = min(least, b)
        top = max(top, b)
    if top > _INF_BITS:
        return math.nan
    bits[0] = least
    return dt_i[0]

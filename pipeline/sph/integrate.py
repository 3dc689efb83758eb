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
from numba import njit, prange

from .geometry import add_to, point, quotient, speed, store


@njit(cache=True, nogil=True, parallel=True)
def kick_with_friction(n, kind, v, acc, half_dt, g, nman, rho, rho_w):
    """Half kick ``v += half_dt * acc`` with implicit Manning friction, in place (fluid only)."""
    for i in prange(n):
        if kind[i] != 0:
            continue
        nn = nman[i]
        k = half_dt * g * nn * nn * speed(v, i) / (rho[i] / rho_w) ** (4.0 / 3.0)
        add_to(v, i, half_dt, point(acc, i))
        store(v, i, quotient(point(v, i), 1.0 + k))


@njit(cache=True, nogil=True, parallel=True)
def kick(n, kind, v, acc, half_dt):
    """Half kick ``v += half_dt * acc`` (no friction), in place (fluid only; buffers move
    with their boundary's state)."""
    for i in prange(n):
        if kind[i] != 0:
            continue
        add_to(v, i, half_dt, point(acc, i))


@njit(cache=True, nogil=True, parallel=True)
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


@njit(cache=True, nogil=True, parallel=True)
def kick_scalar(n, c, dcdt, half_dt):
    """Half kick of a carried scalar (a concentration), c += half_dt * dc/dt."""
    for i in prange(n):
        c[i] += half_dt * dcdt[i]


@njit(cache=True, nogil=True, parallel=True)
def stable_dt(n, kind, h, rho, v, g, rho_w, cfl, du_max):
    """Paper eq. 34: min_i [C_CFL h_i / (sqrt(g d_i) + |v_i|), 0.125 h_i^2 / Du] over the
    fluid and buffer particles (a min over threads: the same at any thread count)."""
    dt = 1e300
    for i in prange(n):
        if kind[i] >= 0:
            hi = h[i]
            d = cfl * hi / ((g * rho[i] / rho_w) ** 0.5 + speed(v, i))
            if du_max > 0.0:
                d = min(d, 0.125 * hi * hi / du_max)
            dt = min(dt, d)
    return dt

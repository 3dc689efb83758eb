"""Cheap per-step health checks (numba): the first particle with a bad state, or -1."""
import math

from numba import njit

from ..sph.geometry import finite, speed


@njit(cache=True, nogil=True)
def first_bad_particle(n, kind, x, v, rho):
    """Index of the first fluid particle with a non-finite position, velocity or density,
    or a non-positive density; -1 when all are healthy. Returns (index, code)."""
    for i in range(n):
        if kind[i] < 0:
            continue
        if not (finite(x, i) and finite(v, i)):
            return i, 1
        if not math.isfinite(rho[i]):
            return i, 2
        if rho[i] <= 0.0:
            return i, 3
    return -1, 0


@njit(cache=True, nogil=True)
def first_bad_concentration(n, kind, c):
    """Index of the first non-finite concentration, or -1."""
    for i in range(n):
        if kind[i] >= 0 and not math.isfinite(c[i]):
            return i
    return -1


@njit(cache=True, nogil=True)
def first_too_fast(n, kind, v, rho, g, rho_w, scale, factor):
    """The first fluid particle faster than ``factor`` times the fastest wave of the scene:
    ``scale`` (of the initial state, ``speed_scale``) or |v| + 2 sqrt(g d) of any buffer
    particle of an open section now, whichever is larger. Returns (index, |v|, the wave
    speed), index -1 when none is."""
    s = scale
    for i in range(n):
        if kind[i] > 0:
            c = speed(v, i) + 2.0 * math.sqrt(g * max(rho[i], 0.0) / rho_w)
            if c > s:
                s = c
    limit = factor * s
    for i in range(n):
        if kind[i] == 0:
            u = speed(v, i)
            if u > limit:
                return i, u, s
    return -1, 0.0, s


CAUSES = {1: "non-finite position or velocity", 2: "non-finite density (depth)",
          3: "non-positive depth"}


"""Cheap per-step health checks (numba): ``healthy`` answers in one vectorised pass whether
anything is wrong; only then do the others find the first particle with a bad state (or -1)."""
import math

from numba import njit

from ..sph.geometry import finite, speed


@njit(cache=True, nogil=True, error_model="numpy")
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


@njit(cache=True, nogil=True, error_model="numpy")
def first_bad_concentration(n, kind, c):
    """Index of the first non-finite concentration, or -1."""
    for i in range(n):
        if kind[i] >= 0 and not math.isfinite(c[i]):
            return i
    return -1


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _fastest_wave(n, kind, v, rho, g, rho_w, scale):
    """The larger of ``scale`` and |v| + 2 sqrt(g d) of every buffer particle (kind > 0)."""
    s = scale
    for i in range(n):
        if kind[i] > 0:
            c = speed(v, i) + 2.0 * math.sqrt(g * max(rho[i], 0.0) / rho_w)
            if c > s:
                s = c
    return s


@njit(cache=True, nogil=True, error_model="numpy")
def first_too_fast(n, kind, v, rho, g, rho_w, scale, factor):
    """The first fluid particle faster than ``factor`` times the fastest wave of the scene:
    ``scale`` (of the initial state, ``speed_scale``) or |v| + 2 sqrt(g d) of any buffer
    particle of an open section now, whichever is larger. Returns (index, |v|, the wave
    speed), index -1 when none is."""
    s = _fastest_wave(n, kind, v, rho, g, rho_w, scale)
    limit = factor * s
    for i in range(n):
        if kind[i] == 0:
            u = speed(v, i)
            if u > limit:
                return i, u, s
    return -1, 0.0, s


@njit(cache=True, nogil=True, error_model="numpy")
def healthy(n, kind, x, v, rho, g, rho_w, scale, factor):
    """Whether no particle fails ``first_bad_particle`` or ``first_too_fast``: one pass
    without an early exit or a branch (the tests combined with ``&`` and ``|``), which
    vectorises; 5b at dx = 0.25 m, 8,000 particles: 5 us against 18 us for the two
    searches. ``first_too_fast``'s wave speeds of buffer particles are a branch taken only
    where open sections are."""
    s = _fastest_wave(n, kind, v, rho, g, rho_w, scale)
    limit = factor * s
    bad = False
    for i in range(n):
        k = kind[i]
        r = rho[i]
        ok = finite(x, i) & finite(v, i) & (r > 0.0) & (r < math.inf)
        ok &= (k != 0) | (speed(v, i) <= limit)
        bad |= (k >= 0) & ~ok
    return not bad


CAUSES = {1: "non-finite position or velocity", 2: "non-finite density (depth)",
          3: "non-positive depth"}


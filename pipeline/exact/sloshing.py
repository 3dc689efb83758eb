"""Two exact 1D shallow-water solutions for the extremes matrix: sloshing in a parabolic
basin with both shorelines moving (Thacker's planar surface), and a uniform flow driven into
a dead-end wall (the reflected bore).

Thacker (1981); Delestre et al. (2013), SWASHES section 4.2.2 ("planar surface in a
parabola"). Bed ``b(x) = h0 ((x - xc)^2 / a^2 - 1)``; with ``omega = sqrt(2 g h0) / a`` the
velocity is uniform over the wet region and the surface stays a plane:

    u(t)      = A sin(omega t)
    eta(x, t) = -(A omega / g) cos(omega t) (x - xc) + A^2 sin^2(omega t) / (2 g)

(substituted into h_t + (h u)_x = 0 and u_t + u u_x + g eta_x = 0 both hold exactly), wet
where ``eta > b``. At t = 0 the water is at rest with a tilted surface.

The reflected bore: water of depth ``h0`` moving at ``u0 > 0`` meets a wall; a bore of
speed ``s < 0`` leaves it with the water behind at rest, depth ``h1``:
``s (h1 - h0) = -h0 u0`` (mass) and ``s (0 - h0 u0) = g h1^2 / 2 - h0 u0^2 - g h0^2 / 2``
(momentum), solved for ``h1`` by bisection.
"""
from __future__ import annotations

import math

import numpy as np

G = 9.81


def thacker_omega(h0, a, g=G) -> float:
    return math.sqrt(2.0 * g * h0) / a


def thacker_bed(x, h0, a, xc):
    x = np.asarray(x, float)
    return h0 * ((x - xc) ** 2 / a ** 2 - 1.0)


def thacker_planar(x, t, h0, a, amplitude, xc=0.0, g=G):
    """``(h, u)`` of the planar-surface sloshing at ``x`` and time ``t`` (u = 0 where dry)."""
    x = np.asarray(x, float)
    w = thacker_omega(h0, a, g)
    eta = (-(amplitude * w / g) * math.cos(w * t) * (x - xc)
           + amplitude ** 2 * math.sin(w * t) ** 2 / (2.0 * g))
    h = np.maximum(eta - thacker_bed(x, h0, a, xc), 0.0)
    u = np.where(h > 0.0, amplitude * math.sin(w * t), 0.0)
    return h, u


def thacker_shorelines(t, h0, a, amplitude, xc=0.0, g=G) -> tuple[float, float]:
    """The two shorelines (left, right) at time ``t``: the roots of eta = b."""
    w = thacker_omega(h0, a, g)
    p = (amplitude * w / g) * math.cos(w * t)          # eta = -p X + q, X = x - xc
    q = amplitude ** 2 * math.sin(w * t) ** 2 / (2.0 * g)
    # h0 X^2 / a^2 + p X - (h0 + q) = 0
    aa, bb, cc = h0 / a ** 2, p, -(h0 + q)
    disc = math.sqrt(bb * bb - 4.0 * aa * cc)
    return xc + (-bb - disc) / (2.0 * aa), xc + (-bb + disc) / (2.0 * aa)


def wall_bore(h0, u0, g=G) -> tuple[float, float]:
    """``(h1, s)``: depth behind and speed (negative: upstream) of the bore reflected when
    water of depth ``h0`` moving at ``u0 > 0`` meets a wall."""
    if not (h0 > 0.0 and u0 > 0.0):
        raise ValueError(f"wall_bore needs h0 > 0 and u0 > 0, got {h0!r}, {u0!r}")

    def resid(h1):
        s = -h0 * u0 / (h1 - h0)
        return s * (-h0 * u0) - (0.5 * g * h1 * h1 - h0 * u0 * u0 - 0.5 * g * h0 * h0)

    lo, hi = h0 * (1.0 + 1e-12), h0 + 10.0 * (u0 * u0 / g + u0 * math.sqrt(h0 / g)) + h0
    while resid(hi) > 0.0:          # resid > 0 just above h0 (s -> -inf), < 0 far above
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if resid(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    h1 = 0.5 * (lo + hi)
    return h1, -h0 * u0 / (h1 - h0)


def thacker_paraboloid_bed(x, y, h0, a, xc=0.0, yc=0.0):
    """The paraboloid of revolution ``b(x, y) = h0 (((x - xc)^2 + (y - yc)^2) / a^2 - 1)``."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return h0 * (((x - xc) ** 2 + (y - yc) ** 2) / a ** 2 - 1.0)


def thacker_planar_2d(x, y, t, h0, a, amplitude, xc=0.0, yc=0.0, g=G):
    """``(h, u, v)`` of Thacker's planar sloshing in a paraboloid of revolution, oscillating
    along x (u = v = 0 where dry).

    Thacker (1981), J. Fluid Mech. 107, 499-508, the planar solutions in a paraboloid; the
    rotating variant is SWASHES section 4.2.2 (Delestre et al. 2013). Over the bed
    :func:`thacker_paraboloid_bed` take a uniform velocity ``(U(t), 0)`` and a plane surface
    ``eta = -p(t) X + q(t)`` (``X = x - xc``, ``Y = y - yc``), so
    ``h = eta - b = -p X + q + h0 - h0 (X^2 + Y^2) / a^2``. The y momentum equation holds
    (``eta_y = 0``, ``v = 0``); the x one is ``U' = g p``; continuity
    ``h_t + U h_x = 0`` (``div u = 0``) is linear in X and has no Y term, so it holds for
    every (X, Y) when ``p' = -2 h0 U / a^2`` and ``q' = U p``. Hence ``U'' = -omega^2 U``
    with the same ``omega = sqrt(2 g h0) / a`` as on a line, and

        U(t)      = A sin(omega t),  V = 0
        eta(x, t) = -(A omega / g) cos(omega t) (x - xc) + A^2 sin^2(omega t) / (2 g)

    the surface of :func:`thacker_planar`, now over the paraboloid. At t = 0 the water is
    at rest with a surface tilted in x; the shoreline (``h = 0``) is the circle of
    :func:`thacker_shoreline_2d`, moving along x."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = thacker_omega(h0, a, g)
    eta = (-(amplitude * w / g) * math.cos(w * t) * (x - xc)
           + amplitude ** 2 * math.sin(w * t) ** 2 / (2.0 * g))
    h = np.maximum(eta - thacker_paraboloid_bed(x, y, h0, a, xc, yc), 0.0)
    u = np.where(h > 0.0, amplitude * math.sin(w * t), 0.0)
    return h, u, np.zeros_like(h)


def thacker_shoreline_2d(t, h0, a, amplitude, xc=0.0, yc=0.0, g=G) -> tuple[float, float, float]:
    """``(x_centre, y_centre, radius)`` of the shoreline circle of :func:`thacker_planar_2d`
    at time ``t``: ``h0 (X^2 + Y^2) / a^2 + p X - (h0 + q) = 0`` is the circle centred at
    ``X = -p a^2 / (2 h0)``, ``Y = 0`` of radius
    ``sqrt(a^2 (h0 + q) / h0 + (p a^2 / (2 h0))^2)``."""
    w = thacker_omega(h0, a, g)
    p = (amplitude * w / g) * math.cos(w * t)
    q = amplitude ** 2 * math.sin(w * t) ** 2 / (2.0 * g)
    shift = -p * a * a / (2.0 * h0)
    return xc + shift, yc, math.sqrt(a * a * (h0 + q) / h0 + shift * shift)

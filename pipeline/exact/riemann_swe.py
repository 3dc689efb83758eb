"""The exact solution of the 1D shallow-water Riemann problem on a flat, frictionless bed,
any left and right states (h_L, u_L), (h_R, u_R), dry ones included (Toro 2001, "Shock-
Capturing Methods for Free-Surface Shallow Flows", chapters 5 and 10): two waves, each a
shock or a rarefaction, around a star state (h*, u*) and a contact carrying a passive
tracer at u*; where 2 (c_L + c_R) <= u_R - u_L the waves part and leave a dry bed between
them. Ritter and Stoker (``dambreak``) are its cases with both states at rest.

With c = sqrt(g h), the star depth solves f_L(h) + f_R(h) + u_R - u_L = 0,

    f_K(h) = 2 (sqrt(g h) - c_K)                                   h <= h_K (rarefaction)
    f_K(h) = (h - h_K) sqrt(g (h + h_K) / (2 h h_K))               h >  h_K (shock)

(increasing in h, so one root, by ``brentq``), and u* = (u_L + u_R) / 2 + (f_R - f_L) / 2.
Shock speeds S_L = u_L - c_L q_L, S_R = u_R + c_R q_R with q_K = sqrt((h* + h_K) h* /
(2 h_K^2)); a left fan spans [u_L - c_L, u* - c*] with u = (u_L + 2 c_L + 2 xi) / 3,
c = (u_L + 2 c_L - xi) / 3, a right one [u* + c*, u_R + c_R] with u = (u_R - 2 c_R + 2 xi)
/ 3, c = (-u_R + 2 c_R + xi) / 3 (xi = (x - x0) / t). A dry side K: the other side's fan
runs to its front u_L + 2 c_L (right dry) or u_R - 2 c_R (left dry).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = ["RiemannSolution", "riemann_star", "riemann_profiles", "riemann_tracer"]

G = 9.81


@dataclass(frozen=True)
class RiemannSolution:
    """The wave pattern: the states, the star state (None where the middle is dry), each
    wave's kind ('shock', 'rarefaction', 'dry front' or None) and its speeds (lo, hi)."""
    h_left: float
    u_left: float
    h_right: float
    u_right: float
    g: float
    h_star: float | None
    u_star: float | None
    left: str | None
    right: str | None
    left_speeds: tuple
    right_speeds: tuple

    @property
    def slowest(self) -> float:
        return self.left_speeds[0]

    @property
    def fastest(self) -> float:
        return self.right_speeds[1]


def _f(h, hk, ck, g):
    if h <= hk:
        return 2.0 * (math.sqrt(g * h) - ck)
    return (h - hk) * math.sqrt(0.5 * g * (h + hk) / (h * hk))


def riemann_star(h_left, u_left, h_right, u_right, g=G) -> RiemannSolution:
    """The wave pattern of the Riemann problem (module docstring)."""
    hl, ul, hr, ur, g = (float(v) for v in (h_left, u_left, h_right, u_right, g))
    if not (hl >= 0.0 and hr >= 0.0 and (hl > 0.0 or hr > 0.0) and g > 0.0):
        raise ValueError(f"need depths >= 0, not both 0, and g > 0: got h_left = {hl!r}, "
                         f"h_right = {hr!r}, g = {g!r}")
    cl, cr = math.sqrt(g * hl), math.sqrt(g * hr)
    if hl == 0.0:                                   # left dry: the right fan to its front
        return RiemannSolution(hl, ul, hr, ur, g, None, None, "dry front", "rarefaction",
                               (ur - 2.0 * cr, ur - 2.0 * cr), (ur - 2.0 * cr, ur + cr))
    if hr == 0.0:
        return RiemannSolution(hl, ul, hr, ur, g, None, None, "rarefaction", "dry front",
                               (ul - cl, ul + 2.0 * cl), (ul + 2.0 * cl, ul + 2.0 * cl))
    if 2.0 * (cl + cr) <= ur - ul:                  # the waves part: a dry middle
        return RiemannSolution(hl, ul, hr, ur, g, None, None, "rarefaction", "rarefaction",
                               (ul - cl, ul + 2.0 * cl), (ur - 2.0 * cr, ur + cr))

    def total(h):
        return _f(h, hl, cl, g) + _f(h, hr, cr, g) + ur - ul

    lo = 0.0
    hi = max(hl, hr)
    while total(hi) < 0.0:
        hi *= 2.0
    hs = brentq(total, lo, hi, xtol=1e-15 * max(hl, hr), rtol=4.0 * np.finfo(float).eps,
                maxiter=500) if total(lo) < 0.0 else 0.0
    us = 0.5 * (ul + ur) + 0.5 * (_f(hs, hr, cr, g) - _f(hs, hl, cl, g))
    cs = math.sqrt(g * hs)
    if hs > hl:
        s = ul - cl * math.sqrt(0.5 * (hs + hl) * hs / (hl * hl))
        left, lsp = "shock", (s, s)
    else:
        left, lsp = "rarefaction", (ul - cl, us - cs)
    if hs > hr:
        s = ur + cr * math.sqrt(0.5 * (hs + hr) * hs / (hr * hr))
        right, rsp = "shock", (s, s)
    else:
        right, rsp = "rarefaction", (us + cs, ur + cr)
    return RiemannSolution(hl, ul, hr, ur, g, hs, us, left, right, lsp, rsp)


def riemann_profiles(x, t, sol: RiemannSolution, x0=0.0):
    """``(h, u)`` at ``x`` and time ``t`` (u = 0 where dry; t = 0: the initial states, x0
    on the left)."""
    x = np.asarray(x, float)
    s = sol
    if t <= 0.0:
        left = x <= x0
        return (np.where(left, s.h_left, s.h_right).astype(float),
                np.where(left, s.u_left, s.u_right).astype(float))
    xi = (x - float(x0)) / float(t)
    g = s.g
    cl, cr = math.sqrt(g * s.h_left), math.sqrt(g * s.h_right)
    h = np.zeros(x.shape)
    u = np.zeros(x.shape)
    # the middle: the star state, or dry
    if s.h_star is not None:
        h[:] = s.h_star
        u[:] = s.u_star
    # left wave
    if s.left in ("shock", "rarefaction"):
        a, b = s.left_speeds
        k = xi <= a
        h[k], u[k] = s.h_left, s.u_left
        if s.left == "rarefaction":
            k = (xi > a) & (xi < b)
            c = (s.u_left + 2.0 * cl - xi[k]) / 3.0
            h[k], u[k] = c * c / g, (s.u_left + 2.0 * cl + 2.0 * xi[k]) / 3.0
    if s.right in ("shock", "rarefaction"):
        a, b = s.right_speeds
        k = xi >= b
        h[k], u[k] = s.h_right, s.u_right
        if s.right == "rarefaction":
            k = (xi > a) & (xi < b)
            c = (-s.u_right + 2.0 * cr + xi[k]) / 3.0
            h[k], u[k] = c * c / g, (s.u_right - 2.0 * cr + 2.0 * xi[k]) / 3.0
    if s.h_star is None:                    # dry between the waves (or beyond a dry front)
        a = -np.inf if s.left == "dry front" else s.left_speeds[1]
        b = np.inf if s.right == "dry front" else s.right_speeds[0]
        k = (xi >= a) & (xi <= b)
        h[k], u[k] = 0.0, 0.0
    return h, u


def riemann_tracer(x, t, sol: RiemannSolution, c_left, c_right, x0=0.0):
    """A passive tracer, ``c_left`` / ``c_right`` either side of the contact x0 + u* t
    (NaN where dry; with a dry middle each side keeps its own)."""
    x = np.asarray(x, float)
    h, _ = riemann_profiles(x, t, sol, x0)
    if sol.h_star is not None:
        xc = float(x0) + sol.u_star * max(float(t), 0.0)
    else:
        xc = float(x0) + 0.5 * (sol.left_speeds[1] + sol.right_speeds[0]) * max(float(t), 0.0)
    c = np.where(x <= xc, float(c_left), float(c_right)).astype(float)
    return np.where(h > 0.0, c, np.nan)

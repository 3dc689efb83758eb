r"""Steady transcritical flow with a hydraulic jump over a bump (paper case 4).

Goutal and Maurel (1997) test "transcritical flow with shock": a 25 m
frictionless channel with the bed

    b(x) = 0.2 - 0.05 (x - 10)^2   for 8 < x < 12,   else 0,

unit discharge ``q = 0.18 m^2/s`` and downstream depth ``h_out = 0.33 m``.
The steady shallow-water equations reduce to ``h u = q`` and, on each smooth
branch, constant Bernoulli head

    q^2 / (2 g h^2) + h + b(x) = const.

Construction (SWASHES, Delestre et al. 2013, section 3.1.3):

* The flow is critical at the crest ``x_c = 10`` (``b_max = 0.2``):
  ``h_c = (q^2 / g)^(1/3)``, head ``E_up = q^2/(2 g h_c^2) + h_c + b_max
  = 3/2 h_c + b_max``.
* ``x < x_c``: the subcritical root of ``q^2/(2 g h^2) + h + b = E_up``;
  ``x_c < x < x_s``: the supercritical root of the same equation.
* ``x >= x_s``: the subcritical root of
  ``q^2/(2 g h^2) + h + b = E_down = q^2/(2 g h_out^2) + h_out`` (``b = 0``
  at the outlet).
* The jump ``x_s`` is where the two depths are conjugate: the momentum
  function ``M(h) = q^2/(g h) + h^2/2`` is equal on both sides,
  equivalently ``h2/h1 = (sqrt(1 + 8 Fr1^2) - 1)/2``.

Each cubic is solved per point by bisection inside the bracket that holds
the wanted root: with ``a = E - b(x)`` and ``h_c`` the critical depth, the
subcritical root lies in ``(h_c, a)`` and the supercritical one in
``(q / (2 sqrt(2 g a)), h_c)``; the function
``F(h) = q^2/(2 g h^2) + h - a`` changes sign on each. Bisection (vectorised,
run to the last bit) is used rather than Newton because ``F'(h_c) = 0``: the
two roots merge at the crest. The jump position is found with ``brentq``.

The other two steady regimes over a bump (SWASHES 3.1.1 and 3.1.2) come out of the same
construction, chosen by the downstream control (``regime`` of the profile):

* ``"subcritical"``: the outlet's head drowns the crest (``E_down - b_max >= 3/2 h_c``):
  the subcritical root of ``q^2/(2 g h^2) + h + b = E_down`` everywhere, no critical
  point, no jump;
* ``"transcritical"``: no downstream depth (``h_out`` None: a supercritical outflow), or
  one at or below ``h_c``, or one too low for a jump inside the channel: subcritical
  upstream of the crest and supercritical down to the outlet on ``E_up``, no jump
  (``x_s`` = inf);
* ``"jump"``: otherwise, as above.

With the defaults the jump is at ``x_s = 11.6655 m``, ``h(0) = 0.41373 m``
(``u(0) = 0.4351 m/s``), ``h_c = 0.14889 m``.

References
----------
N. Goutal and F. Maurel (1997), "Proceedings of the 2nd Workshop on Dam-Break
Wave Simulation", EDF-DER Report HE-43/97/016/B.
O. Delestre, C. Lucas, P.-A. Ksinant, F. Darboux, C. Laguerre, T. N. T. Vo,
F. James and S. Cordier (2013), "SWASHES: a compilation of shallow water
analytic solutions for hydraulic and environmental studies", Int. J. Numer.
Meth. Fluids 72(3), 269-300, section 3.1.3 ("transcritical flow with
shock").
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

__all__ = [
    "CHANNEL_LENGTH",
    "bump_bed",
    "critical_depth",
    "goutal_maurel",
    "goutal_maurel_jump",
    "bump_regime",
    "travel_time",
    "pulsed_tracer",
]

#: Channel length of the Goutal-Maurel test [m].
CHANNEL_LENGTH = 25.0

_G = 9.81


def bump_bed(x) -> np.ndarray:
    """Goutal-Maurel bed ``b = 0.2 - 0.05 (x - 10)^2`` for ``8 < x < 12``, else 0."""
    x = np.asarray(x, dtype=float)
    return np.where((x > 8.0) & (x < 12.0), 0.2 - 0.05 * (x - 10.0) ** 2, 0.0).astype(float)


def critical_depth(q, g=_G) -> float:
    """Critical depth ``h_c = (q^2 / g)^(1/3)`` for unit discharge ``q``."""
    return (float(q) ** 2 / float(g)) ** (1.0 / 3.0)


def _momentum(h, q, g):
    """Momentum function ``M(h) = q^2/(g h) + h^2/2`` (per unit width, / rho g)."""
    return q * q / (g * h) + 0.5 * h * h


def _head(h, q, g):
    """Specific energy ``q^2/(2 g h^2) + h``."""
    return q * q / (2.0 * g * h * h) + h


def _roots(a, q, g, branch: str) -> np.ndarray:
    """Root of ``q^2/(2 g h^2) + h = a`` on ``branch`` ('sub' or 'super'), elementwise.

    Where ``a <= 3/2 h_c`` (no real positive root apart from roundoff at the
    crest) the critical depth ``h_c`` is returned; callers make sure this only
    happens at the crest.
    """
    a = np.asarray(a, dtype=float)
    hc = critical_depth(q, g)
    a_eff = np.maximum(a, 1.5 * hc)
    if branch == "sub":
        lo = np.full(a.shape, hc)
        hi = a_eff.copy()  # F(a) = q^2/(2 g a^2) > 0
    elif branch == "super":
        lo = 0.5 * q / np.sqrt(2.0 * g * a_eff)  # F(lo) >= 3 a > 0
        hi = np.full(a.shape, hc)
    else:  # pragma: no cover - internal
        raise ValueError(branch)
    f_hc = 1.5 * hc - a_eff  # F(h_c) <= 0
    # Bisection: F(lo) and F(hi) have opposite signs (F(h_c) <= 0 is at the
    # h_c end of either bracket).
    sign_at_hc_end_is_lo = branch == "sub"
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if np.all((mid == lo) | (mid == hi)):
            break
        fm = _head(mid, q, g) - a_eff
        if sign_at_hc_end_is_lo:  # F(lo) <= 0 < F(hi)
            go_right = fm <= 0.0
        else:  # F(lo) > 0 >= F(hi)
            go_right = fm > 0.0
        lo = np.where(go_right, mid, lo)
        hi = np.where(go_right, hi, mid)
    h = 0.5 * (lo + hi)
    return np.where(f_hc >= 0.0, hc, h)


@dataclass(frozen=True)
class _Profile:
    q: float
    h_out: float
    g: float
    bed: Callable
    x_crest: float
    b_max: float
    h_c: float
    e_up: float
    e_down: float
    x_s: float
    breaks: tuple
    regime: str = "jump"


def _find_crest(bed: Callable, length: float = CHANNEL_LENGTH) -> tuple[float, float]:
    xs = np.linspace(0.0, length, 25001)
    bs = np.asarray(bed(xs), dtype=float)
    i = int(np.argmax(bs))
    lo, hi = xs[max(i - 1, 0)], xs[min(i + 1, xs.size - 1)]
    if hi > lo:
        res = minimize_scalar(lambda z: -float(bed(z)), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-12})
        if -res.fun >= bs[i]:
            return float(res.x), float(-res.fun)
    return float(xs[i]), float(bs[i])


def _build(q, h_out, g, bed, length=CHANNEL_LENGTH) -> _Profile:
    q, g = float(q), float(g)
    h_out = None if h_out is None else float(h_out)
    if not (q > 0.0 and (h_out is None or h_out > 0.0) and g > 0.0):
        raise ValueError(f"q, h_out and g must be positive, got {q!r}, {h_out!r}, {g!r}")
    default = bed is None
    bed_fn = bump_bed if default else bed
    if default:
        x_c, b_max = 10.0, 0.2
        breaks = (8.0, 10.0, 12.0)
    else:
        x_c, b_max = _find_crest(bed_fn, length)
        breaks = (x_c,)
    b_out = float(bed_fn(length))
    h_c = critical_depth(q, g)
    e_up = _head(h_c, q, g) + b_max

    def made(regime, e_down=math.nan, x_s=math.inf, brk=breaks):
        return _Profile(q, h_out, g, bed_fn, x_c, b_max, h_c, e_up, e_down, x_s, brk, regime)

    if h_out is None or h_out <= h_c:      # nothing imposed downstream: the crest controls
        return made("transcritical")
    e_down = _head(h_out, q, g) + b_out

    def sub_down(x):
        return _roots(e_down - bed_fn(x), q, g, "sub")

    def sup_up(x):
        return _roots(e_up - bed_fn(x), q, g, "super")

    def f(x):
        return float(_momentum(sup_up(x), q, g) - _momentum(sub_down(x), q, g))

    # The downstream subcritical branch exists where E_down - b(x) >= 3/2 h_c.
    if e_down - b_max >= 1.5 * h_c:        # the outlet's head drowns the crest
        return made("subcritical", e_down)
    x_a = brentq(lambda x: float(e_down - bed_fn(x)) - 1.5 * h_c, x_c, length,
                 xtol=1e-14, rtol=4 * np.finfo(float).eps)
    if f(length) >= 0.0:                   # too low for a jump inside: it leaves supercritical
        return made("transcritical", e_down)
    x_s = brentq(f, x_a, length, xtol=1e-14, rtol=4 * np.finfo(float).eps)
    return made("jump", e_down, x_s, tuple(sorted(set(breaks + (x_s,)))))


@lru_cache(maxsize=32)
def _build_default(q, h_out, g, length=CHANNEL_LENGTH) -> _Profile:
    return _build(q, h_out, g, None, length)


def _profile(q, h_out, g, bed, length=CHANNEL_LENGTH) -> _Profile:
    if bed is None:
        return _build_default(float(q), None if h_out is None else float(h_out), float(g),
                              float(length))
    return _build(q, h_out, g, bed, length)


def _depth(x, p: _Profile) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    b = np.asarray(p.bed(x), dtype=float)
    if p.regime == "subcritical":
        return _roots(p.e_down - b, p.q, p.g, "sub").astype(float)
    h_sub_up = _roots(p.e_up - b, p.q, p.g, "sub")
    h_sup = _roots(p.e_up - b, p.q, p.g, "super")
    h_sub_down = _roots(p.e_down - b, p.q, p.g, "sub")
    h = np.where(x < p.x_crest, h_sub_up, np.where(x < p.x_s, h_sup, h_sub_down)) \
        if p.regime == "jump" else np.where(x < p.x_crest, h_sub_up, h_sup)
    h = np.where(x == p.x_crest, p.h_c, h)
    return h.astype(float)


def goutal_maurel(x, q=0.18, h_out=0.33, g=_G, bed=None, length=CHANNEL_LENGTH):
    r"""Steady transcritical flow with a jump over the Goutal-Maurel bump: ``(h, u)``.

    ``h u = q``; Bernoulli head ``q^2/(2 g h^2) + h + b`` equals
    ``E_up = 3/2 h_c + b_max`` (``h_c = (q^2/g)^(1/3)``) upstream of the jump
    -- subcritical root for ``x < x_c``, ``h = h_c`` at the crest ``x_c``,
    supercritical root for ``x_c < x < x_s`` -- and
    ``E_down = q^2/(2 g h_out^2) + h_out`` (subcritical root) for
    ``x >= x_s``, the jump ``x_s`` given by :func:`goutal_maurel_jump`.
    Points outside ``[0, 25]`` continue the flat-bed states (``h(0)``
    upstream, ``h_out`` downstream).

    Source: Goutal and Maurel (1997); Delestre et al. (2013), SWASHES
    section 3.1.3.

    Parameters
    ----------
    x : float or array_like
        Positions [m].
    q : float
        Unit discharge [m^2 s^-1].
    h_out : float
        Downstream (outlet) depth [m], subcritical.
    g : float
        Gravitational acceleration [m s^-2].
    bed : callable, optional
        Bed elevation ``b(x)`` (vectorised) replacing the default
        :func:`bump_bed`; it must have a single maximum (the crest, located
        numerically) on ``[0, length]``.
    length : float
        Channel length [m] (the outlet, where ``h_out`` holds); default 25.

    Returns
    -------
    h, u : numpy.ndarray
        Depth [m] and velocity [m s^-1], shaped like ``x``.
    """
    p = _profile(q, h_out, g, bed, length)
    h = _depth(x, p)
    return h, (p.q / h).astype(float)


def goutal_maurel_jump(q=0.18, h_out=0.33, g=_G, bed=None, length=CHANNEL_LENGTH) -> float:
    r"""Position ``x_s`` [m] of the hydraulic jump of :func:`goutal_maurel`.

    Root (``brentq``) of ``M(h_super(x)) - M(h_sub_down(x))``,
    ``M(h) = q^2/(g h) + h^2/2``, on the part of the channel downstream of the
    crest where the downstream subcritical branch exists. Equivalent to the
    conjugate-depth relation ``h2/h1 = (sqrt(1 + 8 Fr1^2) - 1)/2``. Defaults:
    ``x_s = 11.6655 m``; ``inf`` when the flow has no jump (the ``"subcritical"`` and
    ``"transcritical"`` regimes of the module docstring).
    """
    return float(_profile(q, h_out, g, bed, length).x_s)


def bump_regime(q=0.18, h_out=0.33, g=_G, bed=None, length=CHANNEL_LENGTH) -> str:
    """``"subcritical"``, ``"transcritical"`` or ``"jump"`` (module docstring)."""
    return _profile(q, h_out, g, bed, length).regime


# Gauss-Legendre nodes for the travel-time integral.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_MAX_PANEL = 0.05  # m


def _integrate_dt(p: _Profile, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``integral_lo^hi h/q dx`` per interval, intervals inside one smooth piece."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    n = np.maximum(1, np.ceil((hi - lo) / _MAX_PANEL).astype(int))
    # Expand each interval into n equal panels.
    idx = np.repeat(np.arange(lo.size), n)
    k = np.arange(idx.size) - np.repeat(np.cumsum(n) - n, n)
    width = (hi - lo)[idx] / n[idx]
    a = lo[idx] + k * width
    mid = a + 0.5 * width
    nodes = mid[:, None] + 0.5 * width[:, None] * _GL_X[None, :]
    h = _depth(nodes, p)
    # Nodes never sit on a break (open Gauss points), so each panel sees one branch.
    panel = (0.5 * width) * ((h / p.q) @ _GL_W)
    return np.bincount(idx, weights=panel, minlength=lo.size)


def travel_time(x, q=0.18, h_out=0.33, g=_G, bed=None, length=CHANNEL_LENGTH) -> np.ndarray:
    r"""Travel time ``tau(x) = integral_0^x dx' / u(x')`` [s] in the steady flow.

    ``1/u = h/q`` with ``h`` from :func:`goutal_maurel`. The integral is
    exact on the flat reaches and uses 8-point Gauss-Legendre on panels of at
    most 5 cm between the sorted query points, split at the bump ends, the
    crest and the jump (where ``h`` or its slope is discontinuous), so the
    quadrature error is at roundoff level. ``tau`` is continuous, increasing,
    and ``tau'(x) = 1/u(x)`` away from the jump. ``x < 0`` gives negative
    times (the upstream flat state continued).
    """
    p = _profile(q, h_out, g, bed, length)
    x = np.asarray(x, dtype=float)
    flat = x.ravel()
    order = np.argsort(flat, kind="stable")
    xs = flat[order]
    # Knots: 0, the breaks and the query points, sorted; integrate between
    # consecutive knots and accumulate.
    knots = np.unique(np.concatenate(([0.0], np.asarray(p.breaks, float), xs)))
    d = np.zeros(knots.size - 1)
    if knots.size > 1:
        d = _integrate_dt(p, knots[:-1], knots[1:])
    cum = np.concatenate(([0.0], np.cumsum(d)))
    i0 = int(np.searchsorted(knots, 0.0))
    cum = cum - cum[i0]
    tau_sorted = cum[np.searchsorted(knots, xs)]
    out = np.empty_like(flat)
    out[order] = tau_sorted
    return out.reshape(x.shape)


def pulsed_tracer(x, t, tau_fn, period=10.0, width=3.0, c_in=1.0) -> np.ndarray:
    r"""Pulsed inflow tracer carried by a steady flow, ``Du = 0``: ``C(x, t) = C_in(t - tau(x))``.

    ``C_in(s) = c_in`` for ``s`` in ``[k period, k period + width]``,
    ``k = 0, 1, 2, ...`` (``s >= 0``), else 0 -- paper case 4 with
    ``period = 10 s``, ``width = 3 s``. ``tau_fn`` maps positions to travel
    times from the inlet, e.g. ``lambda x: travel_time(x)``. Points the first
    pulse has not reached (``s < 0``) get 0.

    Source: method of characteristics for ``C_t + u(x) C_x = 0``, the
    steady-flow form of the non-diffusive transport equation.
    """
    x = np.asarray(x, dtype=float)
    t = float(t)
    period, width = float(period), float(width)
    if not (period > 0.0 and 0.0 <= width <= period):
        raise ValueError(f"need period > 0 and 0 <= width <= period, got {period!r}, {width!r}")
    s = t - np.asarray(tau_fn(x), dtype=float)
    phase = s - period * np.floor(s / period)
    on = (s >= 0.0) & (phase <= width)
    return np.where(on, float(c_in), 0.0).astype(float)

"""Analytic solutions of the 1D shallow-water dam break (flat, frictionless bed).

The 1D shallow-water equations

    h_t + (h u)_x = 0,
    (h u)_t + (h u^2 + g h^2 / 2)_x = 0,

with a Riemann initial condition at ``x0`` (water at rest on both sides) have
self-similar solutions depending only on ``xi = (x - x0) / t``:

* :func:`ritter` -- dry bed downstream (Ritter 1892): a single rarefaction fan
  ending at a wet/dry front moving at ``2 c0``.
* :func:`stoker` -- wet bed downstream (Stoker 1957): rarefaction fan, constant
  middle state and a shock (bore) moving into the still downstream water.
* :func:`stoker_tracer` -- a passive, non-diffusing tracer carried by the
  Stoker flow; its discontinuity is the contact wave moving at ``u_m``.

References
----------
A. Ritter (1892), "Die Fortpflanzung der Wasserwellen", Zeitschrift des Vereines
Deutscher Ingenieure 36(33), 947-954.
J. J. Stoker (1957), "Water Waves: The Mathematical Theory with Applications",
Interscience, New York (ch. 10.8).
O. Delestre et al. (2013), "SWASHES: a compilation of shallow water analytic
solutions for hydraulic and environmental studies", Int. J. Numer. Meth.
Fluids 72(3), 269-300, sections 4.1.1 (Stoker) and 4.1.2 (Ritter).

All functions accept a scalar or array ``x`` and a scalar time ``t >= 0`` and
return float ``numpy`` arrays of the same shape as ``x`` (0-d for a scalar).
At ``t == 0`` the initial (Riemann) state is returned; the point ``x == x0``
then belongs to the left (upstream) state.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "G",
    "ritter",
    "ritter_front",
    "ritter_wetted_region",
    "stoker",
    "stoker_state",
    "stoker_tracer",
    "stoker_contact",
]

#: Default gravitational acceleration [m s^-2].
G = 9.81


def _check_time(t) -> float:
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"t must be a finite time >= 0, got {t!r}")
    return t


def _check_g(g) -> float:
    g = float(g)
    if not math.isfinite(g) or g <= 0.0:
        raise ValueError(f"g must be positive, got {g!r}")
    return g


def _as_x(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


# ---------------------------------------------------------------------------
# Ritter: dry-bed dam break
# ---------------------------------------------------------------------------


def ritter(x, t, h0=1.0, x0=0.0, g=G):
    r"""Ritter (1892) dry-bed dam-break solution ``(h, u)``.

    Initial state: ``h = h0`` for ``x <= x0`` and ``h = 0`` (dry) for
    ``x > x0``, ``u = 0`` everywhere. The upstream reservoir is semi-infinite
    (or bounded by a wall far enough upstream that the rarefaction head,
    moving at ``-c0``, has not reached it). With ``c0 = sqrt(g h0)`` and
    ``xi = (x - x0) / t``, for ``t > 0``:

    =============================  ===============================  ==========================
    region                         h                                u
    =============================  ===============================  ==========================
    ``xi <= -c0``                  ``h0``                           ``0``
    ``-c0 < xi <= 2 c0``           ``(2 c0 - xi)^2 / (9 g)``         ``2/3 (xi + c0)``
    ``xi > 2 c0`` (dry)            ``0``                            ``0`` (by convention)
    =============================  ===============================  ==========================

    In the dry region the velocity is undefined; it is returned as ``0``
    (not NaN) so that ``h * u`` and downstream arithmetic stay finite. The
    Riemann invariant ``u + 2 sqrt(g h) = 2 c0`` holds throughout the fan.

    Source: Ritter (1892); Delestre et al. (2013), SWASHES section 4.1.2.

    Parameters
    ----------
    x : float or array_like
        Positions [m].
    t : float
        Time since the dam removal [s], ``t >= 0``. ``t == 0`` gives the
        initial state.
    h0 : float
        Upstream depth [m], ``> 0``.
    x0 : float
        Dam position [m].
    g : float
        Gravitational acceleration [m s^-2].

    Returns
    -------
    h, u : numpy.ndarray
        Depth [m] and velocity [m s^-1], float arrays shaped like ``x``.
    """
    x = _as_x(x)
    t = _check_time(t)
    g = _check_g(g)
    h0 = float(h0)
    if not h0 > 0.0:
        raise ValueError(f"h0 must be positive, got {h0!r}")
    x0 = float(x0)

    if t == 0.0:
        h = np.where(x <= x0, h0, 0.0).astype(float)
        return h, np.zeros_like(h)

    c0 = math.sqrt(g * h0)
    xi = (x - x0) / t
    fan = (xi > -c0) & (xi <= 2.0 * c0)
    dry = xi > 2.0 * c0
    h = np.where(fan, (2.0 * c0 - xi) ** 2 / (9.0 * g), h0)
    h = np.where(dry, 0.0, h)
    u = np.where(fan, 2.0 / 3.0 * (xi + c0), 0.0)
    return h.astype(float), u.astype(float)


def ritter_front(t, h0=1.0, x0=0.0, g=G) -> float:
    """Position of the Ritter wet/dry front, ``x0 + 2 sqrt(g h0) t``.

    Source: Ritter (1892); Delestre et al. (2013), SWASHES section 4.1.2.
    """
    t = _check_time(t)
    g = _check_g(g)
    return float(x0) + 2.0 * math.sqrt(g * float(h0)) * t


def ritter_wetted_region(t, h0=1.0, x0=0.0, g=G) -> tuple[float, float]:
    """Extent ``(x_lo, x_hi)`` of the moving water in the Ritter solution.

    ``x_lo = x0 - c0 t`` is the head of the rarefaction (upstream of it the
    water is still at rest at depth ``h0``) and ``x_hi = x0 + 2 c0 t`` is the
    wet/dry front (downstream of it the bed is dry), ``c0 = sqrt(g h0)``.
    Everything in ``x < x_hi`` is wet; ``[x_lo, x_hi]`` is the part of the
    wetted domain disturbed by the dam break. At ``t == 0`` both equal ``x0``.

    Source: Ritter (1892); Delestre et al. (2013), SWASHES section 4.1.2.
    """
    t = _check_time(t)
    g = _check_g(g)
    c0 = math.sqrt(g * float(h0))
    return float(x0) - c0 * t, float(x0) + 2.0 * c0 * t


# ---------------------------------------------------------------------------
# Stoker: wet-bed dam break
# ---------------------------------------------------------------------------


def _check_depths(h_left, h_right) -> tuple[float, float]:
    h_left = float(h_left)
    h_right = float(h_right)
    if not (math.isfinite(h_left) and math.isfinite(h_right)):
        raise ValueError("depths must be finite")
    if not (h_left > h_right >= 0.0):
        raise ValueError(
            f"need h_left > h_right >= 0 (h_right > 0 for a wet bed), "
            f"got h_left={h_left!r}, h_right={h_right!r}"
        )
    return h_left, h_right


def _shock_speed(h_m: float, h_right: float, g: float) -> float:
    """Speed of a shock from a state of depth h_m into still water h_right."""
    return math.sqrt(0.5 * g * h_m * (h_m + h_right) / h_right)


def stoker_state(h_left, h_right, g=G) -> dict:
    r"""Middle state and wave speeds of the Stoker wet-bed dam break.

    The middle state ``(h_m, u_m)`` is connected to the left state
    ``(h_L, 0)`` by a rarefaction (Riemann invariant, ``c = sqrt(g h)``)

        u_m + 2 c_m = 2 c_L,

    and to the right state ``(h_R, 0)`` by a shock of speed ``s`` satisfying
    the Rankine-Hugoniot conditions

        s (h_m - h_R) = h_m u_m,
        s h_m u_m = h_m u_m^2 + g/2 (h_m^2 - h_R^2),

    which give ``s = sqrt(g h_m (h_m + h_R) / (2 h_R))`` and
    ``u_m = s (1 - h_R / h_m)``. Eliminating ``u_m`` leaves one equation for
    ``h_m``:

        f(h_m) = 2 (c_L - sqrt(g h_m)) - s(h_m) (1 - h_R / h_m) = 0.

    ``f`` is strictly decreasing on ``[h_R, h_L]`` with
    ``f(h_R) = 2 (c_L - c_R) > 0`` and ``f(h_L) < 0``, so the root is
    bracketed for every ``0 < h_R < h_L`` and found with
    :func:`scipy.optimize.brentq`. Equivalent to the cubic-type equation of
    Stoker (1957) / SWASHES eq. (4.6) for ``c_m``:
    ``-8 g h_R c_m^2 (c_L - c_m)^2 + (c_m^2 - g h_R)^2 (c_m^2 + g h_R) = 0``.

    ``h_R == 0`` is accepted as the Ritter limit: ``h_m = 0``,
    ``u_m = s = 2 c_L``.

    Source: Stoker (1957), ch. 10.8; Delestre et al. (2013), SWASHES 4.1.1.

    Returns
    -------
    dict
        ``h_m``, ``u_m``, ``c_m`` (middle depth, velocity, celerity),
        ``shock_speed`` (``s``), ``head_speed`` (``-c_L``, leading edge of
        the rarefaction), ``tail_speed`` (``u_m - c_m``, trailing edge of the
        rarefaction) and ``contact_speed`` (``u_m``, speed of a passive
        tracer discontinuity). All floats; speeds in m s^-1.
    """
    h_left, h_right = _check_depths(h_left, h_right)
    g = _check_g(g)
    c_left = math.sqrt(g * h_left)

    if h_right == 0.0:  # Ritter limit
        return dict(
            h_m=0.0, u_m=2.0 * c_left, c_m=0.0, shock_speed=2.0 * c_left,
            head_speed=-c_left, tail_speed=2.0 * c_left,
            contact_speed=2.0 * c_left,
        )

    def f(h_m):
        return 2.0 * (c_left - math.sqrt(g * h_m)) - _shock_speed(h_m, h_right, g) * (
            1.0 - h_right / h_m
        )

    # Tolerances relative to the smaller depth so tiny h_R/h_L ratios stay accurate.
    h_m = brentq(f, h_right, h_left, xtol=1e-15 * h_right, rtol=4.0 * np.finfo(float).eps,
                 maxiter=500)
    c_m = math.sqrt(g * h_m)
    s = _shock_speed(h_m, h_right, g)
    u_m = s * (1.0 - h_right / h_m)
    return dict(
        h_m=float(h_m), u_m=float(u_m), c_m=float(c_m), shock_speed=float(s),
        head_speed=-c_left, tail_speed=float(u_m - c_m), contact_speed=float(u_m),
    )


def stoker(x, t, h_left, h_right, x0=0.0, g=G):
    r"""Stoker (1957) wet-bed dam-break solution ``(h, u)``.

    Initial state: ``h = h_L`` for ``x <= x0``, ``h = h_R`` for ``x > x0``,
    ``u = 0``, with ``h_L > h_R > 0``. With ``c_L = sqrt(g h_L)``,
    ``xi = (x - x0) / t`` and the middle state ``(h_m, u_m, c_m)`` and shock
    speed ``s`` from :func:`stoker_state`, for ``t > 0``:

    =================================  ===============================  ==========================
    region                             h                                u
    =================================  ===============================  ==========================
    ``xi <= -c_L``                     ``h_L``                          ``0``
    ``-c_L < xi <= u_m - c_m``         ``(2 c_L - xi)^2 / (9 g)``        ``2/3 (xi + c_L)``
    ``u_m - c_m < xi <= s``            ``h_m``                          ``u_m``
    ``xi > s``                         ``h_R``                          ``0``
    =================================  ===============================  ==========================

    ``h`` is continuous at both edges of the fan and jumps at the shock.
    ``h_right == 0`` reproduces :func:`ritter`.

    Source: Stoker (1957), ch. 10.8; Delestre et al. (2013), SWASHES 4.1.1.

    Parameters
    ----------
    x : float or array_like
        Positions [m].
    t : float
        Time [s], ``t >= 0``; ``t == 0`` gives the initial state.
    h_left, h_right : float
        Upstream and downstream depths [m].
    x0 : float
        Dam position [m].
    g : float
        Gravitational acceleration [m s^-2].

    Returns
    -------
    h, u : numpy.ndarray
        Depth [m] and velocity [m s^-1], float arrays shaped like ``x``.
    """
    x = _as_x(x)
    t = _check_time(t)
    h_left, h_right = _check_depths(h_left, h_right)
    g = _check_g(g)
    x0 = float(x0)

    if h_right == 0.0:
        return ritter(x, t, h0=h_left, x0=x0, g=g)

    if t == 0.0:
        h = np.where(x <= x0, h_left, h_right).astype(float)
        return h, np.zeros_like(h)

    st = stoker_state(h_left, h_right, g)
    c_left = math.sqrt(g * h_left)
    xi = (x - x0) / t
    fan = (xi > st["head_speed"]) & (xi <= st["tail_speed"])
    mid = (xi > st["tail_speed"]) & (xi <= st["shock_speed"])
    right = xi > st["shock_speed"]

    h = np.full(x.shape, h_left, dtype=float)
    u = np.zeros(x.shape, dtype=float)
    h = np.where(fan, (2.0 * c_left - xi) ** 2 / (9.0 * g), h)
    u = np.where(fan, 2.0 / 3.0 * (xi + c_left), u)
    h = np.where(mid, st["h_m"], h)
    u = np.where(mid, st["u_m"], u)
    h = np.where(right, h_right, h)
    u = np.where(right, 0.0, u)
    return h.astype(float), u.astype(float)


def stoker_contact(t, h_left, h_right, x0=0.0, g=G) -> float:
    """Position ``x0 + u_m t`` of the contact discontinuity in the Stoker flow.

    Fluid initially at ``x <= x0`` stays behind this point; it lies inside the
    constant middle state (``u_m - c_m < u_m < s``), moving with the fluid.

    Source: Stoker (1957); Delestre et al. (2013), SWASHES 4.1.1 (``u_m``).
    """
    t = _check_time(t)
    return float(x0) + stoker_state(h_left, h_right, g)["u_m"] * t


def stoker_tracer(x, t, C_left, C_right, x0=0.0, *, h_left, h_right, g=G):
    r"""Passive, non-diffusing tracer advected by the Stoker dam-break flow.

    Initially ``C = C_left`` for ``x <= x0`` and ``C_right`` for ``x > x0``.
    A tracer obeying ``C_t + u C_x = 0`` (equivalently ``(hC)_t + (huC)_x = 0``)
    is constant along particle paths; the material interface started at the dam
    is the contact wave, which sits in the constant middle state and moves at
    ``u_m``:

        C(x, t) = C_left  if x <= x0 + u_m t,   C_right otherwise.

    Rarefaction and shock do not change ``C`` (each side is uniform).
    ``h_left`` and ``h_right`` (keyword-only) select the flow; ``h_right == 0``
    gives the Ritter flow with the interface at the front ``x0 + 2 c_L t``.

    Source: Stoker (1957); Delestre et al. (2013), SWASHES 4.1.1; contact
    wave of the augmented Riemann problem, e.g. Toro (2001), "Shock-Capturing
    Methods for Free-Surface Shallow Flows", ch. 10.

    Returns
    -------
    numpy.ndarray
        Concentration, float array shaped like ``x``.
    """
    x = _as_x(x)
    xc = stoker_contact(t, h_left, h_right, x0=x0, g=g)
    return np.where(x <= xc, float(C_left), float(C_right)).astype(float)

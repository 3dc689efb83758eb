r"""Analytic solutions of 1D advection-diffusion of a passive solute in uniform flow.

The solute obeys

    C_t + u C_x = Du C_xx,         u = const,  Du = const >= 0,

the transport equation of the paper for a uniform, steady flow (depth and
velocity constant, so the depth-weighted form reduces to this one).

* :func:`tophat` -- paper case 1: a top hat carried by ``u`` on the infinite
  line, with optional diffusion (the hat convolved with the heat kernel).
* :func:`unit_step` -- paper case 2: the half line ``x >= 0`` with the
  Dirichlet inflow ``C(0, t) = c_boundary`` and an initial slug
  ``C = c_slug`` on ``[a, b]`` (``[0, 1000] m`` in the paper). It is the sum of
  :func:`ogata_banks` (the boundary input, zero initial state) and
  :func:`half_line_slug` (the initial slug, homogeneous boundary).
* :func:`peclet` -- the grid Peclet number ``u dx / Du``.

Half-line Green's function
--------------------------
With ``C = exp(u x / (2 Du) - u^2 t / (4 Du)) w`` the equation becomes the
heat equation ``w_t = Du w_xx``; its Dirichlet Green's function on ``x > 0``
is ``K(x - xi) - K(x + xi)`` (method of images), ``K`` the heat kernel. Back
in ``C`` this gives, for ``C_t + u C_x = Du C_xx`` on ``x > 0`` with
``C(0, t) = 0``,

    G(x, xi, t) = 1/sqrt(4 pi Du t) [ exp(-(x - xi - u t)^2 / (4 Du t))
                  - exp(-u xi / Du) exp(-(x + xi - u t)^2 / (4 Du t)) ],

and ``exp(-u xi/Du - (x + xi - u t)^2/(4 Du t)) =
exp(u x/Du - (x + xi + u t)^2/(4 Du t))``. At ``x = 0`` both terms equal
``exp(-(xi + u t)^2/(4 Du t))``, so ``G`` vanishes there. Integrating over a
slug ``[a, b]`` (``0 <= a <= b``) with ``s = sqrt(4 Du t)``:

    C_slug(x, t) = c_slug / 2 { erf((x - u t - a)/s) - erf((x - u t - b)/s)
                   - exp(u x / Du) [erfc((x + u t + a)/s) - erfc((x + u t + b)/s)] }.

Overflow-free evaluation
------------------------
``exp(u x / Du)`` overflows for the paper's values (``u x / Du`` up to
5000). With ``erfc(z) = erfcx(z) exp(-z^2)`` and ``z = (x + u t + a)/s >= 0``,

    exp(u x / Du) erfc(z) = erfcx(z) exp(-(x - u t + a)^2/(4 Du t) - u a / Du),

whose exponent is never positive; the Ogata-Banks term is the case
``a = 0``. Differences of ``erf`` with both arguments in the same tail are
taken as differences of ``erfc`` so that far tails keep their relative
accuracy.

References
----------
A. Ogata and R. B. Banks (1961), "A solution of the differential equation of
longitudinal dispersion in porous media", U.S. Geological Survey
Professional Paper 411-A.
H. S. Carslaw and J. C. Jaeger (1959), "Conduction of Heat in Solids",
2nd ed., Oxford (sections 2.2 and 2.4: infinite line, images on the half
line).
M. Th. van Genuchten and W. J. Alves (1982), "Analytical solutions of the
one-dimensional convective-dispersive solute transport equation", USDA
Technical Bulletin 1661 (solutions A1 and A2).

All functions accept a scalar or array ``x`` and a scalar time ``t >= 0`` and
return float ``numpy`` arrays shaped like ``x`` (0-d for a scalar).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import erf, erfc, erfcx

__all__ = [
    "tophat",
    "unit_step",
    "ogata_banks",
    "half_line_slug",
    "peclet",
]


def _as_x(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _check_time(t) -> float:
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"t must be a finite time >= 0, got {t!r}")
    return t


def _check_du(du) -> float:
    du = float(du)
    if not math.isfinite(du) or du < 0.0:
        raise ValueError(f"Du must be a finite diffusivity >= 0, got {du!r}")
    return du


def _erf_diff(z1, z2) -> np.ndarray:
    """``erf(z1) - erf(z2)``, accurate in the tails.

    Both arguments positive: ``erfc(z2) - erfc(z1)``; both negative:
    ``erfc(-z1) - erfc(-z2)``; otherwise the plain difference (no cancellation
    of two numbers near +-1).
    """
    z1 = np.asarray(z1, dtype=float)
    z2 = np.asarray(z2, dtype=float)
    pos = (z1 > 0.0) & (z2 > 0.0)
    neg = (z1 < 0.0) & (z2 < 0.0)
    out = erf(z1) - erf(z2)
    out = np.where(pos, erfc(z2) - erfc(z1), out)
    out = np.where(neg, erfc(-z1) - erfc(-z2), out)
    return out


def _exp_ux_erfc(x, t, u, du, a) -> np.ndarray:
    """``exp(u x / Du) erfc((x + u t + a) / sqrt(4 Du t))`` without overflow.

    Requires ``x + u t + a >= 0``; uses ``erfc(z) = erfcx(z) exp(-z^2)`` and
    ``u x / Du - z^2 = -(x - u t + a)^2 / (4 Du t) - u a / Du``.
    """
    four_dt = 4.0 * du * t
    z = (x + u * t + a) / math.sqrt(four_dt)
    expo = -((x - u * t + a) ** 2) / four_dt - u * a / du
    return erfcx(z) * np.exp(expo)


# ---------------------------------------------------------------------------
# Case 1: top hat on the infinite line
# ---------------------------------------------------------------------------


def tophat(x, t, u, x_lo, x_hi, c_in=1.0, Du=0.0):
    r"""Top hat ``C = c_in`` on ``[x_lo, x_hi]`` advected at ``u``, diffused by ``Du``.

    Infinite line, ``C(x, 0) = c_in`` for ``x_lo <= x <= x_hi`` else 0.

    * ``Du == 0`` (or ``t == 0``): the shifted hat, ``C = c_in`` for
      ``x_lo + u t <= x <= x_hi + u t`` (closed interval), else 0.
    * ``Du > 0``, ``t > 0``: the hat convolved with the heat kernel,

          C = c_in / 2 [erf((x - u t - x_lo)/sqrt(4 Du t))
                        - erf((x - u t - x_hi)/sqrt(4 Du t))].

    The integral of ``C`` over the line is ``c_in (x_hi - x_lo)`` at all
    times. Paper case 1 (section 3.1.1): ``u = 0.5``, hat ``[2700, 3300]``,
    ``Du = 0``; the domain there is finite, the hat stays far from its ends.

    Source: Carslaw and Jaeger (1959), section 2.2; van Genuchten and Alves
    (1982).

    Parameters
    ----------
    x : float or array_like
        Positions [m].
    t : float
        Time [s], ``>= 0``.
    u : float
        Uniform velocity [m s^-1] (any sign).
    x_lo, x_hi : float
        Initial hat edges [m], ``x_lo <= x_hi``.
    c_in : float
        Concentration inside the hat.
    Du : float
        Diffusivity [m^2 s^-1], ``>= 0``.

    Returns
    -------
    numpy.ndarray
        ``C`` shaped like ``x``.
    """
    x = _as_x(x)
    t = _check_time(t)
    du = _check_du(Du)
    u = float(u)
    x_lo, x_hi, c_in = float(x_lo), float(x_hi), float(c_in)
    if x_hi < x_lo:
        raise ValueError(f"need x_lo <= x_hi, got {x_lo!r} > {x_hi!r}")
    xi = x - u * t
    if du == 0.0 or t == 0.0:
        return np.where((xi >= x_lo) & (xi <= x_hi), c_in, 0.0).astype(float)
    s = math.sqrt(4.0 * du * t)
    return (0.5 * c_in * _erf_diff((xi - x_lo) / s, (xi - x_hi) / s)).astype(float)


# ---------------------------------------------------------------------------
# Case 2: half line with a Dirichlet inflow
# ---------------------------------------------------------------------------


def _check_half_line(u, du) -> tuple[float, float]:
    u = float(u)
    du = _check_du(du)
    if not math.isfinite(u) or u <= 0.0:
        raise ValueError(f"u must be positive (inflow at x = 0), got {u!r}")
    return u, du


def ogata_banks(x, t, u, Du, c_boundary=1.0):
    r"""Ogata-Banks (1961) response to the inflow ``C(0, t) = c_boundary``.

    Half line ``x >= 0``, ``C(x, 0) = 0``, ``C(0, t > 0) = c_boundary``,
    ``C`` bounded as ``x -> inf``, ``u > 0``. For ``Du > 0``, ``t > 0``:

        C = c_boundary / 2 [erfc((x - u t)/(2 sqrt(Du t)))
                            + exp(u x / Du) erfc((x + u t)/(2 sqrt(Du t)))],

    the second term evaluated as ``erfcx(z) exp(-(x - u t)^2/(4 Du t))``
    (``z = (x + u t)/(2 sqrt(Du t))``), which cannot overflow. For
    ``Du == 0``: ``c_boundary`` for ``0 <= x < u t``, else 0. At ``t == 0``:
    zero (the initial state). Points ``x < 0`` (the inflow reservoir) get
    ``c_boundary`` for ``t > 0``.

    Source: Ogata and Banks (1961); van Genuchten and Alves (1982), A1.
    """
    x = _as_x(x)
    t = _check_time(t)
    u, du = _check_half_line(u, Du)
    cb = float(c_boundary)
    if t == 0.0:
        return np.zeros_like(x)
    if du == 0.0:
        c = np.where(x < u * t, cb, 0.0)
    else:
        xp = np.maximum(x, 0.0)
        s = math.sqrt(4.0 * du * t)
        c = 0.5 * cb * (erfc((xp - u * t) / s) + _exp_ux_erfc(xp, t, u, du, 0.0))
        c = np.where(x < 0.0, cb, c)
    return np.asarray(c, dtype=float)


def half_line_slug(x, t, u, Du, slug=(0.0, 1000.0), c_slug=1.0):
    r"""Initial slug ``C = c_slug`` on ``[a, b]`` on the half line, ``C(0, t) = 0``.

    Half line ``x >= 0``, ``u > 0``, ``C(x, 0) = c_slug`` for
    ``a <= x <= b`` (``0 <= a <= b``), else 0; homogeneous Dirichlet inflow.
    For ``Du > 0``, ``t > 0`` the slug integrated against the half-line
    Green's function (module docstring), with ``s = sqrt(4 Du t)``:

        C = c_slug / 2 { erf((x - u t - a)/s) - erf((x - u t - b)/s)
            - exp(u x/Du) [erfc((x + u t + a)/s) - erfc((x + u t + b)/s)] }.

    For ``Du == 0`` the slug is carried unchanged: ``c_slug`` on
    ``[a + u t, b + u t]``. At ``t == 0`` the initial slug. Points ``x < 0``
    get 0 (the image term enforces ``C(0, t) = 0``).

    Source: Carslaw and Jaeger (1959), section 2.4 (images), with the
    advective transformation of Ogata and Banks (1961).
    """
    x = _as_x(x)
    t = _check_time(t)
    u, du = _check_half_line(u, Du)
    a, b = (float(v) for v in slug)
    if not (0.0 <= a <= b):
        raise ValueError(f"slug must satisfy 0 <= a <= b, got {slug!r}")
    cs = float(c_slug)
    if t == 0.0 or du == 0.0:
        xi = x - u * t
        c = np.where((xi >= a) & (xi <= b) & (x >= 0.0), cs, 0.0)
        return np.asarray(c, dtype=float)
    xp = np.maximum(x, 0.0)
    s = math.sqrt(4.0 * du * t)
    direct = _erf_diff((xp - u * t - a) / s, (xp - u * t - b) / s)
    image = _exp_ux_erfc(xp, t, u, du, a) - _exp_ux_erfc(xp, t, u, du, b)
    c = 0.5 * cs * (direct - image)
    c = np.where(x < 0.0, 0.0, c)
    return np.asarray(c, dtype=float)


def unit_step(x, t, u, Du, c_boundary=1.0, slug=(0.0, 1000.0), c_slug=1.0):
    r"""Paper case 2: step inflow plus initial slug on the half line.

    ``C_t + u C_x = Du C_xx`` on ``x >= 0``, ``u > 0``,
    ``C(0, t > 0) = c_boundary``, ``C(x, 0) = c_slug`` on ``slug = [a, b]``
    (default ``[0, 1000] m``) and 0 elsewhere, ``C`` bounded at infinity.
    By linearity

        C = ogata_banks(x, t; c_boundary) + half_line_slug(x, t; [a, b], c_slug),

    i.e. for ``Du > 0``, ``t > 0``, with ``s = sqrt(4 Du t)``,

        C = C_b/2 [erfc((x - u t)/s) + exp(u x/Du) erfc((x + u t)/s)]
          + C_s/2 { erf((x - u t - a)/s) - erf((x - u t - b)/s)
                    - exp(u x/Du) [erfc((x + u t + a)/s) - erfc((x + u t + b)/s)] },

    evaluated without overflow (``exp(u x/Du) erfc(z)`` folded into
    ``erfcx``). ``Du == 0``: pure advection, ``c_boundary`` on
    ``[0, u t)``, ``c_slug`` on ``[a + u t, b + u t]``, 0 beyond (for the
    paper's ``a = 0``, ``c_slug = c_boundary = 1`` one step at ``b + u t``).
    ``t == 0``: the initial slug. ``C(0, t > 0) = c_boundary`` exactly;
    points ``x < 0`` (inflow reservoir) get ``c_boundary`` for ``t > 0``.

    The semi-infinite solution ignores the paper's outlet condition
    ``C(20000, t) = 0``; at ``t = 9600 s`` with ``u = 0.5`` the solution is
    below 1e-40 there even for ``Du = 50``, so the two agree.

    Source: Ogata and Banks (1961); van Genuchten and Alves (1982), A1/A2;
    Carslaw and Jaeger (1959), section 2.4.

    Parameters
    ----------
    x : float or array_like
        Positions [m].
    t : float
        Time [s], ``>= 0``.
    u : float
        Uniform velocity [m s^-1], ``> 0``.
    Du : float
        Diffusivity [m^2 s^-1], ``>= 0``.
    c_boundary : float
        Inflow concentration for ``t > 0``.
    slug : (float, float)
        Initial slug interval ``[a, b]``, ``0 <= a <= b``.
    c_slug : float
        Concentration of the initial slug.

    Returns
    -------
    numpy.ndarray
        ``C`` shaped like ``x``.
    """
    c = ogata_banks(x, t, u, Du, c_boundary) + half_line_slug(x, t, u, Du, slug, c_slug)
    if float(t) > 0.0:
        c = np.where(_as_x(x) <= 0.0, float(c_boundary), c)
    return np.asarray(c, dtype=float)


def peclet(u, dx, Du):
    """Grid Peclet number ``Pe = |u| dx / Du`` (``inf`` where ``Du == 0``).

    Scalar inputs give a Python float; array inputs a float array.
    """
    u_a, dx_a, du_a = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (u, dx, Du)))
    if np.any(du_a < 0.0):
        raise ValueError("Du must be >= 0")
    with np.errstate(divide="ignore", invalid="ignore"):
        pe = np.where(du_a == 0.0, np.inf, np.abs(u_a) * dx_a / np.where(du_a == 0.0, 1.0, du_a))
    if pe.ndim == 0:
        return float(pe)
    return pe.astype(float)

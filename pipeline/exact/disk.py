r"""Paper case 3: a disk of solute carried by a uniform flow and diffused in 2D.

The solute obeys ``C_t + u C_x = Du (C_xx + C_yy)`` on the infinite plane with the
initial disk ``C = c0`` for ``(x - x0)^2 + (y - y0)^2 <= R^2``. The solution is the disk
convolved with the 2D heat kernel of variance ``s^2 = 2 Du t`` per axis, centred at
``(x0 + u t, y0)``:

    C(x, y, t) = c0 * P(|r_vec + s Z| <= R),   Z ~ N(0, I_2),

with ``r`` the distance of ``(x, y)`` from the moving centre. ``|r_vec + s Z|^2 / s^2``
is non-central chi-square with 2 degrees of freedom and non-centrality ``r^2 / s^2``,
so

    C = c0 * ncx2.cdf(R^2 / s^2, df=2, nc=r^2 / s^2)   (= c0 * (1 - Q_1(r/s, R/s)),

``Q_1`` the Marcum Q function). At the centre it is ``c0 (1 - exp(-R^2 / (2 s^2)))``.
For ``s = 0`` (``Du = 0`` or ``t = 0``) it is the sharp disk (``r <= R``). C depends on
``r`` only and decreases with it, so the leading edge (largest ``x`` on the centreline
``y = y0`` with ``C >= threshold``) is ``x0 + u t + r*`` with ``C(r*) = threshold``;
it does not exist once the centre value drops below the threshold.
"""
import math

import numpy as np
from scipy.optimize import brentq
from scipy.stats import ncx2

X0, Y0, RADIUS = 250.0, 200.0, 50.0


def _spread(t, Du):
    s2 = 2.0 * float(Du) * float(t)
    if s2 < 0:
        raise ValueError(f"need Du >= 0 and t >= 0, got Du = {Du}, t = {t}")
    return s2


def _radial(r, s2, radius, c0):
    r = np.asarray(r, float)
    if s2 == 0.0:
        return np.where(r <= radius, c0, 0.0)
    return c0 * ncx2.cdf(radius ** 2 / s2, 2, r ** 2 / s2)


def disk_concentration(x, y, t, u, Du, x0=X0, y0=Y0, radius=RADIUS, c0=1.0):
    """C at points ``(x, y)`` (m, broadcast) at time ``t`` (s) for velocity ``u`` (m/s,
    along x) and diffusivity ``Du`` (m^2/s); see the module docstring."""
    s2 = _spread(t, Du)
    x, y = np.asarray(x, float), np.asarray(y, float)
    r = np.hypot(x - (x0 + u * t), y - y0)
    out = _radial(r, s2, radius, c0)
    return out if out.ndim else float(out)


def centre_concentration(t, Du, radius=RADIUS, c0=1.0):
    """C at the moving centre: ``c0 (1 - exp(-R^2 / (2 s^2)))`` (``c0`` for s = 0)."""
    s2 = _spread(t, Du)
    return c0 if s2 == 0.0 else c0 * -math.expm1(-radius ** 2 / (2.0 * s2))


def leading_edge(t, u, Du, threshold, x0=X0, y0=Y0, radius=RADIUS, c0=1.0):
    """Largest x on the centreline ``y = y0`` with ``C >= threshold`` (m).

    ``x0 + u t + radius`` for ``Du = 0`` or ``t = 0`` (any ``0 < threshold <= c0``);
    NaN where even the centre is below ``threshold`` (the tracer is nowhere seen).
    """
    if not 0.0 < threshold:
        raise ValueError(f"threshold must be > 0, got {threshold}")
    s2 = _spread(t, Du)
    centre = x0 + u * t
    if s2 == 0.0:
        return centre + radius if threshold <= c0 else math.nan
    if centre_concentration(t, Du, radius, c0) < threshold:
        return math.nan
    s = math.sqrt(s2)

    def g(r):
        return float(_radial(r, s2, radius, c0)) - threshold

    hi = radius + 10.0 * s
    while g(hi) >= 0.0:
        hi *= 2.0
    if g(0.0) == 0.0:
        return centre
    r = brentq(g, 0.0, hi, xtol=1e-10, rtol=1e-13, maxiter=500)
    return centre + r

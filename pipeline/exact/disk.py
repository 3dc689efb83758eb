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


# --------------------------------------------------------------------------- side walls
r"""Side walls at ``y = y_min`` and ``y = y_max`` (no flux: ``dC/dy = 0`` there) by images.

With ``W = y_max - y_min`` the Neumann problem on the strip is solved by the free-space
solution summed over the mirrored disks centred at ``y0 + 2 k W`` and
``2 y_min - y0 + 2 k W`` (k = 0, +-1, ...): each wall maps the set of centres onto
itself, so the sum is even about both walls (zero normal gradient) and, the mirrored
disks lying outside the strip, it equals the initial disk inside it. The sum is taken
outward in k until the largest contribution of the next pair anywhere in the strip is
below ``tol * c0`` (the terms fall off like a Gaussian in k W / s). Mass in the strip is
the disk's: the strip's integral of the sum is the whole plane's integral of one disk.
"""


def image_centres(y0, y_min, y_max, t, Du, radius=RADIUS, tol=1e-13, max_pairs=100000):
    """The y of the disks the image sum takes (the disk itself first), outward in k until
    the largest contribution of the newest images anywhere in the strip is below
    ``tol`` (relative to c0)."""
    width = float(y_max) - float(y_min)
    if not width > 0:
        raise ValueError(f"need y_min < y_max, got {y_min}, {y_max}")
    s2 = _spread(t, Du)
    y0 = float(y0)
    mirror = 2.0 * float(y_min) - y0
    centres = [y0, mirror]
    for k in range(1, max_pairs):
        new = [y0 + 2 * k * width, y0 - 2 * k * width,
               mirror + 2 * k * width, mirror - 2 * k * width]
        gap = [max(0.0, float(y_min) - yc, yc - float(y_max)) for yc in new]
        top = max(float(_radial(d, s2, radius, 1.0)) for d in gap)
        if top < tol:
            return np.array(centres)
        centres.extend(new)
    raise RuntimeError("image sum did not converge")


def walled_disk_concentration(x, y, t, u, Du, y_min, y_max, x0=X0, y0=Y0, radius=RADIUS,
                              c0=1.0, tol=1e-13):
    """C at ``(x, y)`` of the disk carried at ``u`` and diffused with ``Du`` between the
    walls ``y_min`` and ``y_max`` (free in x): the free-space disk summed over its images
    (see above); ``tol``: relative size of the last image pair taken."""
    s2 = _spread(t, Du)
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    dxc = x - (x0 + u * t)
    out = np.zeros(x.shape)
    for yc in image_centres(y0, y_min, y_max, t, Du, radius, tol):
        out += _radial(np.hypot(dxc, y - yc), s2, radius, 1.0)
    out *= c0
    return out if out.ndim else float(out)


def walled_leading_edge(t, u, Du, threshold, y_min, y_max, x0=X0, y0=Y0, radius=RADIUS,
                        c0=1.0, tol=1e-13):
    """Largest x on the line ``y = y0`` with the walled ``C >= threshold`` (m); NaN where
    C is below ``threshold`` at the moving centre. Each image term falls with the distance
    from its centre, so C falls along the line beyond ``x0 + u t`` and the edge is one
    root."""
    if not 0.0 < threshold:
        raise ValueError(f"threshold must be > 0, got {threshold}")
    s2 = _spread(t, Du)
    centre = x0 + u * t
    if s2 == 0.0:
        return leading_edge(t, u, Du, threshold, x0, y0, radius, c0)

    def g(dx):
        return float(walled_disk_concentration(centre + dx, y0, t, u, Du, y_min, y_max, x0,
                                               y0, radius, c0, tol)) - threshold

    if g(0.0) < 0.0:
        return math.nan
    if g(0.0) == 0.0:
        return centre
    hi = radius + 10.0 * math.sqrt(s2)
    while g(hi) >= 0.0:
        hi *= 2.0
    return centre + brentq(g, 0.0, hi, xtol=1e-10, rtol=1e-13, maxiter=500)


def fraction_between(a, b, t, u, Du, x0=X0, radius=RADIUS, n=400):
    """Fraction of the disk's solute at ``a <= x <= b`` at time ``t`` (walls in y keep it
    all in the strip): the disk's chord-length density in x convolved with the Gaussian of
    variance ``2 Du t``, by Gauss-Legendre quadrature over the chord (``n`` nodes); for
    ``Du t = 0`` the area of the disk's slice in closed form."""
    from scipy.special import ndtr

    s2 = _spread(t, Du)
    centre = x0 + u * t
    if s2 == 0.0:
        def below(v):                     # area fraction of the disk at x <= v
            q = min(1.0, max(-1.0, (v - centre) / radius))
            return (math.asin(q) + q * math.sqrt(1.0 - q * q)) / math.pi + 0.5
        return below(b) - below(a)
    xi, w = np.polynomial.legendre.leggauss(n)
    theta = 0.5 * math.pi * xi            # chord position R sin(theta), density cos^2 / (pi/2)
    pos = centre + radius * np.sin(theta)
    dens = np.cos(theta) ** 2
    s = math.sqrt(s2)
    return float(np.sum(w * dens * (ndtr((b - pos) / s) - ndtr((a - pos) / s))))

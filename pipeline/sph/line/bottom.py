"""Bed elevation, bed gradient and Manning n on a line, from a row of fixed bottom particles
(paper eqs. 16-21).

    b_i = sum_bp V_bp b_bp W(x_i - x_bp, h_bp) / sum_bp V_bp W(x_i - x_bp, h_bp)
    n_i likewise
    grad(b)_i = L_i sum_bp V_bp (b_bp - b_i) grad_i W(x_i - x_bp, h_bp)
    L_i = [ sum_bp V_bp grad_i W(x_i - x_bp, h_bp) (x_bp - x_i) ]^(-1)

The bottom particles sit on a regular grid x_bp = xb0 + k dxb, so the ones within 2 h_bp
of x_i are found by index arithmetic, with no neighbour list.

Going past the paper for b_i only: the Shepard value is exact for a linear bed only where
the neighbourhood is symmetric. With the Shepard mean position xbar_i = sum V x_bp W / sum V W
and e_i = x_i - xbar_i, a linear bed has b_shep = b(x_i) - b' e_i, so b_i = b_shep + grad(b)_i e_i
is exact for linear beds at any position (it is what the output's eta uses).
The gradient itself stays the paper's form: a first-order-exact variant,
g0 / (1 + e_i L_i sum V grad W), was tried and made the discrete lake at rest over the bump
unstable (a perturbation of 1e-11 m/s grew to 2e-5 m/s in 250 s), whereas the paper's form
keeps it at round-off (tests/test_physics.py).
"""
import math

from numba import njit, prange

from collections import namedtuple

import numpy as np

from ..kernels import dw_shape, w_shape

#: The bottom particles: x_bp = x0 + k dx (k = 0 .. nb-1), smoothing length h, bed b and
#: roughness n at each, and ``flat`` (see ``flat_bottom``).
BedLine = namedtuple("BedLine", "x0 dx h b n flat")


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def bed_at_particles(n, p, bed):
    """Fill ``p.b``, ``p.grad_b`` and ``p.nman`` of particles 0..n-1 from the bottom particles
    ``bed`` (a ``BedLine``).

    ``flat[k]`` (see ``flat_bottom``) marks bottom particles whose whole kernel
    neighbourhood has one bed and one roughness: there the sums are exactly b_k, 0 and n_k
    and are not evaluated (most of a channel with a local bump or a rough patch).

    One pass over the bottom neighbours: with beta_k = b_k - b_ref (b_ref the first
    neighbour's value, so the sums stay well conditioned for any datum),
    sum V (b_k - b_shep) grad W = sum V beta_k grad W - (b_shep - b_ref) sum V grad W."""
    xb0 = bed.x0
    dxb = bed.dx
    hb = bed.h
    b_bp = bed.b
    n_bp = bed.n
    flat = bed.flat
    b = p.b
    dbdx = p.grad_b
    nman = p.nman
    x = p.x
    nb = b_bp.shape[0]
    inv_hb = 1.0 / hb
    for i in prange(n):
        xi = x[i]
        kc = int(math.floor((xi - xb0) / dxb + 0.5))
        if 0 <= kc < nb and flat[kc]:
            b[i] = b_bp[kc]
            dbdx[i] = 0.0
            nman[i] = n_bp[kc]
            continue
        k0 = max(0, int(math.floor((xi - 2.0 * hb - xb0) / dxb)))
        k1 = min(nb - 1, int(math.ceil((xi + 2.0 * hb - xb0) / dxb)))
        b_ref = b_bp[k0]
        sw = 0.0
        swb = 0.0
        swn = 0.0
        swx = 0.0
        s_l = 0.0
        s_gb = 0.0
        s_g1 = 0.0
        for k in range(k0, k1 + 1):
            dxk = xi - (xb0 + k * dxb)
            r = abs(dxk)
            q = r * inv_hb
            wk = w_shape(q)
            dwk = dw_shape(q)                 # 0 at r = 0: the sign of dxk does not matter
            sg = 1.0 if dxk > 0.0 else -1.0
            beta_k = b_bp[k] - b_ref
            sw += wk
            swb += wk * beta_k
            swn += wk * n_bp[k]
            swx += wk * dxk
            s_l -= dwk * r
            s_gb += beta_k * dwk * sg
            s_g1 += dwk * sg
        # the common factors dxb / hb (W) and dxb / hb^2 (dW/dr) cancel in every ratio
        b_shep_rel = swb / sw
        e = swx / sw                          # x_i - xbar_i
        grad = (s_gb - b_shep_rel * s_g1) / s_l
        b[i] = b_ref + b_shep_rel + grad * e
        nman[i] = swn / sw
        dbdx[i] = grad


def bed_line(x0, dxb, hb, b_bp, n_bp):
    """The ``BedLine`` of bottom particles x0 + k dxb with bed ``b_bp`` and roughness ``n_bp``."""
    b_bp = np.asarray(b_bp, float)
    n_bp = np.asarray(n_bp, float)
    return BedLine(float(x0), float(dxb), float(hb), b_bp, n_bp, flat_bottom(b_bp, n_bp, dxb, hb))


def flat_bottom(b_bp, n_bp, dxb, hb):
    """flat[k]: bed and roughness are the same over every bottom particle a fluid particle
    nearest to k can reach (k +- (2 hb / dxb + 2))."""
    nb = b_bp.size
    r = int(math.ceil(2.0 * hb / dxb)) + 2
    flat = np.zeros(nb, np.bool_)
    for k in range(nb):
        lo, hi = max(0, k - r), min(nb, k + r + 1)
        flat[k] = (lo == k - r and hi == k + r + 1 and np.ptp(b_bp[lo:hi]) == 0.0
                   and np.ptp(n_bp[lo:hi]) == 0.0)
    return flat


#: sub-samples per bottom cell (per axis in a plane) of ``cell_means``
CELL_SAMPLES = 16


def cell_means(f, xb, dxb, k=CELL_SAMPLES):
    """The mean of ``f`` (a function of x) over each bottom particle's cell
    [x_bp - dxb/2, x_bp + dxb/2], by the midpoint rule on ``k`` sub-cells; exactly the
    sampled value where the ``k`` samples agree (a flat stretch stays bit for bit flat).

    Why (``numerics.well_balanced = "surface"``): the Shepard bed of point samples puts a step
    in the bed half way between the two bottom particles on either side of it, wherever the
    step is: a 1 m cliff at x = 5 seen from bottom particles at 4.94 and 5.04 is a cliff at
    4.99, 0.01 m^2 more bed than declared, and a lake at rest over it settles 1e-3 m high in
    a 10 m channel. Cell means hold the declared bed's volume (to the sub-cell)."""
    xb = np.asarray(xb, float)
    s = ((np.arange(k) + 0.5) / k - 0.5) * dxb
    v = np.asarray(f(xb[:, None] + s[None, :]), float) * np.ones((xb.size, k))
    same = np.ptp(v, axis=1) == 0.0
    return np.where(same, v[:, 0], v.mean(axis=1))

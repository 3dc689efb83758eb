"""Bed elevation, bed gradient and Manning n in a plane, from a lattice of fixed bottom
particles (paper eqs. 16-21) with the 2x2 correction matrix:

    b_i = sum_bp V b_bp W_i,bp / sum_bp V W_i,bp          (n_i likewise)
    grad(b)_i = L_i sum_bp V (b_bp - b_i) grad_i W_i,bp
    L_i = [ sum_bp V (x_bp - x_i) (x) grad_i W_i,bp ]^(-1)

The bottom particles sit on x_bp = (x0 + kx dx, y0 + ky dx), so the ones within 2 h_bp of
x_i are found by index arithmetic. As on a line, b_i adds grad(b)_i . (x_i - xbar_i), with
xbar_i the Shepard mean position, so a plane bed is exact at any position; V and the
kernel normalisation cancel in every ratio.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..kernels import dw_shape, w_shape

#: Bottom particles (x0 + kx dx, y0 + ky dx), kx < b.shape[1], ky < b.shape[0]; smoothing
#: length h; bed ``b`` and roughness ``n`` as (ny, nx) arrays; ``flat`` (see ``flat_bottom``).
BedPlane = namedtuple("BedPlane", "x0 y0 dx h b n flat")


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def bed_at_particles(n, p, bed):
    """Fill ``p.b``, ``p.grad_b`` and ``p.nman`` of particles 0..n-1 from ``bed``."""
    x0 = bed.x0
    y0 = bed.y0
    dxb = bed.dx
    hb = bed.h
    b_bp = bed.b
    n_bp = bed.n
    flat = bed.flat
    b = p.b
    grad_b = p.grad_b
    nman = p.nman
    x = p.x
    nby = b_bp.shape[0]
    nbx = b_bp.shape[1]
    inv_hb = 1.0 / hb
    for i in prange(n):
        xi = x[i, 0]
        yi = x[i, 1]
        kcx = int(math.floor((xi - x0) / dxb + 0.5))
        kcy = int(math.floor((yi - y0) / dxb + 0.5))
        if 0 <= kcx < nbx and 0 <= kcy < nby and flat[kcy, kcx]:
            b[i] = b_bp[kcy, kcx]
            grad_b[i, 0] = 0.0
            grad_b[i, 1] = 0.0
            nman[i] = n_bp[kcy, kcx]
            continue
        kx0 = max(0, int(math.floor((xi - 2.0 * hb - x0) / dxb)))
        kx1 = min(nbx - 1, int(math.ceil((xi + 2.0 * hb - x0) / dxb)))
        ky0 = max(0, int(math.floor((yi - 2.0 * hb - y0) / dxb)))
        ky1 = min(nby - 1, int(math.ceil((yi + 2.0 * hb - y0) / dxb)))
        b_ref = b_bp[ky0, kx0]
        sw = 0.0
        swb = 0.0
        swn = 0.0
        ex = 0.0
        ey = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        gbx = 0.0
        gby = 0.0
        g1x = 0.0
        g1y = 0.0
        for ky in range(ky0, ky1 + 1):
            dy = yi - (y0 + ky * dxb)
            for kx in range(kx0, kx1 + 1):
                dx = xi - (x0 + kx * dxb)
                r = math.sqrt(dx * dx + dy * dy)
                q = r * inv_hb
                if q >= 2.0:
                    continue
                wk = w_shape(q)
                beta_k = b_bp[ky, kx] - b_ref
                sw += wk
                swb += wk * beta_k
                swn += wk * n_bp[ky, kx]
                ex += wk * dx
                ey += wk * dy
                if r > 0.0:
                    f = dw_shape(q) / r          # grad_i W = f (x_i - x_bp), up to constants
                    mxx -= f * dx * dx
                    mxy -= f * dx * dy
                    myy -= f * dy * dy
                    gbx += beta_k * f * dx
                    gby += beta_k * f * dy
                    g1x += f * dx
                    g1y += f * dy
        b_shep_rel = swb / sw
        rx = gbx - b_shep_rel * g1x
        ry = gby - b_shep_rel * g1y
        det = mxx * myy - mxy * mxy
        gx = (myy * rx - mxy * ry) / det
        gy = (mxx * ry - mxy * rx) / det
        b[i] = b_ref + b_shep_rel + gx * ex / sw + gy * ey / sw
        nman[i] = swn / sw
        grad_b[i, 0] = gx
        grad_b[i, 1] = gy


def flat_bottom(b_bp, n_bp, dxb, hb):
    """flat[ky, kx]: bed and roughness are the same over every bottom particle a fluid
    particle nearest to (kx, ky) can reach."""
    r = int(math.ceil(2.0 * hb / dxb)) + 2
    ny, nx = b_bp.shape
    flat = np.zeros((ny, nx), np.bool_)
    for ky in range(r, ny - r):
        for kx in range(r, nx - r):
            bb = b_bp[ky - r:ky + r + 1, kx - r:kx + r + 1]
            nn = n_bp[ky - r:ky + r + 1, kx - r:kx + r + 1]
            flat[ky, kx] = np.ptp(bb) == 0.0 and np.ptp(nn) == 0.0
    return flat


def bed_plane(x0, y0, dxb, hb, b_bp, n_bp):
    """The ``BedPlane`` of bottom particles with bed ``b_bp`` and roughness ``n_bp`` ((ny, nx))."""
    b_bp = np.ascontiguousarray(b_bp, float)
    n_bp = np.ascontiguousarray(n_bp, float)
    return BedPlane(float(x0), float(y0), float(dxb), float(hb), b_bp, n_bp,
                    flat_bottom(b_bp, n_bp, dxb, hb))


#: sub-samples per axis of a bottom cell in ``cell_means``
CELL_SAMPLES = 8


def cell_means(f, gx, gy, dxb, k=CELL_SAMPLES):
    """The mean of ``f`` (a function of x, y) over each bottom particle's square cell of
    side ``dxb`` centred on (gx, gy), by the midpoint rule on k x k sub-cells; exactly the
    sampled value where the samples agree (``line.bottom.cell_means`` says why)."""
    gx = np.asarray(gx, float)
    gy = np.asarray(gy, float)
    s = ((np.arange(k) + 0.5) / k - 0.5) * dxb
    sx, sy = np.meshgrid(s, s)
    v = np.asarray(f(gx[..., None] + sx.ravel(), gy[..., None] + sy.ravel()), float)
    v = v * np.ones(gx.shape + (k * k,))
    same = np.ptp(v, axis=-1) == 0.0
    return np.where(same, v[..., 0], v.mean(axis=-1))

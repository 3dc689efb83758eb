"""Particle splitting in a plane (Vacondio, Rogers, Stansby and Mignosa 2012, "Accurate
particle splitting for smoothed particle hydrodynamics in shallow water with shock
capturing", IJNMF 69; the scheme of SWE-SPHysics).

A fluid particle whose area A_i = m_i / rho_i (water volume per unit depth) has grown past
a threshold is replaced by seven daughters: one at its position with mass lambda_c m_i and
six at the vertices of a regular hexagon of radius eps h_i with mass lambda_v m_i each
(lambda_c + 6 lambda_v = 1), all with the parent's velocity and concentrations and
smoothing length alpha h_i. Mass, momentum and solute mass are kept exactly. The optimal
pattern of the paper (minimum density error of the daughters against the parent over the
support): eps = 0.4, alpha = 0.9, lambda_c = 0.178, lambda_v = 0.137.

Why a plane needs it: a dam break over a dry bed stretches the front in one direction
only. The spacing along the flow grows like the stretch s while h grows like
sqrt(rho0 / rho) = sqrt(s) (d_m = 2), so past s ~ (2 h0 / dx)^2 a front particle has no
neighbour downstream or upstream but its own row: it feels no pressure gradient along the
flow and the front stalls (on a line h grows like s and the neighbours stay).
"""
import math

from numba import njit

EPS = 0.4
ALPHA = 0.9
LAMBDA_C = 0.178
LAMBDA_V = (1.0 - LAMBDA_C) / 6.0       # 0.137


@njit(cache=True, nogil=True, error_model="numpy")
def split_candidates(n, kind, m, rho, area_max, m_min, out):
    """Indices of the fluid particles with m / rho > area_max and m >= m_min into ``out``
    (as many as fit); returns how many there are."""
    k = 0
    for i in range(n):
        if kind[i] == 0 and m[i] >= m_min and m[i] > area_max * rho[i]:
            if k < out.size:
                out[k] = i
            k += 1
    return k


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _inside(c, lo, hi, wall_lo, wall_hi):
    """Reflect coordinate c back across a wall it lies beyond (lo/hi when that side is a
    wall)."""
    if wall_lo and c < lo:
        return 2.0 * lo - c
    if wall_hi and c > hi:
        return 2.0 * hi - c
    return c


@njit(cache=True, nogil=True, error_model="numpy")
def split_particles(n, p, parents, count, next_id, box, walls):
    """Split ``parents[:count]`` (fluid particles 0..n-1) into seven daughters each: the
    parent becomes the centre daughter, the six others are written at n, n + 1, ... (the
    caller has made room for 6 count more). A daughter placed beyond a wall side of the box
    (x0, x1, y0, y1; ``walls`` flags left, right, south, north) is reflected back inside.
    New ids from ``next_id`` on. Returns the new active count."""
    kind = p.kind
    ids = p.ids
    x = p.x
    v = p.v
    m = p.m
    rho = p.rho
    h = p.h
    beta = p.beta
    h0 = p.h0
    rho0 = p.rho0
    h_cap = p.h_cap
    h_floor = p.h_floor
    reach = p.reach
    b = p.b
    grad_b = p.grad_b
    nman = p.nman
    conc = p.conc
    j = n
    for k in range(count):
        i = parents[k]
        mi = m[i]
        hi = h[i]
        r = EPS * hi
        hd = ALPHA * hi
        for s in range(6):
            ang = s * (math.pi / 3.0)
            kind[j] = 0
            ids[j] = next_id
            next_id += 1
            x[j, 0] = _inside(x[i, 0] + r * math.cos(ang), box[0], box[1], walls[0], walls[1])
            x[j, 1] = _inside(x[i, 1] + r * math.sin(ang), box[2], box[3], walls[2], walls[3])
            v[j, 0] = v[i, 0]
            v[j, 1] = v[i, 1]
            m[j] = LAMBDA_V * mi
            rho[j] = rho[i]
            rho0[j] = rho[i]
            h[j] = hd
            h0[j] = hd
            beta[j] = 1.0
            h_cap[j] = h_cap[i]
            h_floor[j] = h_floor[i] / h0[i] * hd      # the same fraction of the new h0
            reach[j] = reach[i]
            b[j] = b[i]
            grad_b[j, 0] = grad_b[i, 0]
            grad_b[j, 1] = grad_b[i, 1]
            nman[j] = nman[i]
            for t in range(conc.shape[0]):
                conc[t, j] = conc[t, i]
            j += 1
        m[i] = LAMBDA_C * mi
        rho0[i] = rho[i]
        h[i] = hd
        h_floor[i] = h_floor[i] / h0[i] * hd
        h0[i] = hd
    return j

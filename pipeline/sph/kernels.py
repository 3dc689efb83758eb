"""Cubic spline kernel (Monaghan and Lattanzio 1985), MODEL.md section 2.

    W(q) = a_d * { 2/3 - q^2 + q^3/2     0 <= q < 1
                 { (2 - q)^3 / 6         1 <= q < 2
                 { 0                     q >= 2,        q = r / h
    a_d = 1/h (1D),  15/(7 pi h^2) (2D)
"""
import math

import numpy as np
from numba import njit

_A2D = 15.0 / (7.0 * math.pi)      # a_d h^2 in 2D (``geometry.kernel_norm``)

#: fast-math flags for the pair loops: reassociation, but not 'nnan'/'ninf', so a NaN still
#: propagates the IEEE way and the step checks catch it where it started. Not 'contract'
#: (fused multiply-adds) and not 'nsz' (no signed zeros): with either, the code numba
#: compiles in a process and the code it loads from its cache in the next differ, and so do
#: their bits (with 'contract', 5b at dx = 1 m: one particle's first density by 3.4e-13,
#: then the whole state; with 'nsz' and 'reassoc' together, numba 0.68: 59 of 1,000
#: initial densities of the extremes matrix's dam break h_r / h_l = 0.05 by one ulp, and
#: every one of eight scenes, 1D and 2D, differed at its end), so a run killed on a fresh
#: install and resumed from the cache, or a run and its rerun, did not agree bit for bit.
#: Without them a fresh build and the cached one agree (tests/test_numba_cache.py), at a
#: cost within the noise of bench_phases.
FAST = {"arcp", "afn", "reassoc"}


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def w_shape(q):
    """Dimensionless shape of W: W(r, h) = norm(h) * w_shape(r / h).

    Branch-free form: [(2 - q)_+^3 - 4 (1 - q)_+^3] / 6 equals 2/3 - q^2 + q^3/2 on [0, 1)
    and (2 - q)^3 / 6 on [1, 2) (branches on q mispredict in neighbour loops)."""
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    return (t2 * t2 * t2 - 4.0 * t1 * t1 * t1) * (1.0 / 6.0)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def dw_shape(q):
    """Dimensionless shape of dW/dr: dW/dr(r, h) = norm(h) / h * dw_shape(r / h).

    Branch-free: -[(2 - q)_+^2 - 4 (1 - q)_+^2] / 2 (= -2q + 1.5 q^2 on [0, 1))."""
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    return -0.5 * (t2 * t2 - 4.0 * t1 * t1)


def lattice_sum(h_factor, dim=1):
    """S = sum_k dx^d W(k dx, h) over an infinite square lattice with h = h_factor dx.

    The cubic spline is a partition of unity on a lattice only for h/dx = 1 or 2 (1D): at
    the paper's 1.3, S = 1.00347 on a line, so the summation density of uniform water reads
    0.35 % deep. ``density.summation_density`` divides by S (the density of the initial
    lattice is then exact while the mass stays rho0 dx^d).
    """
    if dim not in (1, 2):
        raise ValueError(f"lattice_sum: dim must be 1 or 2, got {dim}")
    k = np.arange(-int(2 * h_factor) - 2, int(2 * h_factor) + 3)
    if dim == 1:
        return float(sum(w_shape(abs(kk) / h_factor) for kk in k) / h_factor)
    kx, ky = np.meshgrid(k, k)
    q = np.hypot(kx, ky).ravel() / h_factor
    return float(sum(w_shape(qq) for qq in q) * _A2D / h_factor ** 2)


def laplacian_moment(h_factor, dim=1, eta_factor=0.01):
    """M: what the SPH Laplacian of ``transport`` (Brookshaw's form, r dW/dr / (r^2 + eta^2))
    gives for the Laplacian of x^2 / 2 (exactly 1) on an infinite square lattice with
    h = h_factor dx, eta = eta_factor h:

        1D:  M = - sum_k dx (k dx) dW/dr(k dx) (k dx)^2 / ((k dx)^2 + eta^2)
        2D:  M = - sum_k dx^2 x_k^2 (dW/dr(r_k) / r_k) r_k^2 / (r_k^2 + eta^2)

    The integrals are 1; the lattice sums are not (1.0222 on a line at h = 1.3 dx, 0.9907 in
    a plane at 1.2 dx), so on the particles' own lattice the operator diffuses as if Du
    were M Du. ``simulation.diffusion`` divides Du by M, as the density divides by
    ``lattice_sum``. (The 1D spill channel at dx = 20 m: peaks 0.55 % low against the exact
    continuous release, stalling at 0.45 % under refinement; with Du / M 0.10 %.)"""
    if dim not in (1, 2):
        raise ValueError(f"laplacian_moment: dim must be 1 or 2, got {dim}")
    k = np.arange(-int(2 * h_factor) - 2, int(2 * h_factor) + 3).astype(float)
    eta2 = (eta_factor * h_factor) ** 2
    if dim == 1:
        r = np.abs(k[k != 0])
        dw = np.array([dw_shape(v / h_factor) for v in r]) / h_factor ** 2   # norm 1/h
        return float(-np.sum(r * dw * r * r / (r * r + eta2)))
    kx, ky = np.meshgrid(k, k)
    kx, r = kx.ravel(), np.hypot(kx, ky).ravel()
    kx, r = kx[r > 0], r[r > 0]
    dw = np.array([dw_shape(v / h_factor) for v in r]) * _A2D / h_factor ** 3
    return float(-np.sum(kx * kx * dw / r * r * r / (r * r + eta2)))

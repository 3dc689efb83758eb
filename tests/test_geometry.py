"""The pair terms are written once for a line and a plane (``pipeline.sph.geometry``).

Each kernel is checked on a line and in a plane against a direct O(n^2) evaluation of its
formula in numpy (MODEL.md sections 2, 3 and 5), on scattered particles whose
neighbourhoods span several rows and columns of cells, with variable smoothing lengths:
the density solve meets its fixed point, the acceleration and the diffusion rate equal
the formula to round-off, and the pair sums conserve momentum and solute mass.
"""
import math

import numpy as np
import pytest

from pipeline.sph.density import summation_density
from pipeline.sph.kernels import lattice_sum
from pipeline.sph.momentum import gather_pair_fields, internal_acceleration
from pipeline.sph.neighbours import build_cells, cell_max_h, gather_sorted, make_cells
from pipeline.sph.state import allocate_scratch, allocate_state
from pipeline.sph.transport import diffusion_rate

G, RHO_W = 9.81, 1000.0
A_D = {1: 1.0, 2: 15.0 / (7.0 * math.pi)}


def _w(q):
    t2, t1 = np.maximum(2.0 - q, 0.0), np.maximum(1.0 - q, 0.0)
    return (t2 ** 3 - 4.0 * t1 ** 3) / 6.0


def _dw(q):
    t2, t1 = np.maximum(2.0 - q, 0.0), np.maximum(1.0 - q, 0.0)
    return -0.5 * (t2 ** 2 - 4.0 * t1 ** 2)


def W(r, h, d):
    return A_D[d] / h ** d * _w(r / h)


def dWdr(r, h, d):
    return A_D[d] / h ** (d + 1) * _dw(r / h)


def _scene(d, n_side=14, dx=1.0, seed=3):
    """Particles on a jittered lattice (a line of n_side**2 or an n_side^2 square), depth
    varying smoothly, random velocities; the whole state ready for the kernels."""
    rng = np.random.default_rng(seed)
    if d == 1:
        pos = (np.arange(n_side * n_side) + 0.5) * dx
    else:
        gx, gy = np.meshgrid((np.arange(n_side) + 0.5) * dx, (np.arange(n_side) + 0.5) * dx)
        pos = np.stack([gx.ravel(), gy.ravel()], axis=1)
    pos = pos + rng.uniform(-0.2, 0.2, pos.shape) * dx
    n = pos.shape[0]
    p = allocate_state(n, d, 1)
    sc = allocate_scratch(n, d, 1)
    p.x[:] = pos
    c0 = pos if d == 1 else pos[:, 0]
    depth = 1.0 + 0.3 * np.sin(c0 / (3.0 * dx))
    p.v[:] = rng.normal(0.0, 0.5, pos.shape)
    p.m[:] = RHO_W * depth * dx ** d
    p.rho0[:] = RHO_W * depth
    p.rho[:] = p.rho0
    p.h0[:] = 1.3 * dx
    p.h[:] = p.h0
    p.h_cap[:] = 25.0 * p.h0
    p.conc[0] = rng.uniform(0.0, 1.0, n)
    lo = pos.min(axis=0) - 4.0 * dx if d == 2 else [pos.min() - 4.0 * dx]
    hi = pos.max(axis=0) + 4.0 * dx if d == 2 else [pos.max() + 4.0 * dx]
    cw = 2.6 * dx
    shape = np.ceil((np.asarray(hi) - np.asarray(lo)) / cw).astype(int) + 1
    cells = make_cells(lo, cw, shape, n)
    return p, sc, cells, n


def _solve(p, sc, cells, n, d, parts=None):
    """Density and forces; ``parts``: the blocks of the pair-force loop (default: one per
    thread of numba's pool)."""
    if parts is not None:
        sc = sc._replace(acc_t=np.zeros((parts,) + sc.acc.shape), drho_t=np.zeros((parts, n)))
        cells = cells._replace(blocks=np.zeros(parts + 1, np.int64))
    s = lattice_sum(1.3, d)
    build_cells(p.x, n, cells)
    gather_sorted(n, cells.order, p.x, sc.xs)
    gather_sorted(n, cells.order, p.m, sc.ms)
    summation_density(n, n, p, sc, cells, 1e-12, 50, s)
    cell_max_h(n, p.h, cells)
    gather_pair_fields(n, n, cells.order, p, sc, G, RHO_W, False, 1.0)
    internal_acceleration(n, n, p, sc, cells, G, RHO_W, 0.01, True, 0)
    return s


def _pairs(x, d):
    sep = x[:, None] - x[None, :] if d == 1 else x[:, None, :] - x[None, :, :]
    r = np.abs(sep) if d == 1 else np.linalg.norm(sep, axis=-1)
    return sep, r


@pytest.mark.parametrize("d", [1, 2])
def test_density_meets_the_summation_with_variable_h(d):
    p, sc, cells, n = _scene(d)
    s = _solve(p, sc, cells, n, d)
    _, r = _pairs(p.x, d)
    h = p.h
    np.testing.assert_allclose(h, p.h0 * (p.rho0 / p.rho) ** (1.0 / d), rtol=1e-12)
    rho_sum = (p.m[None, :] * W(r, h[:, None], d)).sum(axis=1) / s
    np.testing.assert_allclose(p.rho, rho_sum, rtol=1e-10)
    beta = -(p.m[None, :] * r * dWdr(r, h[:, None], d)).sum(axis=1) / s / (d * p.rho)
    # beta is the sum at the last Newton iterate, which the accepted rho differs from by a
    # relative step d with d^2 <= tol / 100 (density.py): 1e-7 for tol = 1e-12
    np.testing.assert_allclose(p.beta, beta, rtol=1e-6)
    assert np.ptp(h) > 0.05 * h.mean()        # h really varies


@pytest.mark.parametrize("d,parts", [(1, None), (2, None), (1, 5), (2, 1), (2, 7)])
def test_acceleration_equals_the_variational_formula_and_conserves_momentum(d, parts):
    """Each pair is computed once and added to both sides (in blocks of the slots): the sum
    is still the formula's, for any number of blocks."""
    p, sc, cells, n = _scene(d)
    _solve(p, sc, cells, n, d, parts)
    sep, r = _pairs(p.x, d)
    h, rho, beta, m, v = p.h, p.rho, p.beta, p.m, p.v
    with np.errstate(invalid="ignore", divide="ignore"):
        e = np.where(r > 0, 1.0, 0.0)[..., None] * sep.reshape(n, n, -1) / np.where(r > 0, r, 1.0)[..., None]
    dwi = dWdr(r, h[:, None], d)
    dwj = dWdr(r, h[None, :], d)
    gp = G / (2.0 * RHO_W)
    f = gp * (dwi / beta[:, None] + dwj / beta[None, :])
    vij = (v[:, None] - v[None, :]).reshape(n, n, -1)
    vdotx = (vij * sep.reshape(n, n, -1)).sum(-1)
    c = np.sqrt(G * rho / RHO_W)
    eta = 0.01
    pi = np.where(vdotx < 0.0, -(c[:, None] + c[None, :]) * vdotx
                  / ((rho[:, None] + rho[None, :]) * np.sqrt(r * r + eta * eta)), 0.0)
    f = f + pi * 0.5 * (dwi + dwj)
    acc = -(m[None, :, None] * f[..., None] * e).sum(axis=1)
    got = p.x * 0 + sc.acc
    np.testing.assert_allclose(got.reshape(n, -1), acc, atol=1e-10 * np.abs(acc).max())
    total = (m[:, None] * got.reshape(n, -1)).sum(axis=0)
    assert np.all(np.abs(total) <= 1e-12 * (m[:, None] * np.abs(acc)).sum())


@pytest.mark.parametrize("d", [1, 2])
def test_diffusion_rate_equals_the_formula_and_conserves_solute(d):
    p, sc, cells, n = _scene(d)
    _solve(p, sc, cells, n, d)
    du = 2.0
    dcdt = np.zeros(n)
    diffusion_rate(n, p, cells, p.conc[0], du, dcdt)
    _, r = _pairs(p.x, d)
    h, rho, m, c = p.h, p.rho, p.m, p.conc[0]
    hij = 0.5 * (h[:, None] + h[None, :])
    k = rho * du
    f = r * dWdr(r, hij, d) / (r * r + (0.01 * hij) ** 2)
    ref = (m[None, :] / (rho[:, None] * rho[None, :]) * 4.0 * k[:, None] * k[None, :]
           / (k[:, None] + k[None, :]) * (c[:, None] - c[None, :]) * f).sum(axis=1)
    np.testing.assert_allclose(dcdt, ref, atol=1e-12 * np.abs(ref).max())
    assert abs(np.dot(m, dcdt)) <= 1e-12 * np.dot(m, np.abs(dcdt))


def test_plane_lattice_sum_makes_uniform_water_exact():
    """On a uniform square lattice the normalised summation returns the declared depth and,
    away from the edges (where truncated sums change h within about 2 h of the edge, and
    those particles reach a further 2 h), the pressure forces cancel."""
    p, sc, cells, n = _scene(2, n_side=20, seed=0)
    p.x[:] = np.round(p.x - 0.5) + 0.5          # back onto the lattice
    p.rho0[:] = RHO_W * 0.7
    p.m[:] = p.rho0
    p.rho[:] = p.rho0
    p.v[:] = 0.0                                # still water: no viscosity
    _solve(p, sc, cells, n, 2)
    np.testing.assert_allclose(p.rho[np.all((p.x > 3.0) & (p.x < 17.0), axis=1)], RHO_W * 0.7,
                               rtol=1e-12)
    inner = np.all((p.x > 7.0) & (p.x < 13.0), axis=1)
    np.testing.assert_allclose(np.linalg.norm(sc.acc[inner], axis=1), 0.0, atol=1e-9)


@pytest.mark.parametrize("d, seed, n, sigma", [(1, 3, 300, 0.8), (2, 3, 300, 0.8),
                                                (1, 4, 12, 1.5), (2, 5, 20, 1.5),
                                                (1, 6, 2000, 0.3), (2, 7, 3000, 0.3)])
def test_reach_of_each_cell_is_the_largest_h_whose_box_covers_it(d, seed, n, sigma):
    """``cell_max_h``: reach[c] is the largest h_j over the particles whose box of cells,
    k(h_j) = ceil(2 h_j / cw) + 1 cells each way of their own cell, holds c (in a plane
    spread by rows, then columns): against the direct sum over particles, for sparse and
    dense cells and narrow and wide spreads of h (the spread's queue keeps and retires
    cells by value and reach)."""
    rng = np.random.default_rng(seed)
    cw = 0.5
    shape = (40,) if d == 1 else (23, 17)
    pos = rng.uniform(0.0, cw * np.array(shape), (n, len(shape)))
    x = pos[:, 0].copy() if d == 1 else pos
    h = rng.lognormal(-1.5, sigma, n)
    cells = make_cells([0.0] * len(shape), cw, shape, n)
    build_cells(x, n, cells)
    cell_max_h(n, h, cells)
    idx = np.floor(pos / cw).astype(int)
    want = np.zeros(shape[::-1])                     # (ny, nx): cells numbered x fastest
    for j in range(n):
        k = int(np.ceil(2.0 * h[j] / cw)) + 1
        box = tuple(slice(max(0, idx[j, a] - k), idx[j, a] + k + 1) for a in range(len(shape)))[::-1]
        want[box] = np.maximum(want[box], h[j])
    np.testing.assert_array_equal(cells.reach, want.ravel())

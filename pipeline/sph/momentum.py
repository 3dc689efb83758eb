"""Internal force of the variational SWE-SPH momentum equation (paper eqs. 11-15,
MODEL.md section 3) with the Ata-Soulaimani artificial viscosity, or in its place the
Riemann-solver pair dissipation of ``riemann`` (``numerics.dissipation``).

With p = rho_w g d^2 / 2 the pressure term collapses to

    dv_i/dt = - sum_j m_j [ g/(2 rho_w) (grad_i W(x_ij, h_i)/beta_i + grad_i W(x_ij, h_j)/beta_j)
                            + Pi_ij grad_i Wbar_ij ]

    Pi_ij = - c_ij (v_ij . x_ij) / (rho_ij sqrt(|x_ij|^2 + eta^2))   if v_ij . x_ij < 0, else 0
    c_ij = (sqrt(g d_i) + sqrt(g d_j))/2,  rho_ij = (rho_i + rho_j)/2,  eta = 0.01 dx0

Wbar_ij is the mean of the kernels at h_i and h_j; the pressure sum is divided by the lattice
sum S as the density is (``gather_pair_fields``). Bed slope and friction are separate terms.
``dissipation`` selects Pi_ij: ``NO_DISSIPATION``, ``VISCOSITY`` (the above) or ``RIEMANN``
(``riemann.riemann_pi`` of the limited midpoint jump, in compression).
"""
import math

import numpy as np
from numba import njit, prange

from .geometry import add_to_part, axpy, dim, distance, dot, gradient_norm, point, row_cells
from .geometry import row_range, separation, store, sum_parts, unit, zero
from .bed import BED_CORRECTED, BED_POINT, moment_add, moment_add_part, moment_sum_parts
from .bed import moment_to_part, moment_zero, solve_moment
from .kernels import FAST, dw_shape
from .neighbours import CellGrid
from .riemann import midpoint_jump, riemann_pi, slope_along, velocity_slopes

#: ``dissipation`` of ``internal_acceleration`` (a bool True/False reads as VISCOSITY/none)
NO_DISSIPATION = 0
VISCOSITY = 1
RIEMANN = 2

# Parallel kernels take their bundles' arrays one field per statement before the loop: a
# parallel loop loses its writes to arrays taken from a named tuple in one tuple
# assignment (numba 0.68).


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def gather_pair_fields(n, n_all, order, p, sc, g, rho_w, pair_bed, lattice_sum):
    """The fields of the pair loop in cell order (x and m are gathered already), with the
    per-particle factors 1/h, g/(2 rho_w beta S) and the wave speed sqrt(g d) (ghosts
    included), so the loop does no division or square root per particle; and which slots
    hold fluid particles (not a wall ghost, ``>= n``, a buffer or an inactive one).
    S = ``lattice_sum`` (``kernels.lattice_sum``) divides the pressure as it divides the
    density (``density``): the depth is the kernel sum over S, so the force that is the
    gradient of that depth's energy, sum_i m_i g rho_i / (2 rho_w), is the raw pair
    force over S. With the raw force long waves ran at sqrt(S g d), 0.17 % fast at
    h = 1.3 dx on a line (``compare.dispersion``: c / sqrt(g d) -> 1 as k -> 0 with S).
    The continuity rate (``sc.drho`` via ``pcs``) is then that of the depth over S too.
    With ``pair_bed`` (a pair form of the bed term), the free surface b + d (``sc.etas``: a
    wall ghost takes the bed of the particle it mirrors) and the volume times rho_w,
    m rho_w / rho (``sc.vols``), so the pairs do no division for them either (and the
    gather none for them without: its divisions are most of its time)."""
    gp = g / (2.0 * rho_w * lattice_sum)
    g_rw = g / rho_w
    inv_rw = 1.0 / rho_w
    v = p.v
    b = p.b
    h = p.h
    beta = p.beta
    src = sc.src
    etas = sc.etas
    vols = sc.vols
    ms = sc.ms
    rho = p.rho
    kind = p.kind
    vs = sc.vs
    rhos = sc.rhos
    ihs = sc.ihs
    pcs = sc.pcs
    css = sc.css
    fluid_s = sc.fluid_s
    for idx in prange(n_all):
        j = order[idx]
        vs[idx] = v[j]
        r = rho[j]
        rhos[idx] = r
        ihs[idx] = 1.0 / h[j]
        pcs[idx] = gp / beta[j]
        css[idx] = math.sqrt(g_rw * r)
        if pair_bed:
            etas[idx] = (b[j] if j < n else b[src[j]]) + r * inv_rw
            vols[idx] = ms[idx] / r * rho_w
        fluid_s[idx] = j < n and kind[j] == 0


#: iterations of the block loop per block (all but the first of each are empty): numba's
#: default split of a parallel range (equal parts, one per thread) and the chunks of
#: ``simulation.run.PARALLEL_CHUNK`` iterations both hand out whole blocks
BLOCK_STRIDE = 256


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _work(dm, m, rho, inv_h):
    """Estimated neighbour count of a slot, (2 h)^d_m rho / m up to a constant (0 for an
    inactive one): a split daughter has several times a lattice particle's."""
    if m <= 0.0:
        return 0.0
    hd = 1.0 / inv_h
    return (hd * hd if dm == 2 else hd) * rho / m


@njit(cache=True, nogil=True, error_model="numpy")
def pair_blocks(n_all, nb, x, ms, rhos, ihs, bounds):
    """Cut slots ``0..n_all-1`` (cell order) into ``nb`` consecutive blocks of about equal
    work (``_work``): ``bounds[b]..bounds[b+1]``. One block is all the slots (12 us a step
    saved on 5b at dx = 0.25 m, a fortieth of its one-thread step)."""
    if nb == 1:
        bounds[0] = 0
        bounds[1] = n_all
        return
    dm = dim(x)
    total = 0.0
    for ii in range(n_all):
        total += _work(dm, ms[ii], rhos[ii], ihs[ii])
    bounds[0] = 0
    b = 1
    acc = 0.0
    for ii in range(n_all):
        while b < nb and acc >= total * b / nb:
            bounds[b] = ii
            b += 1
        acc += _work(dm, ms[ii], rhos[ii], ihs[ii])
    while b <= nb:
        bounds[b] = n_all
        b += 1


@njit(cache=True, nogil=True, error_model="numpy", parallel=True, fastmath=FAST)
def internal_acceleration(n, n_all, p, sc, cells, g, rho_w, eta, dissipation, bed_form):
    """Write the pressure (+ dissipation: ``NO_DISSIPATION``, ``VISCOSITY``, ``RIEMANN``)
    acceleration of fluid particles 0..n-1 into ``sc.acc`` (0 for the others).

    With a pair form of the bed (``bed_form``, ``sph.bed``: ``BED_SURFACE`` or
    ``BED_CORRECTED``; ``BED_POINT`` leaves the bed to ``bed.add_bed_slope``) the same pairs
    give, for every fluid particle (``p.b`` must be the bed at the particles),
    pressure + bed = A_i = -g sum_j V_j (eta_j - eta_i) K_ij in place of the pressure sum,
    divided by the pair moment M_i = sum_j V_j K_ij (x) (x_j - x_i) for the corrected form.
    With s_ij = g V_j K_ij . e_ij (K_ij symmetric, e_ji = -e_ij) the pair adds
    -s_ij (eta_j - eta_i) e_ij to A_i and -s_ji (eta_j - eta_i) e_ij to A_j, and
    -s_ij / g e (x) d to M_i, -s_ji / g e (x) d to M_j: each particle's sums come out of the
    one pass (``sc.bed_t``, ``sc.mom_t`` in parts like ``sc.acc_t``).

    Each pair is computed once (the pair force is antisymmetric: f_ij below is symmetric in
    i and j). The slots in cell order are cut into ``nb`` blocks of about equal work
    (``pair_blocks``); a block pairs each of its slots with the slots after it and adds
    the pair to both sides in its own part of ``sc.acc_t`` / ``sc.drho_t``; the parts are
    then summed in block order. Which thread runs a block does not matter, so a run is
    reproducible bit for bit at a given thread count (and differs between thread counts by
    the order of the sums only). Ghosts and buffer particles act on fluid particles and
    receive nothing. The same loop gives the grad-h continuity equation
    D rho_i / Dt = (1 / beta_i) sum_j m_j v_ij . grad_i W(x_ij, h_i) into ``sc.drho``: it
    only predicts the density of the next step, the Newton-Raphson starting guess.
    """
    mode = np.int64(dissipation)
    av = 1.0 if mode == VISCOSITY else 0.0
    riemann = mode == RIEMANN
    inv_gp = 2.0 * rho_w / g           # pc = g / (2 rho_w beta S): drho is the rate of rho = sum / S
    eta2 = eta * eta
    x = p.x
    dm = dim(x)
    acc = sc.acc
    drho = sc.drho
    acc_t = sc.acc_t
    drho_t = sc.drho_t
    xs = sc.xs
    vs = sc.vs
    ms = sc.ms
    ihs = sc.ihs
    pcs = sc.pcs
    css = sc.css
    rhos = sc.rhos
    fluid_s = sc.fluid_s
    order = cells.order
    start = cells.start
    count = cells.count
    reach = cells.reach
    cell_of = cells.cell_of
    lo = cells.grid.lo
    cw = cells.grid.cw
    shape = cells.grid.shape
    bounds = cells.blocks
    nb = min(acc_t.shape[0], bounds.shape[0] - 1)
    pair_blocks(n_all, nb, x, ms, rhos, ihs, bounds)
    # the Riemann states' slopes: one pass over the neighbours before the pairs (cell order)
    slopes = sc.slopes
    if riemann:
        velocity_slopes(n_all, p.capped, sc, cells, slopes)
    form = np.int64(bed_form)
    pair_bed = form != BED_POINT
    corrected = form == BED_CORRECTED
    bed_t = sc.bed_t
    mom_t = sc.mom_t
    etas = sc.etas
    vols = sc.vols
    inv_g = 1.0 / g
    for it in prange(nb * BLOCK_STRIDE):
        if it % BLOCK_STRIDE != 0:
            continue
        b = it // BLOCK_STRIDE
        b_lo = bounds[b]
        acc_t[b, b_lo:n_all] = 0.0          # a block adds only to the slots from its first on
        drho_t[b, b_lo:n_all] = 0.0
        if pair_bed:
            bed_t[b, b_lo:n_all] = 0.0
            mom_t[b, b_lo:n_all] = 0.0
        for ii in range(b_lo, bounds[b + 1]):
            mi = ms[ii]
            if mi == 0.0:
                continue
            fi = fluid_s[ii]
            grid = CellGrid(lo, cw, shape)
            pi = point(xs, ii)
            inv_hi = ihs[ii]
            ai = gradient_norm(x, inv_hi)       # dW/dr(r, h) = a_d(h) / h dw_shape(r / h)
            pci = pcs[ii]
            vi = point(vs, ii)
            rhoi = rhos[ii]
            csi = css[ii]
            a = zero(x)
            dr = 0.0
            si = pair_bed and fi                # i takes the pair form of the bed
            etai = etas[ii]
            vol_i = vols[ii]                    # V_i rho_w: s_ji = vol_i f_p
            ab = zero(x)                        # A_i
            mom = moment_zero(x)                # M_i
            radius = 2.0 * max(1.0 / inv_hi, reach[cell_of[order[ii]]])
            r0, r1 = row_range(grid, pi, radius)
            for row in range(r0, r1 + 1):
                c0, c1 = row_cells(grid, pi, radius, row)
                # the cells of a row are consecutive in cell order: the slots after ii
                for jj in range(max(start[c0], ii + 1), start[c1] + count[c1]):
                    fj = fluid_s[jj]
                    if not (fi or fj):
                        continue
                    d = separation(pi, point(xs, jj))
                    ihj = ihs[jj]
                    # out of reach of both supports: decided on r^2, before the square root
                    r2 = dot(d, d)
                    ih_min = min(inv_hi, ihj)
                    if r2 * ih_min * ih_min >= 4.0 or r2 == 0.0:
                        continue
                    r = distance(d)
                    e = unit(d, r)
                    dwi = dw_shape(r * inv_hi) * ai
                    dwj = dw_shape(r * ihj) * gradient_norm(x, ihj)
                    vij = separation(vi, point(vs, jj))
                    fp = dwi * pci + dwj * pcs[jj]  # g K_ij . e / rho_w: the pressure
                    f = fp
                    vdotx = dot(vij, d)
                    ve = dot(vij, e)
                    if riemann:
                        jump = midpoint_jump(ve, r * slope_along(slopes, ii, e),
                                             r * slope_along(slopes, jj, e))
                        f += riemann_pi(csi, css[jj], rhoi, rhos[jj], jump) * 0.5 * (dwi + dwj)
                    elif vdotx < 0.0 or dm == 2:
                        # in a plane without a branch (min(v.x, 0): in expansion this adds 0),
                        # whose sign there is a coin toss the predictor loses (case 6's pair
                        # loop 4-6 % faster); on a line the sign is predictable and the
                        # branch 5 % faster (5b)
                        pi_ij = -av * (csi + css[jj]) * min(vdotx, 0.0) / (
                            (rhoi + rhos[jj]) * math.sqrt(r2 + eta2))
                        f += pi_ij * 0.5 * (dwi + dwj)
                    mj = ms[jj]
                    f_i = f                     # the pair's factor on i and on j: without
                    f_j = f                     # the pressure where it goes to A instead
                    if pair_bed and (si or fj):
                        deta = etas[jj] - etai
                        if si:
                            f_i = f - fp
                            s_ij = vols[jj] * fp
                            ab = axpy(ab, -s_ij * deta, e)
                            if corrected:
                                mom = moment_add(mom, -s_ij * inv_g, e, d)
                        if fj:
                            f_j = f - fp
                            s_ji = vol_i * fp
                            add_to_part(bed_t, b, jj, -s_ji * deta, e)
                            if corrected:
                                moment_add_part(mom_t, b, jj, -s_ji * inv_g, e, d)
                    a = axpy(a, -mj * f_i, e)
                    dr += mj * ve * dwi
                    if fj:                      # Newton's third law: -f on j, along -e
                        add_to_part(acc_t, b, jj, mi * f_j, e)
                        drho_t[b, jj] += mi * ve * dwj
            if fi:
                add_to_part(acc_t, b, ii, 1.0, a)
                drho_t[b, ii] += dr
            if si:
                add_to_part(bed_t, b, ii, 1.0, ab)
                if corrected:
                    moment_to_part(mom_t, b, ii, mom)
    for ii in prange(n_all):
        i = order[ii]
        if i >= n:
            continue
        if fluid_s[ii]:
            b_hi = 1                            # the blocks that start at or before ii
            while b_hi < nb and bounds[b_hi] <= ii:
                b_hi += 1
            a = sum_parts(acc_t, 0, b_hi, ii)
            if pair_bed:                        # + A_i, or M_i^-1 A_i
                ab = sum_parts(bed_t, 0, b_hi, ii)
                if corrected:
                    ab = solve_moment(moment_sum_parts(x, mom_t, 0, b_hi, ii), ab)
                a = axpy(a, 1.0, ab)
            store(acc, i, a)
            drho[i] = sum_parts(drho_t, 0, b_hi, ii) * pcs[ii] * inv_gp
        else:
            store(acc, i, zero(x))
            drho[i] = 0.0

"""Open sections across the domain at x = x_o (paper eqs. 35-37, after Vacondio et al. 2012;
MODEL.md section 7): a point of a line, a straight section across the width of a plane.

The inner state at a section is the Shepard-normalised SPH average of the fluid particles
near it, K_o = sum_f V_f K_f w(|x_f - x_o| / h_o) / sum_f V_f w(|x_f - x_o| / h_o), over
the distance to the section (across the whole section in a plane: the state is one per
section, and the velocity is its normal (x) component).
"""
from numba import njit

from .geometry import along_x, set_along_x, smoothing_length
from .kernels import w_shape


@njit(cache=True, nogil=True, error_model="numpy")
def section_average(n, p, x_o, h_o):
    """(depth * rho_w, velocity, sum V W) averaged over fluid particles within 2 h_o of x_o."""
    sw = 0.0
    sd = 0.0
    su = 0.0
    for i in range(n):
        if p.kind[i] != 0:
            continue
        r = abs(along_x(p.x, i) - x_o)
        if r >= 2.0 * h_o:
            continue
        wv = p.m[i] / p.rho[i] * w_shape(r / h_o) / h_o
        sw += wv
        sd += wv * p.rho[i]
        su += wv * along_x(p.v, i)
    if sw == 0.0:
        return 0.0, 0.0, 0.0
    return sd / sw, su / sw, sw


@njit(cache=True, nogil=True, error_model="numpy")
def set_buffer_state(n, p, code, v_b, rho_b):
    """Buffer particles of section ``code`` move with the boundary velocity (normal to the
    section) and carry the boundary depth: v = v_B, rho = rho_w d_B,
    h = h0 (rho0 / rho)^(1/d_m), beta = 1."""
    for i in range(n):
        if p.kind[i] == code:
            set_along_x(p.v, i, v_b)
            p.rho[i] = rho_b
            p.h[i] = smoothing_length(p.x, p.h0[i], p.rho0[i], rho_b)
            p.beta[i] = 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def find_crossings(n, p, x_s, n_in, code, zone, gone, entered, past):
    """Indices of fluid particles outside the section (``gone``), of this section's buffer
    particles inside the domain (``entered``) and beyond the buffer zone (``past``).
    Returns the three counts (the arrays are preallocated and reused)."""
    ng = 0
    ne = 0
    npast = 0
    for i in range(n):
        k = p.kind[i]
        rel = (along_x(p.x, i) - x_s) * n_in
        if k == 0:
            if rel < 0.0 and ng < gone.shape[0]:
                gone[ng] = i
                ng += 1
        elif k == code:
            if rel >= 0.0 and ne < entered.shape[0]:
                entered[ne] = i
                ne += 1
            elif rel < -zone and npast < past.shape[0]:
                past[npast] = i
                npast += 1
    return ng, ne, npast


@njit(cache=True, nogil=True, error_model="numpy")
def set_buffer_conc(n, p, code, c_b):
    """Inflow buffer particles carry the boundary concentrations c_b (one per tracer)."""
    for i in range(n):
        if p.kind[i] == code:
            for k in range(p.conc.shape[0]):
                p.conc[k, i] = c_b[k]

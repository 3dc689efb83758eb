"""Open boundaries (paper eqs. 35-37, after Vacondio et al. 2012; MODEL.md section 7).

The inner state at a section x_o is the Shepard-normalised SPH average of the fluid
particles near it, K_o = sum_f V_f K_f W(x_o - x_f, h_o) / sum_f V_f W(x_o - x_f, h_o).
"""
from numba import njit

from .kernels import w_shape


@njit(cache=True, nogil=True)
def section_average(n, kind, x, v, m, rho, x_o, h_o):
    """(depth * rho_w, velocity, sum V W) averaged over fluid particles within 2 h_o of x_o."""
    sw = 0.0
    sd = 0.0
    su = 0.0
    for i in range(n):
        if kind[i] != 0:
            continue
        r = abs(x[i] - x_o)
        if r >= 2.0 * h_o:
            continue
        wv = m[i] / rho[i] * w_shape(r / h_o) / h_o
        sw += wv
        sd += wv * rho[i]
        su += wv * v[i]
    if sw == 0.0:
        return 0.0, 0.0, 0.0
    return sd / sw, su / sw, sw


@njit(cache=True, nogil=True)
def set_buffer_state(n, kind, code, v, rho, h, beta, h0, rho0, v_b, rho_b):
    """Buffer particles of section ``code`` move with the boundary velocity and carry the
    boundary depth: v = v_B, rho = rho_w d_B, h = h0 rho0 / rho, beta = 1."""
    for i in range(n):
        if kind[i] == code:
            v[i] = v_b
            rho[i] = rho_b
            h[i] = h0[i] * rho0[i] / rho_b
            beta[i] = 1.0

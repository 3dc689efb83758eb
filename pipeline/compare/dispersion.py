"""Linear dispersion of the SPH shallow-water equations on a uniform lattice: the speed
c(k) at which the model carries small waves of wavenumber k, against sqrt(g d).

The model is variational (MODEL.md section 3): the particles move in the potential

    V = sum_i m_i g rho_i / (2 rho_w),     rho_i = sum_j m_j W(x_ij, h_i) / S,
    h_i = h0 (rho0 / rho_i)^(1/d_m),       h0 = h_factor dx

(the summation density of ``sph.density``, S its lattice sum ``kernels.lattice_sum``; the
pair force is -grad V, ``sph.momentum``). On a periodic lattice a plane wave of
displacement xi_j = eps cos(k . x_j) k / |k| (longitudinal) changes V by
eps^2 / 2 s^T K s, so

    omega^2 = V''(0) / (m sum_j cos^2(k . x_j)),    c(k) = omega / |k|.

V'' is the central difference of V at eps = +-1e-3 dx, each state's densities solved by
Newton-Raphson to round-off as in ``sph.density``.

With a fixed h every wave would run slower than sqrt(g d): c / sqrt(g d) tends to
sqrt(W^(k h)) = (sin(k h / 2) / (k h / 2))^2 as the lattice refines (W^ the kernel's
Fourier transform; ``fixed_h``). The variable h of the model (h ~ 1 / rho) stiffens
waves of k h ~ 0.3-1.5 above it: at the paper's h = 1.3 dx on a line, waves of k dx
0.3-1.1 run 1-4 % faster than sqrt(g d), so the short waves a rarefaction head or a bore
sheds outrun it and stand ahead of it as a precursor (5b at dx = 1 m, t = 50 s: +0.8 % of
depth over 20 m ahead of the rarefaction head, a third of its domain-mean depth error). At
h = 1.0 dx on a line no wave is faster than sqrt(g d). In a plane the square lattice is
anisotropic: at h = 1.3 dx long waves run 0.8 % fast along a lattice axis and 1.8 % along
its diagonal (at the plane's default 1.2 dx, 1.8 % and 1.1 %). Artificial viscosity, acting in compression only, is not part of the linear
analysis, nor is the pair form of the bed term, which replaces the pressure where a scene
has a bed (``tests/test_dispersion.py`` checks the analysis against the solver's own
standing waves, flat bed, viscosity off).
"""
import math

import numpy as np
from numba import njit

from ..sph.kernels import dw_shape, lattice_sum, w_shape

#: kernel normalisation a_d h^d of the cubic spline in a plane (``sph.kernels``)
_A2D = 15.0 / (7.0 * math.pi)
#: the displacement amplitude of the central difference (in dx)
EPS = 1e-3


@njit(cache=True, nogil=True)
def _density_sum(x, y, lx, ly, dm, h0, s_norm, fixed_h):
    """sum_i rho_i / rho0 of the particles at (x, y) on a periodic box lx by ly (ly unused
    on a line), unit spacing and mass (rho0 = 1), each rho_i solved with its own
    h_i = h0 (1 / rho_i)^(1/d_m) by Newton-Raphson (``sph.density``'s iteration, to
    round-off); with ``fixed_h`` the plain sum at h0."""
    n = x.shape[0]
    total = 0.0
    for i in range(n):
        rho = 1.0
        for _ in range(60):
            h = h0 if fixed_h else h0 * rho ** (-1.0 / dm)
            s = 0.0
            sr = 0.0
            for j in range(n):
                ddx = x[i] - x[j]
                ddx -= lx * np.rint(ddx / lx)
                r2 = ddx * ddx
                if dm == 2:
                    ddy = y[i] - y[j]
                    ddy -= ly * np.rint(ddy / ly)
                    r2 += ddy * ddy
                if r2 >= 4.0 * h * h:
                    continue
                r = math.sqrt(r2)
                q = r / h
                s += w_shape(q)
                sr += r * dw_shape(q)
            a = (1.0 / h if dm == 1 else _A2D / (h * h)) / s_norm
            s *= a
            sr *= a / h
            beta = -sr / (dm * rho)
            new = s if fixed_h else rho - (rho - s) / (1.0 - s / rho + beta)
            done = fixed_h or abs(new - rho) <= 4e-16 * rho
            rho = new
            if done:
                break
        total += rho
    return total


def _lattice(dim, nx, ny):
    if dim == 1:
        return np.arange(nx) + 0.5, np.zeros(nx)
    gx, gy = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5)
    return gx.ravel(), gy.ravel()


def phase_speed(h_factor, mode, n_cells=64, dim=1, direction=(1, 0), rows=None,
                fixed_h=False):
    """c(k) / sqrt(g d) of the longitudinal plane wave of lattice mode ``mode`` on a
    periodic lattice of ``n_cells`` spacings along x (k dx = 2 pi mode / n_cells along
    ``direction`` = (1, 0) or (1, 1) in a plane; the plane has ``rows`` rows, default
    ``n_cells`` for the diagonal and 8 along x, enough for a support of 2 h < 4 dx).
    ``fixed_h``: h = h_factor dx whatever the density (not the model; the comparison).
    Returns ``(k dx, c / sqrt(g d))``."""
    if dim not in (1, 2):
        raise ValueError(f"phase_speed: dim must be 1 or 2, got {dim}")
    if not 0 < mode < n_cells:
        raise ValueError(f"phase_speed: mode must be in 1..{n_cells - 1}, got {mode}")
    if not 0.5 <= h_factor <= 3.0:
        raise ValueError(f"phase_speed: h_factor must be in [0.5, 3], got {h_factor}")
    diagonal = dim == 2 and tuple(direction) == (1, 1)
    if dim == 2 and not diagonal and tuple(direction) != (1, 0):
        raise ValueError(f"phase_speed: direction must be (1, 0) or (1, 1), got {direction}")
    ny = 1 if dim == 1 else (rows or (n_cells if diagonal else 8))
    x0, y0 = _lattice(dim, n_cells, ny)
    kx = 2.0 * math.pi * mode / n_cells
    ky = kx if diagonal else 0.0
    k = math.hypot(kx, ky)
    phase = np.cos(kx * x0 + ky * y0)
    ex, ey = kx / k, ky / k
    s_norm = lattice_sum(h_factor, dim)

    def v(eps):                       # V / (m g / (2 rho_w)) of the displaced lattice
        return _density_sum(x0 + eps * ex * phase, y0 + eps * ey * phase, float(n_cells),
                            float(ny), dim, float(h_factor), s_norm, bool(fixed_h))

    v2 = (v(EPS) + v(-EPS) - 2.0 * v(0.0)) / EPS ** 2
    omega2 = 0.5 * v2 / float(phase @ phase)       # g / rho_w = rho0 = m = dx = 1
    return k, math.sqrt(max(omega2, 0.0)) / k


def dispersion_curve(h_factor, dim=1, n_cells=64, direction=(1, 0), modes=None,
                     fixed_h=False):
    """``(k dx, c / sqrt(g d))`` arrays over lattice modes (default 1 .. n_cells / 2 - 1,
    short of the lattice's shortest wave along the direction, k dx = pi, which the
    symmetric pair force cannot restore)."""
    modes = range(1, n_cells // 2) if modes is None else modes
    kc = [phase_speed(h_factor, int(m), n_cells, dim, direction, fixed_h=fixed_h)
          for m in modes]
    return np.array([a for a, _ in kc]), np.array([b for _, b in kc])


def fastest_wave(h_factor, dim=1, n_cells=64, direction=(1, 0)):
    """``(k dx, c / sqrt(g d))`` of the fastest wave over the modes of
    :func:`dispersion_curve`: above 1 where the lattice carries waves faster than
    sqrt(g d)."""
    k, c = dispersion_curve(h_factor, dim, n_cells, direction)
    i = int(np.argmax(c))
    return float(k[i]), float(c[i])


def standing_wave_scene(h_factor, mode, n_cells=64, dim=1, cfl=0.05, periods=3.0,
                        amplitude=1e-4, g=9.81):
    """A closed basin of ``n_cells`` spacings (dx = 1 m, 1 m deep, flat and frictionless,
    walls; in a plane 4 m wide) with the velocity ``amplitude`` sin(k x), k = pi mode / L:
    the standing wave of lattice mode ``mode`` of the periodic lattice of 2 n_cells (the
    wall images continue the lattice and the odd velocity). Viscosity off, output every
    0.1 s for ``periods`` periods at sqrt(g d). Returns ``(scene dict, k)``."""
    length = float(n_cells)
    k = math.pi * mode / length
    period = 2.0 * math.pi / (k * math.sqrt(g))
    times = [round(0.1 * i, 10) for i in range(1, int(periods * period / 0.1) + 1)]
    domain = {"x": [0.0, length]}
    domain.update({"y": [0.0, 4.0]} if dim == 2 else {"left": "wall", "right": "wall"})
    scene = {"name": f"standing_wave_{dim}d_mode{mode}", "domain": domain,
             "physics": {"g": g},
             "water": [{"x": [0.0, length], "depth": 1.0,
                        "velocity": f"{amplitude!r}*sin({k!r}*x)"}],
             "numerics": {"dx": 1.0, "h_factor": float(h_factor), "cfl": float(cfl),
                          "artificial_viscosity": False},
             "output": {"times": times, "grid_dx": 1.0}}
    return scene, k


def standing_wave_speed(h_factor, mode, n_cells=64, dim=1, cfl=0.05, periods=3.0):
    """``(k dx, c / sqrt(g d))`` of the solver's own standing wave
    (:func:`standing_wave_scene`): the period from the zero crossings of the velocity's
    projection on sin(k x) over the run, c = 2 pi / (k period)."""
    from ..runner import run_scene
    from ..scenario import Scene

    d, k = standing_wave_scene(h_factor, mode, n_cells, dim, cfl, periods)
    scene = Scene.model_validate(d)
    r = run_scene(scene)
    amp = []
    for x, u in zip(r.particles["x"], r.particles["u"]):
        xs = x if x.ndim == 1 else x[:, 0]
        s = np.sin(k * xs)
        amp.append(float(u @ s) / float(s @ s))
    a, t = np.array(amp), np.array(r.times)
    z = np.nonzero(np.sign(a[1:]) != np.sign(a[:-1]))[0]
    if z.size < 3:
        raise RuntimeError(f"standing wave: {z.size} zero crossings in {t[-1]:g} s")
    tz = t[z] - a[z] * (t[z + 1] - t[z]) / (a[z + 1] - a[z])
    period = 2.0 * (tz[-1] - tz[0]) / (z.size - 1)
    g = scene.physics.g
    return k, 2.0 * math.pi / (k * period) / math.sqrt(g)


def cfl_limit(h_factor, dim=1, n_cells=64, direction=(1, 0)):
    """The largest CFL number at which leap-frog keeps every lattice wave of still water
    bounded: a mode of frequency omega is stable for omega dt <= 2, and the model's step
    is dt = CFL h / sqrt(g d) (MODEL.md eq. 34 with v = 0), so
    CFL_max = 2 / (h_factor max_k (k dx c(k) / sqrt(g d))). A linear bound: flow
    (|v| in the step's denominator), varying h and the viscosity move it."""
    k, c = dispersion_curve(h_factor, dim, n_cells, direction)
    return 2.0 / (float(h_factor) * float(np.max(k * c)))

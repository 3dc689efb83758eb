"""Dynamic relaxation of the initial particles before t = 0 (``numerics.relax_time``).

The particles move under the initial forces and all velocities are reset to zero whenever
the kinetic energy passes a peak (kinetic damping, Cundall), so they settle into the
discrete equilibrium of the initial state (a lake at rest over an uneven bed). Masses stay
fixed, so the water volume is the initial one to round-off, and each particle keeps its
concentration: the relaxation moves water, it does not diffuse the tracers (before, the
diffusion ran for the relaxation's duration as well), so the declared tracer values and
the solute mass sum_i m_i C_i / rho_w are those of the initial particles exactly.

Throughout, each fluid particle's reference density is its current summation density
(``rho0 = rho`` after every update), so the relaxation runs at h = h0 and the relaxed
state starts with h = h0 = h_factor dx everywhere, the lattice of the scene's resolution.
With rho0 = rho_w d0 from the declared depth instead, a particle whose summation density
exceeds rho_w d0 (the depth smoothed over h is larger than d0 at a depth minimum: the apex
of the case 6 cone, 13 %) gets h = h0 sqrt(rho0 / rho) < h0: 1.13 dx there, where the
square lattice is unstable (the plane's window is narrow: still water on the lattice at
h = 1.16 dx has a static mode growing at 3.9 /s, at 1.2 dx none). The cone relaxed this
way: an apex mode grew to 6e-3 m/s at 20 s; with rho0 = rho, 1.5e-5 m/s
(``tests/test_lake_2d.py``). The same rule as a split daughter's or an entering buffer
particle's reference density.

What the relaxed state is not, with the paper's bed term (``numerics.well_balanced =
"point"``, the default before the corrected form): level where the bed changes within a few
particle spacings. Over a 1 m cliff (dx = dx_b = 0.1 m, surface 2 m) the equilibrium of the
variational pressure and the bottom particles' bed gradient has d + b in 1.9396-2.0368 m
(``tests/test_relaxation.py``): the pair forces sample a bed gradient that changes over 2-3
particles, and no choice of positions and masses makes the state both still and level there
(a least-squares search over both, measured: max |a| / g = 0.037 with the surface still
0.057 m off; forcing the surface to 0.010 m leaves max |a| = 0.52 g). Even a smooth ramp is
off: tanh of half-width 0.4 m, 7.1e-3 m; 0.1 m, 3.2e-2 m. A correction of the masses towards
the declared depth during the relaxation (m_i <- m_i d_target / d_i) has no fixed point to
go to: it drifted and diverged.

With the well-balanced bed terms (``"corrected"``, the default, and ``"surface"``,
``sph.bed``: pressure + bed is a sum of surface differences, so any level state is still)
the relaxed cliff is level: d + b in 1.9994-2.0000 m, 5.6e-4 m from the declared surface,
the rest being the bottom cells' sub-sampling of the step and the relaxation's residual (max
|a| 3.2e-4 m/s^2 after 20 s, 2.1e-4 after 40 s: that equilibrium is approached slowly; 20 s
of free run afterwards reach 1.6e-5 m/s, ``tests/test_wellbalanced.py``). Tried and dropped
on the way (cliff, measured): the bed as the pressure's pair sum of b_j - b_i alone, which
keeps the pressure's volume-gradient term, 0.13 m off level; the bed smoothed with each
fluid particle's own kernel and its exact variational gradient (energy-consistent to 1e-8),
0.07 m off, 9.7e-3 with the grad-h part halved: the masses carry the declared depth's step
and the summation does not, so the particles' volumes m / rho jump at the step and that term
of the pressure holds the water off level in any variational form. ``relax_surface_error_m``
in the diagnostics says how far the relaxed particles are from the declared surface.
"""
import numpy as np

from ..sph.state import FLUID
from .initial import bed_elevation, initial_water


def declared_surface(scene, x, y=None):
    """The declared initial surface d0 + b at positions ``x`` (and ``y``), from the water
    regions and the bed formula; NaN where the scene declares no water."""
    depth, _, wet = initial_water(scene, x, y)
    eta = depth + bed_elevation(scene, x, y)
    return np.where(wet, eta, np.nan)


def surface_error(model):
    """max |d_i + b_i - declared surface at x_i| over the fluid particles where the scene
    declares water (m), with d_i and b_i as the model sees them (summation depth, bed from
    the bottom particles): 0 for a relaxed lake at rest that kept its declared surface."""
    p = model.p
    n = p.n
    f = p.kind[:n] == FLUID
    if model.ndim == 1:
        eta0 = declared_surface(model.scene, p.x[:n][f])
    else:
        eta0 = declared_surface(model.scene, p.x[:n, 0][f], p.x[:n, 1][f])
    err = np.abs(p.rho[:n][f] / model.rho_w + p.b[:n][f] - eta0)
    err = err[np.isfinite(err)]
    return float(err.max()) if err.size else 0.0


def relax(sim, duration):
    """Relax ``sim``'s model for ``duration`` seconds of pseudo-time (module docstring);
    returns the steps used. The particles' velocities and concentrations are those of the
    initial state again at the end."""
    m = sim.model
    sim._use_threads()
    n = m.p.n
    fluid = m.p.kind[:n] == FLUID
    v0 = m.p.v[:n].copy()
    c0 = m.p.conc[:, :n].copy()
    m.p.v[:n] = 0.0
    m.update()
    m.p.rho0[:n][fluid] = m.p.rho[:n][fluid]
    t = 0.0
    steps = 0
    ke_prev = 0.0
    while t < duration:
        dt = m.stable_dt(sim.cfl)
        m.half_kick(dt)
        m.drift(dt)
        m.update()
        m.p.rho0[:n][fluid] = m.p.rho[:n][fluid]
        m.half_kick(dt)
        v2 = m.p.v[:n] ** 2
        ke = float(np.dot(m.p.m[:n], v2 if v2.ndim == 1 else v2.sum(axis=1)))
        if ke < ke_prev:
            m.p.v[:n] = 0.0
            ke = 0.0
        ke_prev = ke
        t += dt
        steps += 1
    m.p.v[:n] = v0
    m.p.conc[:, :n] = c0
    return steps

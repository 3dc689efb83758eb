"""Solute diffusion of a run's tracers, by the scheme its scene names (the pair term itself
is ``sph.transport.diffusion_rate``):

- ``"explicit"``: DC/Dt is evaluated with the other rates and kicked with the velocity
  (leap-frog); the step obeys dt <= 0.125 h^2 / Du (paper eq. 34);
- ``"rkl2"``: after each step, C is advanced over dt at the new positions by RKL2
  super-time-stepping (Meyer, Balsara and Aslam 2014), s stages for dt up to
  (s^2 + s - 2)/4 explicit steps; the step obeys the CFL limit only.

With open sections, what a step's diffusion moves across them is accumulated in
``open.diffusive_exchange`` (pairs inside the fluid cancel), so the solute balance closes.
"""
import numpy as np

from ..sph.ghosts import sync_ghost_field
from ..sph.integrate import kick_scalar
from ..sph.transport import diffusion_rate, rkl2_coefficients, rkl2_stage, rkl2_stages

_WORK = ("y0", "y1", "y2", "yn", "ly0", "ly1")


class Diffusion:
    """The tracers' diffusivities and the scheme; ``max_stages`` records the largest RKL2
    stage count used."""

    def __init__(self, scheme, du, capacity):
        self.scheme = scheme
        self.du = np.asarray(du, float)
        self.work = {k: np.zeros(capacity) for k in _WORK}
        self.max_stages = 0

    @property
    def explicit(self):
        return self.scheme == "explicit"

    def grow(self, capacity):
        self.work = {k: np.zeros(capacity) for k in _WORK}

    def step_du(self):
        """The Du that limits the time step (0 when super-time-stepped)."""
        return float(self.du.max()) if self.explicit and self.du.size else 0.0

    def _rate(self, model, k, conc, out, h_max):
        p = model.p
        sync_ghost_field(p.n, p.ng, p.src, conc)
        diffusion_rate(p.n, p.state, model.cells, conc, self.du[k], h_max, out)

    def rates(self, model, h_max):
        """DC/Dt of every diffusing tracer at the current positions (explicit scheme)."""
        if not self.explicit:
            return
        p = model.p
        for k in range(self.du.size):
            if self.du[k] > 0.0:
                self._rate(model, k, p.conc[k], p.dcdt[k], h_max)

    def kick(self, model, dt):
        """C += dt/2 DC/Dt (explicit scheme)."""
        if not self.explicit:
            return
        p = model.p
        n = p.n
        for k in range(self.du.size):
            if self.du[k] > 0.0:
                kick_scalar(n, p.conc[k], p.dcdt[k], 0.5 * dt)
                if model.open:
                    # pairs inside the fluid cancel: what is left crossed a section
                    model.open.diffusive_exchange[k] += (
                        0.5 * dt * float(np.dot(p.m[:n], p.dcdt[k, :n])) / model.rho_w)

    def after_step(self, model, dt):
        """Advance every diffusing tracer over ``dt`` at the current positions by RKL2
        (super-time-stepped scheme; nothing for the explicit one)."""
        if self.scheme != "rkl2":
            return
        p = model.p
        n = p.n
        h_max = model.h_max
        h_min = float(p.h[:n].min())
        for k in range(self.du.size):
            du = self.du[k]
            if du <= 0.0:
                continue
            s = rkl2_stages(dt, 0.125 * h_min * h_min / du)
            self.max_stages = max(self.max_stages, s)
            w = self.work
            y0 = w["y0"]
            y0[:] = p.conc[k]
            ly0 = w["ly0"]
            self._rate(model, k, y0, ly0, h_max)
            y2, y1, yn, ly1 = w["y2"], w["y1"], w["yn"], w["ly1"]
            fluid_m = p.m[:n] * (p.kind[:n] == 0)
            mass0 = float(np.dot(fluid_m, y0[:n]))
            y2[:] = y0
            coef = rkl2_coefficients(s)
            rkl2_stage(n, y1, y0, y0, y0, ly0, ly0, 0.0, 0.0, coef[0][2], 0.0, dt)
            for j in range(2, s + 1):
                mu, nu, mu_t, gamma_t = coef[j - 1]
                self._rate(model, k, y1, ly1, h_max)
                rkl2_stage(n, yn, y1, y2, y0, ly1, ly0, mu, nu, mu_t, gamma_t, dt)
                y2, y1, yn = y1, yn, y2
            p.conc[k, :n] = y1[:n]
            if model.open:
                model.open.diffusive_exchange[k] += (
                    float(np.dot(fluid_m, y1[:n])) - mass0) / model.rho_w

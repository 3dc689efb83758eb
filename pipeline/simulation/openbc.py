"""Open in/outflow sections: buffer particles, Riemann-invariant boundary states, particles
entering and leaving, and the solute (and water) that crosses each section.

Buffer zones of ``buffer_layers`` particles (spacing dx) lie just outside each section.
They move with the boundary state; one that crosses into the domain becomes a fluid
particle and a new buffer particle is spawned behind the zone (at an outflow whose flow has
turned inwards, as a tide makes it, only where the buffer's row no longer fills the zone:
``OpenBoundaries._refill``); a fluid particle that crosses an outflow section joins its
buffer (it is removed from the fluid) and is deleted once past the zone. Storage keeps its
capacity: deleted particles are marked inactive (mass 0) and compacted away when they pile
up.

With w the velocity along the section's inward normal and c = sqrt(g d):
- subcritical inflow, w_B imposed:  sqrt(d_B) = sqrt(d_I) + (w_B - w_I) / (2 sqrt(g))
  (discharge q imposed: the same with w_B = q / d_B, solved for d_B by Newton);
- subcritical outflow, d_B imposed: w_B = w_I - 2 sqrt(g) (sqrt(d_I) - sqrt(d_B));
- supercritical inflow: d_B and w_B imposed;  supercritical outflow: the inner state.
A scene whose imposed quantities the local regime cannot take is warned about (once per
section and cause, in the run's diagnostics and on stderr), never silently guessed.
"""
import math
import sys

import numpy as np

from ..scenario import time_function
from .initial import initial_tracer, initial_water
from ..sph.sections import find_crossings, section_average, set_buffer_conc, set_buffer_state

CODES = {"left": 1, "right": 2}


def _series(spec):
    """A boundary time series as a fast callable t -> float (None stays None)."""
    if spec is None:
        return None
    if isinstance(spec, (int, float)):
        c = float(spec)
        return lambda t: c
    if hasattr(spec, "t"):
        tt = np.asarray(spec.t, float)
        tv = np.asarray(spec.value, float)
        return lambda t: float(np.interp(t, tt, tv))
    return time_function(spec)


class OpenSection:
    """One open section: what it imposes, its buffer, its running balance."""

    def __init__(self, side, kind, spec, x_s, dx, h0, g, rho_w, tracer_names):
        self.side = side
        self.kind = kind                    # "inflow" | "outflow"
        self.spec = spec
        self.code = CODES[side]
        self.x_s = float(x_s)
        self.n_in = 1.0 if side == "left" else -1.0
        self.dx = float(dx)
        self.h0 = float(h0)
        self.layers = int(spec.buffer_layers)
        self.g = float(g)
        self.rho_w = float(rho_w)
        self.tracer_names = list(tracer_names)
        self.d_b = None
        self.v_b = 0.0
        self.c_b = np.zeros(len(tracer_names))
        self.solute_in = np.zeros(len(tracer_names))
        self.solute_out = np.zeros(len(tracer_names))
        self.water_in = 0.0
        self.water_out = 0.0
        self.warnings = {}
        self.velocity = _series(spec.velocity)
        self.discharge = _series(spec.discharge)
        self.depth = _series(spec.depth)
        self.tracer = [_series(spec.tracer.get(k)) for k in tracer_names]
        self.events = [np.zeros(64, np.int64) for _ in range(3)]

    _SERIES = ("velocity", "discharge", "depth", "tracer")

    def __getstate__(self):
        """For a checkpoint: everything but the series' closures, rebuilt from ``spec``."""
        return {k: v for k, v in self.__dict__.items() if k not in self._SERIES}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.velocity = _series(self.spec.velocity)
        self.discharge = _series(self.spec.discharge)
        self.depth = _series(self.spec.depth)
        self.tracer = [_series(self.spec.tracer.get(k)) for k in self.tracer_names]

    # ---- imposed values ---------------------------------------------------------------
    @staticmethod
    def _at(fn, t):
        return None if fn is None else fn(t)

    def tracer_values(self, t):
        out = np.zeros(len(self.tracer_names))
        for k, fn in enumerate(self.tracer):
            if fn is not None:
                out[k] = fn(t)
        return out

    def warn(self, key, message, t):
        if key not in self.warnings:
            self.warnings[key] = f"{self.side} {self.kind} at t = {t:.6g} s: {message}"
            print(f"warning: {self.warnings[key]}", file=sys.stderr)

    # ---- the boundary state from the Riemann invariants ---------------------------------
    def state(self, d_i, v_i, t):
        """Boundary depth and x-velocity (d_B, v_B) from the inner state (d_I, v_I)."""
        g = self.g
        sg = math.sqrt(g)
        w_i = v_i * self.n_in
        c_i = math.sqrt(g * d_i)
        sup_i = abs(w_i) > c_i
        u_imp = self._at(self.velocity, t)
        q_imp = self._at(self.discharge, t)
        d_imp = self._at(self.depth, t)
        if self.kind == "inflow":
            if d_imp is not None:
                w_b = (u_imp if u_imp is not None else q_imp / d_imp) * self.n_in
                if abs(w_b) >= math.sqrt(g * d_imp):
                    return d_imp, w_b * self.n_in          # supercritical inflow: both imposed
                self.warn("over", "depth and velocity are both imposed but the inflow is "
                          "subcritical: the depth comes from the outgoing Riemann invariant "
                          "(imposed depth not used)", t)
            if sup_i and w_i > 0.0:
                self.warn("under", "the flow arriving is supercritical: it needs the depth "
                          "imposed too; the inner depth is used", t)
                w_b = (u_imp if u_imp is not None else q_imp / d_i) * self.n_in
                return d_i, w_b * self.n_in
            if u_imp is not None:
                w_b = u_imp * self.n_in
                d_b = (math.sqrt(d_i) + (w_b - w_i) / (2.0 * sg)) ** 2
                return d_b, w_b * self.n_in
            qn = q_imp * self.n_in
            d = d_i
            for _ in range(50):                        # sqrt(d) - sqrt(d_I) - (q/d - w_I)/(2 sqrt g)
                f = math.sqrt(d) - math.sqrt(d_i) - (qn / d - w_i) / (2.0 * sg)
                fp = 0.5 / math.sqrt(d) + qn / (2.0 * sg * d * d)
                dn = max(d - f / fp, 0.5 * d)
                if abs(dn - d) < 1e-13 * d:
                    d = dn
                    break
                d = dn
            return d, qn / d * self.n_in
        # outflow
        if d_imp is not None:
            if sup_i and w_i < 0.0:
                self.warn("super", "the outflow is supercritical: the imposed depth is not "
                          "used, the buffer takes the inner state", t)
                return d_i, v_i
            w_b = w_i - 2.0 * sg * (math.sqrt(d_i) - math.sqrt(d_imp))
            return d_imp, w_b * self.n_in
        if not sup_i:
            self.warn("sub", "nothing is imposed but the outflow is subcritical: it needs a "
                      "depth; the buffer takes the inner state", t)
        return d_i, v_i


class OpenBoundaries:
    """All open sections of a model; ``initial_buffers`` places them, ``update`` runs
    every step after the drift."""

    def __init__(self, model, scene):
        self.sections = []
        x_min, x_max = (float(v) for v in scene.domain.x)
        for side, x_s in (("left", x_min), ("right", x_max)):
            kind = getattr(scene.domain, side)
            if kind in ("inflow", "outflow"):
                self.sections.append(OpenSection(
                    side, kind, getattr(scene.boundary, side), x_s, model.dx0,
                    scene.numerics.h_factor * model.dx0, model.g, model.rho_w,
                    model.tracer_names))
        self.scene = scene
        self.diffusive_exchange = np.zeros(len(model.tracer_names))

    def __bool__(self):
        return bool(self.sections)

    def buffer_count(self):
        return sum(s.layers for s in self.sections)

    def _rows(self, model):
        """The y of each lattice row across a 2D section (None on a line)."""
        if model.ndim == 1:
            return [None]
        y0, y1 = (float(v) for v in self.scene.domain.y)
        dx = model.dx0
        return list(y0 + (np.arange(int(round((y1 - y0) / dx))) + 0.5) * dx)

    def initial_buffers(self, model):
        """Buffer particles at the initial state of the water next to each section (in a
        plane, one row of particles across the section per layer)."""
        for s in self.sections:
            x_in = s.x_s + s.n_in * 0.5 * s.dx
            for y in self._rows(model):
                ya = None if y is None else np.array([y])
                depth, vel, wet = initial_water(self.scene, np.array([x_in]), ya)
                d0 = float(depth[0]) if wet[0] else 0.0
                if d0 <= 0.0:
                    where = f"x = {s.x_s}" + ("" if y is None else f", y = {y:g}")
                    raise ValueError(f"open {s.side} section at {where} has no water next to it")
                v0 = float(np.ravel(vel[0])[0])            # the normal (x) component
                s.d_b, s.v_b = d0, v0
                if s.kind == "inflow":
                    s.c_b = s.tracer_values(0.0)
                else:
                    s.c_b = np.array([float(initial_tracer(self.scene, k, np.array([x_in]), ya)[0])
                                      for k in model.tracer_names])
                for k in range(s.layers):
                    xb = s.x_s - s.n_in * (k + 0.5) * s.dx
                    pos = xb if y is None else (xb, y)
                    model.add_particle(pos, self._vel(model, s.v_b), model.rho_w * d0, s.c_b,
                                       kind=s.code)

    @staticmethod
    def _vel(model, v_b):
        return v_b if model.ndim == 1 else (v_b, 0.0)

    def update(self, model, t):
        """Particles crossing sections, spawning and removal, then the boundary states."""
        p = model.p
        for s in self.sections:
            gone, entered, past = s.events
            while True:
                counts = find_crossings(p.n, p.state, s.x_s, s.n_in, s.code,
                                        (s.layers + 0.5) * s.dx, gone, entered, past)
                if max(counts) < gone.size:
                    break
                s.events = [np.zeros(2 * gone.size, np.int64) for _ in range(3)]
                gone, entered, past = s.events
            n_gone, n_entered, n_past = counts
            for i in gone[:n_gone]:                       # fluid that left through s
                s.solute_out += p.m[i] * p.conc[:, i] / model.rho_w
                s.water_out += p.m[i] / model.rho_w
                if s.kind == "outflow":
                    p.kind[i] = s.code
                else:
                    model.deactivate(i)
            for i in entered[:n_entered]:                 # buffer particles that entered
                if s.kind == "inflow":
                    p.conc[:, i] = s.c_b
                p.kind[i] = 0
                p.ids[i] = model.new_id()
                p.rho0[i] = p.rho[i]
                s.solute_in += p.m[i] * p.conc[:, i] / model.rho_w
                s.water_in += p.m[i] / model.rho_w
                if s.kind == "inflow":          # the zone kept full behind it
                    back = s.n_in * s.layers * s.dx
                    pos = p.x[i] - back if model.ndim == 1 else (p.x[i, 0] - back, p.x[i, 1])
                    model.add_particle(pos, self._vel(model, s.v_b), model.rho_w * s.d_b,
                                       s.c_b, kind=s.code)
                else:                               # an outflow's flow turned inwards (a tide)
                    self._refill(model, s, i)
            for i in past[:n_past]:                       # past the outer edge of the zone
                model.deactivate(i)
        model.compact_if_needed()
        n = p.n
        for s in self.sections:
            rho_i, v_i, sw = section_average(n, p.state, s.x_s, s.h0)
            if sw > 0.0:
                s.d_b, s.v_b = s.state(rho_i / model.rho_w, v_i, t)
            if s.kind == "inflow" and len(model.tracer_names):
                s.c_b = s.tracer_values(t)
                set_buffer_conc(n, p.state, s.code, s.c_b)
            set_buffer_state(n, p.state, s.code, s.v_b, model.rho_w * s.d_b)

    def _refill(self, model, s, i):
        """After buffer particle ``i`` of outflow ``s`` entered the domain (the flow there
        turned inwards): where the buffer left in its row (a band dx wide across a 2D
        section) no longer reaches layers - 1 spacings out, one more particle behind its
        outermost, with the water that particle holds. Only a gap is filled: a particle that
        dithers across the section at slack water adds none."""
        p = model.p
        n = p.n
        out = -s.n_in
        buf = p.kind[:n] == s.code
        if model.ndim == 2:
            buf &= np.abs(p.x[:n, 1] - p.x[i, 1]) < 0.5 * s.dx
            dist = out * (p.x[:n, 0] - s.x_s)
        else:
            dist = out * (p.x[:n] - s.x_s)
        idx = np.nonzero(buf)[0]
        far = float(dist[idx].max()) if idx.size else 0.0
        if far >= (s.layers - 1.0) * s.dx:
            return
        j = int(idx[np.argmax(dist[idx])]) if idx.size else i
        xb = s.x_s + out * (far + s.dx)
        pos = xb if model.ndim == 1 else (xb, p.x[i, 1])
        model.add_particle(pos, self._vel(model, s.v_b), model.rho_w * s.d_b,
                           p.conc[:, j].copy(), kind=s.code)

    def balance(self):
        """Per-section totals of solute and water that crossed (for run.json)."""
        return {s.side: {"kind": s.kind, "solute_in": s.solute_in.tolist(),
                         "solute_out": s.solute_out.tolist(), "water_in": s.water_in,
                         "water_out": s.water_out, "warnings": list(s.warnings.values())}
                for s in self.sections}

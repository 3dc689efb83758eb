"""The step loop: kick-drift-kick leap-frog with the CFL and diffusion limits (paper eqs.
29-34, MODEL.md section 6), output at the scene's times, health checks every step.

    v^(n+1/2) = v^n + dt/2 a^n ;  C^(n+1/2) = C^n + dt/2 (DC/Dt)^n
    x^(n+1)   = x^n + dt v^(n+1/2)
    (density, h, beta, rates at x^(n+1))
    v^(n+1)   = v^(n+1/2) + dt/2 a^(n+1) ;  C likewise
"""
import math
import sys
import time as _time
from dataclasses import dataclass, field

import numba
import numpy as np

from ..output.grid import grid_axis, interpolate_1d
from .checks import CAUSES, first_bad_concentration, first_bad_particle
from .errors import SimulationError
from .model import build_model


SERIAL_BELOW = 4000  # particles; below this a run uses one numba thread


@dataclass
class RunResult:
    """What a run produced: particle and grid records at the output times, diagnostics."""

    scene: object
    terms: list
    times: list = field(default_factory=list)
    ids: np.ndarray = None
    particles: dict = field(default_factory=dict)   # name -> list of arrays (one per time)
    grid_x: np.ndarray = None
    grid: dict = field(default_factory=dict)        # name -> list of arrays (one per time)
    record_ids: list = field(default_factory=list)  # fluid particle ids at each output time
    diagnostics: dict = field(default_factory=dict)
    status: str = "running"

    @property
    def all_ids(self):
        """Every particle id seen at an output time, sorted."""
        return np.unique(np.concatenate(self.record_ids)) if self.record_ids else np.zeros(0, int)

    def particle_array(self, name):
        """(n_ids, n_times) array of a particle field over ``all_ids``; NaN where a particle
        was not in the domain at that time (open boundaries)."""
        ids = self.all_ids
        out = np.full((ids.size, len(self.particles[name])), np.nan)
        for j, (rid, val) in enumerate(zip(self.record_ids, self.particles[name])):
            out[np.searchsorted(ids, rid), j] = val
        return out

    def grid_array(self, name):
        """(n_times, n_x) array of a grid field."""
        return np.stack(self.grid[name], axis=0)


class Simulation:
    """A scene's model, stepped to its end time, recording at its output times."""

    def __init__(self, scene, progress=None):
        self.scene = scene
        self.model = build_model(scene)
        self.cfl = float(scene.numerics.cfl)
        self.dt_initial = scene.numerics.dt_initial
        self.max_steps = int(scene.numerics.max_steps)
        t_end = float(scene.t_end)
        self.schedule = sorted({0.0, *[float(t) for t in scene.output.times if t <= t_end], t_end})
        x_min, x_max = (float(v) for v in scene.domain.x)
        self.grid_x = grid_axis(x_min, x_max, float(scene.grid_dx))
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.step = 0
        self.time = 0.0
        self.result = RunResult(scene=scene, terms=list(self.model.terms),
                                grid_x=self.grid_x)
        self._mass0 = None

    # ---- records ---------------------------------------------------------------
    def _record(self):
        m = self.model
        p = m.p
        n, ng = p.n, p.ng
        res = self.result
        res.times.append(self.time)
        f = p.kind[:n] == 0                       # fluid only: buffers are boundary state
        depth = p.rho[:n][f] / m.rho_w
        rec = {"x": p.x[:n][f], "u": p.v[:n][f], "h": depth, "b": p.b[:n][f],
               "eta": depth + p.b[:n][f], "sml": p.h[:n][f], "mass": p.m[:n][f]}
        for k, name in enumerate(m.tracer_names):
            rec[name] = p.conc[k, :n][f]
        for k, val in rec.items():
            res.particles.setdefault(k, []).append(val)
        res.record_ids.append(p.ids[:n][f].copy())
        # Grid: fluid and buffer particles, and ghosts with their mirrored values.
        active = np.nonzero(p.kind[:n] >= 0)[0]
        sel = np.concatenate([active, np.arange(n, n + ng)])
        src = np.concatenate([active, p.src[n:n + ng]])
        sign = np.concatenate([np.ones(active.size), -np.ones(ng)])
        fields = {"u": p.v[src] * sign, "b": p.b[src]}
        for k, name in enumerate(m.tracer_names):
            fields[name] = p.conc[k][src]
        grid = interpolate_1d(self.grid_x, p.x[sel], p.m[sel], p.rho[sel], p.h[sel], m.rho_w, fields,
                              dict(self.scene.output.interpolation))
        grid["eta"] = grid["h"] + grid["b"]
        for k, val in grid.items():
            res.grid.setdefault(k, []).append(val)
        d = res.diagnostics
        mass = m.solute_mass()
        if self._mass0 is None:
            self._mass0 = mass.copy()
        d.setdefault("solute_mass", []).append(mass.tolist())
        d.setdefault("water_volume", []).append(m.water_volume())
        d.setdefault("c_min", []).append([float(p.conc[k, :n][f].min()) for k in range(len(m.tracer_names))])
        d.setdefault("c_max", []).append([float(p.conc[k, :n][f].max()) for k in range(len(m.tracer_names))])
        d.setdefault("h_capped", []).append(int(p.capped[:n][f].sum()))
        d.setdefault("n_fluid", []).append(int(f.sum()))
        if m.open:
            bal = m.open.balance()
            d.setdefault("boundary_balance", []).append(bal)
            # mass(t) - mass(0) - inflow + outflow - diffusive exchange: round-off when kept
            net = sum(np.array(b["solute_in"]) - np.array(b["solute_out"]) for b in bal.values())
            resid = mass - self._mass0 - net - m.open.diffusive_exchange
            d.setdefault("solute_balance_residual", []).append(resid.tolist())

    # ---- the loop ----------------------------------------------------------------
    def _check(self):
        m = self.model
        p = m.p
        i, code = first_bad_particle(p.n, p.kind, p.x, p.v, p.rho)
        if i >= 0:
            raise SimulationError(CAUSES[code], self.step, self.time, int(p.ids[i]), self.result)
        for k, name in enumerate(m.tracer_names):
            j = first_bad_concentration(p.n, p.kind, p.conc[k])
            if j >= 0:
                raise SimulationError(f"non-finite concentration {name}", self.step, self.time,
                                      int(p.ids[j]), self.result)

    def advance(self, dt):
        """One kick-drift-kick step of length ``dt``."""
        m = self.model
        self._use_threads()
        m.half_kick(dt)
        m.drift(dt)
        if m.open:
            m.open.update(m, self.time + dt)
        m.update()
        m.half_kick(dt)
        if m.diffusion_scheme == "rkl2":
            m.diffuse_rkl2(dt)
        self.time += dt
        self.step += 1

    def relax(self, duration):
        """Dynamic relaxation before t = 0 with kinetic damping (Cundall): the particles
        move under the initial forces and all velocities are reset to zero whenever the
        kinetic energy passes a peak, so they settle into the discrete equilibrium of the
        initial state (a lake at rest over an uneven bed). Returns the steps used."""
        m = self.model
        self._use_threads()
        n = m.p.n
        v0 = m.p.v[:n].copy()
        m.p.v[:n] = 0.0
        m.update()
        t = 0.0
        steps = 0
        ke_prev = 0.0
        while t < duration:
            dt = m.stable_dt(self.cfl)
            m.half_kick(dt)
            m.drift(dt)
            m.update()
            m.half_kick(dt)
            ke = float(np.dot(m.p.m[:n], m.p.v[:n] ** 2))
            if ke < ke_prev:
                m.p.v[:n] = 0.0
                ke = 0.0
            ke_prev = ke
            t += dt
            steps += 1
        m.p.v[:n] = v0
        return steps

    def _use_threads(self):
        """Small scenes run on one thread: the start-up of a numba parallel region costs
        more than the work of a few thousand particles (and much more on a busy machine)."""
        numba.set_num_threads(1 if self.model.p.n < SERIAL_BELOW else numba.config.NUMBA_NUM_THREADS)

    def run(self):
        """Step to the end time; return the RunResult (status 'completed')."""
        threads = numba.get_num_threads()
        try:
            return self._run()
        finally:
            numba.set_num_threads(threads)

    def _run(self):
        m = self.model
        wall0 = _time.perf_counter()
        relax_time = float(getattr(self.scene.numerics, "relax_time", 0.0) or 0.0)
        if relax_time > 0.0:
            self.result.diagnostics["relax_steps"] = self.relax(relax_time)
            self.result.terms.append("initial_relaxation")
        m.update()
        self._check()
        self._record()
        dt = m.stable_dt(self.cfl)
        if self.dt_initial:
            dt = min(dt, float(self.dt_initial))
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=self.schedule[-1], unit="s", desc=f"{self.scene.name}",
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")
        try:
            for t_out in self.schedule[1:]:
                while t_out - self.time > 1e-12 * max(1.0, t_out):
                    remaining = t_out - self.time
                    step_dt = remaining if remaining <= dt else (0.5 * remaining if remaining < 2 * dt else dt)
                    self.advance(step_dt)
                    self._check()
                    if self.step >= self.max_steps:
                        raise SimulationError(f"max_steps = {self.max_steps} reached", self.step,
                                              self.time, None, self.result)
                    dt = m.stable_dt(self.cfl)
                    if not math.isfinite(dt) or dt <= 0.0:
                        raise SimulationError(f"time step collapsed to {dt}", self.step, self.time,
                                              None, self.result)
                    if bar is not None:
                        bar.update(step_dt)
                self.time = t_out
                self._record()
        except SimulationError:
            self.result.status = "failed"
            self._finish(wall0)
            raise
        finally:
            if bar is not None:
                bar.close()
        self.result.status = "completed"
        self._finish(wall0)
        return self.result

    def _finish(self, wall0):
        d = self.result.diagnostics
        d["steps"] = self.step
        d["wall_s"] = _time.perf_counter() - wall0
        d["n_particles"] = self.model.n_fluid()
        d["particle_steps_per_s"] = self.step * self.model.p.n / max(d["wall_s"], 1e-12)
        if self.model.open:
            d["boundary_warnings"] = [w for s in self.model.open.sections for w in s.warnings.values()]
        d["newton_max_iterations"] = int(self.model.newton_iterations)
        d["rkl2_max_stages"] = int(self.model.rkl2_stage_count)
        d["wall_reflections"] = int(self.model.wall_reflections)
        d["t_final"] = self.time


def run_scene(scene, progress=None):
    """Run a validated scene and return its RunResult."""
    return Simulation(scene, progress=progress).run()

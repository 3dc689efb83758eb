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

import numba
import numpy as np

from ..sph.momentum import BLOCK_STRIDE
from .checks import CAUSES, first_bad_concentration, first_bad_particle, first_too_fast, healthy
from .diagnostics import Diagnostics
from .errors import SimulationError
from .model import build_model
from .relaxation import relax as relax_particles
from .relaxation import surface_error
from .releases import install_spill
from .walls import fluid_mask
from .schedules import SpecifiedTimes
from .merging import scene_merging
from .splitting import scene_splitting

SERIAL_BELOW = 4000  # particles; below this a run uses one numba thread
#: a fluid particle faster than this many times the fastest wave of the scene
#: (``model.speed_scale``, open sections' buffers) stops the run: no exact solution of the
#: shallow water equations comes near it (a 1e-4 m film overrun by a 1 m dam break without
#: the smoothing-length floor: particles at 1,100 m/s where the bound is 6.3 m/s)
SPEED_GUARD = 10.0
#: particle loops hand out chunks of this many iterations to the threads as they free up
#: (numba's default splits the range in equal blocks): split daughters are appended at the
#: end and carry several times the neighbours, so equal blocks leave one thread with most
#: of the work. Case 6 at dx = 0.05 m to 2 s on two threads: 20.9 s -> 16.3 s (one thread
#: 25.1 s); unsplit runs unchanged within noise (bench/bench_plane.py).
PARALLEL_CHUNK = BLOCK_STRIDE  # 256: the pair-force loop's blocks are this many iterations apart


class Callback:
    """``func(sim)`` called whenever ``schedule`` fires."""

    def __init__(self, func, schedule):
        self.func = func
        self.schedule = schedule

    def __call__(self, sim):
        self.func(sim)


class Simulation:
    """A scene's model stepped to its end time. ``callbacks`` and ``output_writers``
    (dicts of objects with a ``schedule`` and ``__call__(sim)``; writers also have
    ``close(sim)``) act when their schedules fire; the diagnostics are a callback on the
    scene's output times. The loop itself knows no output format."""

    def __init__(self, scene, progress=None):
        self.scene = scene
        self.model = build_model(scene)
        for w in self.model.warnings:           # said once, at the start, and in run.json
            print(f"warning: {scene.name}: {w}", file=sys.stderr)
        self.splitting = scene_splitting(self.model)
        self.merging = scene_merging(self.model, self.splitting)
        self.cfl = float(scene.numerics.cfl)
        self.dt_initial = scene.numerics.dt_initial
        self.max_steps = int(scene.numerics.max_steps)
        self.t_end = float(scene.t_end)
        self.output_schedule = SpecifiedTimes(scene.output_times)
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.step = 0
        self.time = 0.0
        self.terms = list(self.model.terms)
        self.status = "running"
        self.times = []                 # the output times passed so far
        self.diagnostics = {}
        self.callbacks = {"diagnostics": Callback(Diagnostics(), self.output_schedule)}
        self.output_writers = {}
        install_spill(self)             # releases, decay, section receptors (callbacks)
        #: takes checkpoints at the end of a step when due (``checkpoint.Checkpoints``)
        self.checkpoints = None
        self.stop_index = 0             # the output stop the loop is stepping towards
        self.resumed = False            # set by ``checkpoint.restore``
        self.wall_elapsed = 0.0         # wall time spent before a resume
        #: the most numba threads a step may use (``run`` takes the caller's setting)
        self.threads_allowed = numba.config.NUMBA_NUM_THREADS
        self._threads_set = None        # what ``_use_threads`` last set
        #: wall time spent in the output writers and checkpoints so far (files, not the
        #: solution): the diagnostics record it at each output time beside the whole clock
        self.files_wall = 0.0

    # ---- what the writers read -------------------------------------------------------
    def particle_record(self):
        """(ids, fields) of the fluid particles now (buffers are boundary state): ``x``
        (and ``y``), ``u`` (and ``v``), depth ``h``, ``b``, ``eta``, smoothing length
        ``sml``, ``mass`` and every tracer."""
        m = self.model
        p = m.p
        n = p.n
        f = p.kind[:n] == 0
        depth = p.rho[:n][f] / m.rho_w
        if m.ndim == 1:
            rec = {"x": p.x[:n][f], "u": p.v[:n][f]}
        else:
            rec = {"x": p.x[:n, 0][f], "y": p.x[:n, 1][f], "u": p.v[:n, 0][f], "v": p.v[:n, 1][f]}
        rec.update({"h": depth, "b": p.b[:n][f], "eta": depth + p.b[:n][f], "sml": p.h[:n][f],
                    "mass": p.m[:n][f]})
        for k, name in enumerate(m.tracer_names):
            rec[name] = p.conc[k, :n][f]
        return p.ids[:n][f], rec

    def solid(self, xg, yg):
        """Where on the grid ``(yg, xg)`` there is wall, not water (inside an island, behind
        a bank): no field is interpolated there. None without such walls."""
        if yg is None or not getattr(self.scene, "walls", ()):
            return None
        key = (len(xg), len(yg))
        if getattr(self, "_solid_key", None) != key:
            gx, gy = np.meshgrid(xg, yg)
            self._solid = ~fluid_mask(self.scene, gx, gy)
            self._solid_key = key
        return self._solid

    def grid_sources(self):
        """What a grid interpolation sums over: every active particle and the wall ghosts
        with their mirrored values, as (x, m, rho, h, fields) with fields ``u`` (and ``v``),
        ``b`` and the tracers."""
        m = self.model
        p = m.p
        n, ng = p.n, p.ng
        active = np.nonzero(p.kind[:n] >= 0)[0]
        sel = np.concatenate([active, np.arange(n, n + ng)])
        src = np.concatenate([active, p.src[n:n + ng]])
        ones = np.ones((active.size,) + p.gsign.shape[1:])
        vel = p.v[src] * np.concatenate([ones, p.gsign[n:n + ng]])   # mirrored velocities
        if ng and hasattr(m.walls, "ghost_velocities"):   # oblique walls: full reflections
            vel[active.size:] = m.walls.ghost_velocities(m)
        if m.ndim == 1:
            fields = {"u": vel, "b": p.b[src]}
        else:
            fields = {"u": vel[:, 0], "v": vel[:, 1], "b": p.b[src]}
        for k, name in enumerate(m.tracer_names):
            fields[name] = p.conc[k][src]
        return p.x[sel], p.m[sel], p.rho[sel], p.h[sel], fields

    # ---- callbacks -------------------------------------------------------------------
    def _acting(self):
        return [*self.callbacks.values(), *self.output_writers.values()]

    def _call(self, c):
        at = (self.step, self.time)
        if getattr(c, "_fired_at", None) != at:      # once per state, whatever fired it
            c._fired_at = at
            if any(c is w for w in self.output_writers.values()):
                t0 = _time.perf_counter()
                c(self)
                self.files_wall += _time.perf_counter() - t0
            else:
                c(self)

    def _fire(self, start=False, end=False):
        if self.output_schedule.fires(self) or start or end:
            if not self.times or self.times[-1] != self.time:
                self.times.append(self.time)
        for c in self._acting():
            s = c.schedule
            if (start and s.at_start) or (end and s.at_end) or (not start and s.fires(self)):
                self._call(c)

    def _fire_steps(self, per_step):
        """After a step: the callbacks whose schedules count steps."""
        for c in per_step:
            if c.schedule.fires(self):
                self._call(c)

    def _stops(self):
        stops = {self.t_end}
        for c in self._acting():
            stops.update(t for t in c.schedule.stops(self.t_end))
        return sorted(stops)

    # ---- the loop ----------------------------------------------------------------
    def _check(self):
        m = self.model
        p = m.p
        # one cheap pass; the searches that name the particle run only when it fails
        ok = healthy(p.n, p.kind, p.x, p.v, p.rho, m.g, m.rho_w, m.speed_scale, SPEED_GUARD)
        i, code = (-1, 0) if ok else first_bad_particle(p.n, p.kind, p.x, p.v, p.rho)
        if i >= 0:
            raise SimulationError(CAUSES[code], self.step, self.time, int(p.ids[i]), self)
        for k, name in enumerate(m.tracer_names):
            j = first_bad_concentration(p.n, p.kind, p.conc[k])
            if j >= 0:
                raise SimulationError(f"non-finite concentration {name}", self.step, self.time,
                                      int(p.ids[j]), self)
        if ok:
            return
        i, u, s = first_too_fast(p.n, p.kind, p.v, p.rho, m.g, m.rho_w, m.speed_scale,
                                 SPEED_GUARD)
        if i >= 0:
            x = p.x[i] if p.x.ndim == 1 else tuple(p.x[i])
            raise SimulationError(
                f"speed {u:.4g} m/s at x = {np.round(x, 4)} m, more than {SPEED_GUARD:g} times "
                f"the fastest wave the scene can make ({s:.3g} m/s: the largest initial |u| "
                "plus 2 sqrt(g (highest surface - lowest bed)), or an inflow's |u| + "
                "2 sqrt(g d)); probable cause: thin water overrun by deep water or a nearly "
                "dry bed. "
                "Raise numerics.h_min_factor, lower numerics.cfl, or coarsen numerics.dx",
                self.step, self.time, int(p.ids[i]), self)

    def advance(self, dt):
        """One kick-drift-kick step of length ``dt``."""
        m = self.model
        self._use_threads()
        m.half_kick(dt)
        m.drift(dt)
        if m.open:
            m.open.update(m, self.time + dt)
        if self.splitting is not None:
            self.splitting(m)           # at the new positions, before their rates
        m.update()
        m.half_kick(dt)
        m.diffusion.after_step(m, dt)
        if self.merging is not None:
            self.merging(m)             # at the positions of the update's cell list
        self.time += dt
        self.step += 1

    def relax(self, duration):
        """Dynamic relaxation before t = 0 with kinetic damping (``relaxation.relax``):
        the particles settle into the discrete equilibrium of the initial state at fixed
        masses, h = h0 and unchanged concentrations. Returns the steps used."""
        return relax_particles(self, duration)

    def _use_threads(self):
        """Small scenes run on one thread: the start-up of a numba parallel region costs
        more than the work of a few thousand particles (and much more on a busy machine).
        Larger ones use the threads the caller allowed when ``run`` began (a sweep's task
        sets its share). Set only when the choice changes: setting it costs about 2.5 us,
        a twentieth of a small scene's step."""
        want = 1 if self.model.p.n < SERIAL_BELOW else self.threads_allowed
        if want != self._threads_set:
            numba.set_num_threads(want)
            numba.set_parallel_chunksize(PARALLEL_CHUNK)
            self._threads_set = want

    def run(self):
        """Step to the end time, firing callbacks and writers on their schedules; returns
        the Simulation (status 'completed'). Writers are closed whatever happens: with
        status 'failed' (a SimulationError) or 'interrupted' their files keep what they
        had written."""
        threads = numba.get_num_threads()
        self.threads_allowed = threads
        self._threads_set = None
        try:
            self._run()
            self.status = "completed"
            return self
        except SimulationError:
            self.status = "failed"
            raise
        except BaseException:
            self.status = "interrupted"
            raise
        finally:
            numba.set_num_threads(threads)
            self._finish()
            for w in self.output_writers.values():
                w.close(self)

    def _start(self):
        """The state at t = 0 (relaxed where the scene asks), checked, the callbacks and
        writers fired on it; returns the first step's length."""
        m = self.model
        relax_time = float(getattr(self.scene.numerics, "relax_time", 0.0) or 0.0)
        if relax_time > 0.0:
            self.diagnostics["relax_steps"] = self.relax(relax_time)
            self.terms.append("initial_relaxation")
        m.update()
        if relax_time > 0.0:
            self.diagnostics["relax_surface_error_m"] = surface_error(m)
        self._check()
        self._fire(start=True)
        dt = m.stable_dt(self.cfl)
        if self.dt_initial:
            dt = min(dt, float(self.dt_initial))
        return dt

    def _run(self):
        self.wall0 = _time.perf_counter() - self.wall_elapsed
        self._use_threads()
        # a resumed run is between two steps: the step loop computes dt from the state
        dt = self.model.stable_dt(self.cfl) if self.resumed else self._start()
        m = self.model
        stops = self._stops()
        per_step = [c for c in self._acting() if getattr(c.schedule, "per_step", False)]
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=stops[-1], initial=self.time, unit="s", desc=f"{self.scene.name}",
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")
        try:
            for self.stop_index in range(self.stop_index, len(stops)):
                t_stop = stops[self.stop_index]
                while t_stop - self.time > 1e-12 * max(1.0, t_stop):
                    remaining = t_stop - self.time
                    step_dt = remaining if remaining <= dt else (0.5 * remaining if remaining < 2 * dt else dt)
                    self.advance(step_dt)
                    self._check()
                    if per_step:
                        self._fire_steps(per_step)
                    if self.step >= self.max_steps:
                        raise SimulationError(f"max_steps = {self.max_steps} reached", self.step,
                                              self.time, None, self)
                    dt = m.stable_dt(self.cfl)
                    if not math.isfinite(dt) or dt <= 0.0:
                        raise SimulationError(f"time step collapsed to {dt}", self.step, self.time,
                                              None, self)
                    if bar is not None:
                        bar.update(step_dt)
                    if self.checkpoints is not None and self.checkpoints.due(self):
                        t0 = _time.perf_counter()
                        self.checkpoints.save(self)     # after every callback of the step
                        self.files_wall += _time.perf_counter() - t0
                self.time = t_stop
                self._fire(end=t_stop == stops[-1])
        finally:
            if bar is not None:
                bar.close()

    def _finish(self):
        d = self.diagnostics
        d["steps"] = self.step
        d["wall_s"] = _time.perf_counter() - getattr(self, "wall0", _time.perf_counter())
        d["n_particles"] = self.model.n_fluid()
        d["particle_steps_per_s"] = self.step * self.model.p.n / max(d["wall_s"], 1e-12)
        if self.model.open:
            d["boundary_warnings"] = [w for s in self.model.open.sections for w in s.warnings.values()]
        d["newton_max_iterations"] = int(self.model.newton_iterations)
        d["rkl2_max_stages"] = int(self.model.diffusion.max_stages)   # RKL2 stages or Chebyshev terms
        d["diffusion_max_beta"] = float(getattr(self.model.diffusion, "max_beta", 0.0))
        if self.model.diffusion.scheme == "implicit":       # the CG solves' record
            dif = self.model.diffusion
            for k, kind in (("iterations", int), ("solves", int), ("unconverged", int),
                            ("max_residual", float), ("max_excursion", float)):
                d[f"diffusion_{k}"] = kind(getattr(dif, k, 0))
        d["wall_reflections"] = int(self.model.wall_reflections)
        d["t_final"] = self.time
        if self.model.warnings:
            d["initial_warnings"] = list(self.model.warnings)
        if self.splitting is not None:
            d["split_particles"] = int(self.splitting.count)
            if self.splitting.count and "particle_splitting" not in self.terms:
                self.terms.append("particle_splitting")
        if self.merging is not None:
            d["merged_particles"] = int(self.merging.count)
            if self.merging.count and "particle_merging" not in self.terms:
                self.terms.append("particle_merging")

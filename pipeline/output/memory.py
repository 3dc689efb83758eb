"""An output writer that keeps its records in memory, for small runs and tests
(``pipeline.runner.run_scene``); file writers are in ``streaming``."""
import numpy as np

from .grid import grid_axis, grid_record


class MemoryWriter:
    """Particle and grid records at the schedule's times, kept in lists."""

    def __init__(self, schedule, grid_x, methods=None, grid_y=None):
        self.schedule = schedule
        self.grid_x = grid_x
        self.grid_y = grid_y
        self.methods = methods
        self.times = []
        self.record_ids = []
        self.particles = {}
        self.grid = {}

    def __call__(self, sim):
        self.times.append(sim.time)
        ids, rec = sim.particle_record()
        self.record_ids.append(np.array(ids, copy=True))
        for k, val in rec.items():
            self.particles.setdefault(k, []).append(np.array(val, copy=True))
        for k, val in grid_record(sim, self.grid_x, self.methods, self.grid_y).items():
            self.grid.setdefault(k, []).append(val)

    def close(self, sim):
        return None


class RunResult:
    """What a run produced, in memory: ``times``, particle and grid records, ``terms``,
    ``diagnostics``, ``status`` and the ``scene``."""

    def __init__(self, sim, memory):
        self.scene = sim.scene
        self.terms = list(sim.terms)
        self.diagnostics = sim.diagnostics
        self.status = sim.status
        self.times = list(memory.times)
        self.grid_x = memory.grid_x
        self.grid_y = memory.grid_y
        self.particles = memory.particles
        self.grid = memory.grid
        self.record_ids = memory.record_ids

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
        """(n_times, n_x) array of a grid field ((n_times, n_y, n_x) in 2D)."""
        return np.stack(self.grid[name], axis=0)


def scene_grid(scene):
    """The output grid's x axis of a scene (domain.x at spacing ``grid_dx``)."""
    x_min, x_max = (float(v) for v in scene.domain.x)
    return grid_axis(x_min, x_max, float(scene.grid_dx))


def scene_grid_y(scene):
    """The output grid's y axis of a 2D scene (domain.y at spacing ``grid_dx``), else None."""
    if scene.domain.y is None:
        return None
    y_min, y_max = (float(v) for v in scene.domain.y)
    return grid_axis(y_min, y_max, float(scene.grid_dx))

"""Compile every numba kernel once (before a sweep fans out, so workers load the cache),
and tell which kernels a process compiled or loaded (``kernel_cache_stats``)."""
import importlib
import pkgutil
import time


def compile_kernels():
    """Run tiny scenes that exercise every kernel, on a line and in a plane: bed, friction,
    explicit, RKL2, Chebyshev and implicit (CG) tracer diffusion, walls (ends, box sides,
    an island), open sections, particle splitting and merging. Returns the wall time (s)."""
    from .runner import run_scene
    from .scenario.model import Scene

    t0 = time.perf_counter()
    walls = {
        "name": "warmup",
        "domain": {"x": [0.0, 4.0], "left": "wall", "right": "wall"},
        "bed": {"elevation": "0.1*exp(-(x-2)**2)", "manning_n": 0.02},
        # a film beyond the dam: merging of what the front overruns
        "water": [{"x": [0.0, 2.0], "surface": 1.0}, {"x": [2.0, 4.0], "depth": 1e-6}],
        "tracer": {"C": {"Du": 0.01, "initial": [{"x": [0.0, 1.0], "value": 1.0}]}},
        "numerics": {"dx": 0.25, "relax_time": 0.05},
        "output": {"times": [0.1], "grid_dx": 0.1},
    }
    channel = {
        "name": "warmup_open",
        "domain": {"x": [0.0, 10.0], "left": "inflow", "right": "outflow"},
        "water": [{"x": [0.0, 10.0], "depth": 1.0, "velocity": 0.5}],
        "boundary": {"left": {"velocity": 0.5, "tracer": {"C": 1.0}}, "right": {"depth": 1.0}},
        "tracer": {"C": {"Du": 0.01, "initial": [{"x": [0.0, 5.0], "value": 1.0}]}},
        "numerics": {"dx": 0.5, "diffusion": "rkl2"},
        "output": {"times": [0.5], "grid_dx": 0.5},
    }
    pool = {**walls, "name": "warmup_chebyshev", "bed": {}, "numerics": {"dx": 0.25, "diffusion": "chebyshev"}}
    implicit = {**pool, "name": "warmup_implicit",
                "numerics": {"dx": 0.25, "diffusion": "implicit"}}
    # the plane: bottom lattice, friction, box and island walls, splitting at a dry front,
    # explicit and implicit diffusion; open sections across a channel
    plane = {
        "name": "warmup_plane",
        "domain": {"x": [0.0, 3.0], "y": [0.0, 1.0]},
        "bed": {"elevation": "0.05*exp(-(x-2)**2-(y-0.5)**2)", "manning_n": 0.02},
        "walls": [{"polygon": [[2.2, 0.4], [2.6, 0.4], [2.6, 0.6], [2.2, 0.6]],
                   "fluid": "outside"}],
        "water": [{"x": [0.0, 1.0], "depth": 0.5}, {"x": [1.0, 2.0], "depth": 1e-6}],
        "tracer": {"C": {"Du": 0.01, "initial": [{"x": [0.0, 0.5], "value": 1.0}]}},
        "numerics": {"dx": 0.1},
        "output": {"times": [0.3], "grid_dx": 0.1},
    }
    plane_implicit = {**plane, "name": "warmup_plane_implicit",
                      "numerics": {"dx": 0.1, "diffusion": "implicit"}}
    plane_open = {
        "name": "warmup_plane_open",
        "domain": {"x": [0.0, 10.0], "y": [0.0, 2.0], "left": "inflow", "right": "outflow"},
        "water": [{"x": [0.0, 10.0], "depth": 1.0, "velocity": 0.5}],
        "boundary": {"left": {"velocity": 0.5, "tracer": {"C": 1.0}}, "right": {"depth": 1.0}},
        "tracer": {"C": {"Du": 0.01, "initial": [{"x": [0.0, 5.0], "value": 1.0}]}},
        "numerics": {"dx": 0.5, "diffusion": "chebyshev"},
        "output": {"times": [0.5], "grid_dx": 0.5},
    }
    for spec in (walls, channel, pool, implicit, plane, plane_implicit, plane_open):
        run_scene(Scene.model_validate(spec), progress=False)   # grid interpolation too
    _compile_searches()
    return time.perf_counter() - t0


def _compile_searches():
    """The searches that name a bad particle run only where ``checks.healthy`` fails (never
    in the runs above): compile them, on a line and in a plane, so that a run that goes
    unstable in a worker does not compile either."""
    import numpy as np

    from .simulation.checks import first_bad_particle, first_too_fast

    kind = np.zeros(1, np.int8)
    rho = np.ones(1)
    for x in (np.zeros(1), np.zeros((1, 2))):
        first_bad_particle(1, kind, x, x, rho)
        first_too_fast(1, kind, x, rho, 9.81, 1000.0, 1.0, 50.0)


def kernel_cache_stats():
    """{kernel: (signatures loaded from numba's cache, signatures compiled)} for every
    jitted function of ``pipeline.sph`` and ``pipeline.simulation`` in this process."""
    import numba.core.registry

    import pipeline.simulation
    import pipeline.sph

    out = {}
    for pkg in (pipeline.sph, pipeline.simulation):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            mod = importlib.import_module(info.name)
            for name, obj in vars(mod).items():
                if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.__module__ == mod.__name__:
                    s = obj.stats
                    out[f"{mod.__name__}.{name}"] = (sum(s.cache_hits.values()),
                                                     sum(s.cache_misses.values()))
    return out

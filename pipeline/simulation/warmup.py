"""Compile every numba kernel once (before a sweep fans out, so workers load the cache)."""


def compile_kernels():
    """Run a tiny scene that exercises every term: bed, friction, tracer diffusion, walls."""
    from ..scenario.model import Scene
    from .run import Simulation

    scene = Scene.model_validate({
        "name": "warmup",
        "domain": {"x": [0.0, 4.0], "left": "wall", "right": "wall"},
        "bed": {"elevation": "0.1*exp(-(x-2)**2)", "manning_n": 0.02},
        "water": [{"x": [0.0, 2.0], "surface": 1.0}],
        "tracer": {"C": {"Du": 0.01, "initial": [{"x": [0.0, 1.0], "value": 1.0}]}},
        "numerics": {"dx": 0.25, "relax_time": 0.05},
        "output": {"times": [0.1], "grid_dx": 0.1},
    })
    Simulation(scene, progress=False).run()

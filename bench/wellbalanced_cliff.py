"""Lake at rest over a 1 m cliff (1D, dx = dx_b = 0.1 m, surface 2 m): max |u| from a plain
start over T s and the relaxed surface error (helper-d's measurement script).

    PYTHONPATH=. python bench/wellbalanced_cliff.py [well_balanced] [T]
"""
import sys
import time

import numpy as np

from pipeline.scenario import Scene
from pipeline.simulation import Simulation
from pipeline.simulation.relaxation import surface_error


def cliff(relax, extra=None, bed="where(x > 5.0, 1.0, 0.0)"):
    num = {"dx": 0.1, "relax_time": relax}
    num.update(extra or {})
    return Scene.model_validate({
        "name": "cliff", "domain": {"x": [0.0, 10.0]}, "bed": {"elevation": bed},
        "water": [{"x": [0.0, 10.0], "surface": 2.0}], "numerics": num,
        "output": {"times": [20.0], "grid_dx": 0.1}})


def free_run(sim, t_end):
    m = sim.model
    p = m.p
    m.update()
    t, umax = 0.0, 0.0
    while t < t_end:
        dt = m.stable_dt(sim.cfl)
        sim.advance(dt)
        t += dt
        umax = max(umax, float(np.abs(p.v[: p.n]).max()))
    return umax


if __name__ == "__main__":
    extra = {}
    if len(sys.argv) > 1 and sys.argv[1] != "-":
        extra["well_balanced"] = sys.argv[1]
    T = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
    t0 = time.time()
    sim = Simulation(cliff(0.0, extra), progress=False)
    sim.model.update()
    print("plain start: surface error", surface_error(sim.model))
    print(f"plain start: max|u| over {T} s = {free_run(sim, T):.3e}, surface err after {surface_error(sim.model):.3e}")
    sim = Simulation(cliff(20.0, extra), progress=False)
    sim.relax(20.0)
    sim.model.update()
    p = sim.model.p
    eta = p.rho[:p.n] / 1000 + p.b[:p.n]
    print(f"relaxed 20 s: surface error {surface_error(sim.model):.3e}, eta {eta.min():.4f}-{eta.max():.4f}")
    print(f"relaxed then free {T} s: max|u| = {free_run(sim, T):.3e}")
    print(f"wall {time.time() - t0:.1f} s")

"""The bed-slope force each bed form gives on the extremes matrix's uniform-slope scenes
(1D: ``_slope`` 1 m on S = 1e-3, dx = 5 m; ``_film_slope`` 1e-5 m on S = 0.01, dx = 0.5 m),
at t = 0 (and optionally after T s of run): a_x / (g S) at interior and end particles,
exact 1 (no pressure gradient in uniform water on a uniform slope).

    PYTHONPATH=. python bench/wellbalanced_slopeforce.py [T]
"""
import sys

import numpy as np

from pipeline.compare import extreme_scenes as X
from pipeline.scenario import Scene
from pipeline.simulation import Simulation


def force(scene_dict, form, slope, T=0.0):
    d = dict(scene_dict)
    d["numerics"] = {**d["numerics"], "well_balanced": form}
    sim = Simulation(Scene.model_validate(d), progress=False)
    m = sim.model
    m.update()
    t = 0.0
    while t < T:
        dt = m.stable_dt(sim.cfl)
        sim.advance(dt)
        t += dt
    m.update()
    p = m.p
    n = p.n
    x = p.x[:n].ravel() if p.x.ndim == 1 else p.x[:n, 0]
    o = np.argsort(x)
    a = p.acc[:n].ravel()[o] if p.acc.ndim == 1 else p.acc[:n, 0][o]
    return x[o], a / (9.81 * slope)


if __name__ == "__main__":
    T = float(sys.argv[1]) if len(sys.argv) > 1 else 0.0
    for name, sc, S in (("slope n=0", X._slope(0.0, 30.0), X.SLOPE),
                        ("film 1e-5", X._film_slope(), 0.01)):
        for form in ("point", "surface", "corrected"):
            x, r = force(sc, form, S, T)
            k = len(x)
            mid = r[k // 4: 3 * k // 4]
            print(f"{name:10s} {form:8s} interior a/(gS) {mid.mean():.6f} "
                  f"[{mid.min():.6f}, {mid.max():.6f}]  ends {np.round(r[:4], 4)} ... {np.round(r[-4:], 4)}")

"""The extremes matrix's 2D row "lake at rest, mound crest dry" with any bed form:
max |v| at 20 s from a plain start (bound 5e-3 m/s, the 1D row's).

    PYTHONPATH=. python bench/wellbalanced_mound2d.py point|surface|corrected
"""
import sys
import time

import numpy as np

from pipeline.compare.extreme_scenes_2d import _dry_mound
from pipeline.scenario import Scene
from pipeline.simulation import Simulation

form = sys.argv[1]
scene = _dry_mound()
scene["numerics"]["well_balanced"] = form
scene = Scene.model_validate(scene)
t0 = time.time()
sim = Simulation(scene, progress=False)
m = sim.model
m.update()
t = 0.0
while t < 20.0:
    dt = m.stable_dt(sim.cfl)
    sim.advance(dt)
    t += dt
v = m.p.v[: m.p.n]
print(form, f"max |v| at {t:.2f} s: {np.hypot(*v.T).max():.3e} m/s, wall {time.time() - t0:.0f} s")

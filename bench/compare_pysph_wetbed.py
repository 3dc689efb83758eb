"""This solver on PySPH's own 1D wet-bed dam break (Vacondio et al. 2012 set-up used by
PySPH's example: 10 m upstream, 5 m downstream, 1000 m + 1000 m, t = 50 s), at the
spacings PySPH was measured at (dx = 5, 2.5, 1.25 m).

    .venv/bin/python bench/compare_pysph_wetbed.py

Prints the depth error as a fraction of the upstream depth, mean over the channel
(1/L) sum |h - h_exact| dx / 10 m, on the particles and on the output grid, with wall time.
For reference (issue 2): PySPH's shallow-water module gave 0.36-0.48 % at these spacings,
with convergence stalling.
"""
import time

import numpy as np

from pipeline.exact import stoker
from pipeline.scenario import load_scene
from pipeline.runner import run_scene


def main():
    print(f"{'dx (m)':>7}{'particles':>10}{'steps':>7}{'wall (s)':>9}"
          f"{'L1/h_up particles':>19}{'L1/h_up grid':>14}")
    for dx in (5.0, 2.5, 1.25):
        scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                           [f"numerics.dx={dx}", "water[0].depth=10.0", "water[1].depth=5.0",
                            "output.times=[50.0]", f"output.grid_dx={dx / 4}"])
        t0 = time.perf_counter()
        r = run_scene(scene, progress=False)
        wall = time.perf_counter() - t0
        xp = r.particle_array("x")[:, -1]
        hp = r.particle_array("h")[:, -1]
        he_p, _ = stoker(xp, 50.0, 10.0, 5.0, x0=1000.0)
        l1_p = np.mean(np.abs(hp - he_p)) / 10.0
        xg = r.grid_x
        hg = r.grid_array("h")[-1]
        he_g, _ = stoker(xg, 50.0, 10.0, 5.0, x0=1000.0)
        l1_g = np.trapezoid(np.abs(hg - he_g), xg) / (xg[-1] - xg[0]) / 10.0
        print(f"{dx:>7.3g}{r.diagnostics['n_particles']:>10d}{r.diagnostics['steps']:>7d}"
              f"{wall:>9.2f}{l1_p:>19.3%}{l1_g:>14.3%}")


if __name__ == "__main__":
    main()

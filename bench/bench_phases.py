"""Time of each phase of one step of case 6 (2D dam break over the mound) at a saved state:
walls, cell list, density Newton-Raphson, pair force, bed, kicks, checks, the whole step.

    NUMBA_NUM_THREADS=1 .venv/bin/python bench/bench_phases.py [--dx 0.05] [--t 1.0]

Runs case 6 (du0) at dx to t, then times each phase at that state: the least of 15 repeats,
in ms (the state is not advanced; each phase is repeated on the same arrays). Measured
2026-12-15 (0.3.1, default corrected bed term, its sums inside the pair force), t = 1 s,
27,800 particles and 6,708 wall ghosts: one thread density 8.9 ms, pair force 24.5 ms, the
whole update 37.2 ms; two threads 4.4 / 19.4 / 20.2 ms.
"""
import argparse
import pathlib
import time

import numba

from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
from pipeline.simulation import model as M
from pipeline.sph import rates as R
from pipeline.sph.neighbours import build_cells

ROOT = pathlib.Path(__file__).resolve().parents[1]


def least_ms(f, repeats=15):
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--t", type=float, default=1.0)
    args = ap.parse_args(argv)
    scene = load_scene(str(ROOT / "scenarios" / "case6_mound.toml"), "du0",
                       [f"numerics.dx={args.dx}", f"output.times=[{args.t}]"])
    sim = Simulation(scene, progress=False)
    sim.run()
    m = sim.model
    p = m.p
    st, sc, cells = p.state, p.scratch, m.cells
    n = p.n
    n_all = n + p.ng
    print(f"{n} particles, {p.ng} wall ghosts, {sim.step} steps to t = {args.t:g} s, "
          f"{numba.get_num_threads()} thread(s)")
    bed_form = m.bed_form if m.use_bed else M.BED_POINT
    phases = {
        "update (all)": m.update,
        "walls.mirror": (lambda: m.walls.mirror(m)) if m.walls else None,
        "build_cells": lambda: build_cells(st.x, n_all, cells),
        "gather x, m": lambda: (R.gather_sorted(n_all, cells.order, st.x, sc.xs),
                                R.gather_sorted(n_all, cells.order, st.m, sc.ms)),
        "density NR": lambda: R.summation_density(n, n_all, st, sc, cells, m.newton_tol,
                                                  m.newton_max_iter, m.lattice_sum),
        "cell_max_h": lambda: R.cell_max_h(n_all, st.h, cells),
        "gather_pair_fields": lambda: R.gather_pair_fields(n, n_all, cells.order, st, sc,
                                                           m.g, m.rho_w,
                                                           bed_form != M.BED_POINT,
                                                           m.lattice_sum),
        "pair force": lambda: R.internal_acceleration(n, n_all, st, sc, cells, m.g, m.rho_w,
                                                      m.eta_visc, m.dissipation, bed_form),
        "bed at particles": (lambda: M.bed_at_particles_plane(n, st, m.bottom))
        if m.use_bed else None,
        "diffusion rates": lambda: m.diffusion.rates(m),
        "half_kick": lambda: m.half_kick(0.0),
        "drift": lambda: m.drift(0.0),
        "checks": sim._check,
        "stable_dt": lambda: m.stable_dt(sim.cfl),
        "advance(0)": lambda: sim.advance(0.0),
    }
    for name, f in phases.items():
        if f is not None:
            print(f"{name:20s} {least_ms(f):8.3f} ms")


if __name__ == "__main__":
    main()

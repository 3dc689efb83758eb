"""Wall time of case 4 (transcritical bump, dx = 0.01 m, to t = 194 s) on one thread.

    .venv/bin/python bench/bench_bump.py [--dx 0.01] [--t-end 194]

Target (issue 3): under 2 minutes on one core of the development machine.
"""
import argparse
import os
import subprocess
import sys

CHILD = r"""
import sys, time
from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
dx, t_end = float(sys.argv[1]), float(sys.argv[2])
Simulation(load_scene("scenarios/case4_bump.toml", overrides=["dx=0.1", "output.times=[1.0]"]),
           progress=False).run()
sim = Simulation(load_scene("scenarios/case4_bump.toml",
                            overrides=[f"dx={dx}", f"output.times=[{t_end}]"]), progress=False)
t0 = time.perf_counter()
r = sim.run()
wall = time.perf_counter() - t0
d = r.diagnostics
ps = sum(d["n_fluid"]) / len(d["n_fluid"]) * d["steps"]
print(f"case 4, dx = {dx} m, t = {t_end} s: {d['n_particles']} particles, {d['steps']} steps, "
      f"wall {wall:.1f} s, {ps / wall:.3e} particle-steps/s")
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=194.0)
    a = ap.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-c", CHILD, str(a.dx), str(a.t_end)], cwd=root, env=env,
                   check=True)


if __name__ == "__main__":
    main()

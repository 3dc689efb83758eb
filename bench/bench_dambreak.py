"""Speed benchmark: particle-steps per second of the wet-bed dam break (5b) on one thread.

    .venv/bin/python bench/bench_dambreak.py [--dx 1.0 0.25] [--t-end 50] [--repeat 3]
                                             [--against REF]

Each resolution runs in its own process with NUMBA_NUM_THREADS=1 (compiled kernels come
from numba's cache; a warm-up run is not timed). Prints particles, steps, wall time of
the step loop, particle-steps/s (best of --repeat) and the process's peak resident memory.
``--against REF`` also benchmarks the git commit or tag REF (exported to a temporary
directory, run by the same interpreter), alternating with this tree resolution by
resolution, so both figures come from the same machine in the same minutes.
Target (issue 2): >= 5e6 particle-steps/s on one core.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, resource, sys, time
from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
dx, t_end, repeat = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                   [f"numerics.dx={dx}", f"output.times=[{t_end}]"])
Simulation(load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                      ["numerics.dx=4.0", "output.times=[5.0]"]), progress=False).run()
best = None
for _ in range(repeat):
    sim = Simulation(scene, progress=False)
    t0 = time.perf_counter()
    r = sim.run()
    wall = time.perf_counter() - t0
    if best is None or wall < best[0]:
        best = (wall, r.diagnostics)
wall, d = best
print(json.dumps(dict(dx=dx, particles=d["n_particles"], steps=d["steps"], wall_s=wall,
                      pps=d["steps"] * d["n_particles"] / wall,
                      peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)))
"""


def _bench(root, dx, t_end, repeat):
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PYTHONPATH": root}
    out = subprocess.run([sys.executable, "-c", CHILD, str(dx), str(t_end), str(repeat)],
                         env=env, cwd=root, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _export(ref, root, into):
    """The tree of commit ``ref`` in directory ``into``."""
    archive = subprocess.run(["git", "-C", root, "archive", ref], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", into], input=archive.stdout, check=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, nargs="+", default=[1.0, 0.25])
    ap.add_argument("--t-end", type=float, default=50.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--against", metavar="REF", help="also benchmark git commit/tag REF")
    args = ap.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees = [("this tree", root)]
    tmp = None
    if args.against:
        tmp = tempfile.TemporaryDirectory()
        _export(args.against, root, tmp.name)
        trees.append((args.against, tmp.name))
    print(f"{'tree':<12}{'case':<6}{'dx (m)':>8}{'particles':>11}{'steps':>8}{'wall (s)':>10}"
          f"{'particle-steps/s':>18}{'peak RSS (MiB)':>16}")
    try:
        for dx in args.dx:
            for label, tree in trees:
                r = _bench(tree, dx, args.t_end, args.repeat)
                print(f"{label:<12}{'5b':<6}{r['dx']:>8.3g}{r['particles']:>11d}{r['steps']:>8d}"
                      f"{r['wall_s']:>10.3f}{r['pps']:>18.3e}{r['peak_rss_mib']:>16.1f}")
    finally:
        if tmp is not None:
            tmp.cleanup()


if __name__ == "__main__":
    main()

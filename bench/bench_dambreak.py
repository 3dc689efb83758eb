"""Speed benchmark: particle-steps per second of the wet-bed dam break (5b) on one thread.

    .venv/bin/python bench/bench_dambreak.py [--dx 1.0 0.25] [--t-end 50] [--repeat 3]
                                             [--against REF [--paired]]

Each resolution runs in its own process with NUMBA_NUM_THREADS=1 (compiled kernels come
from numba's cache; a warm-up run is not timed). Prints particles, steps, wall time of
the step loop, particle-steps/s (best of --repeat) and the process's peak resident memory.
``--against REF`` also benchmarks the git commit or tag REF (exported to a temporary
directory, run by the same interpreter), alternating with this tree resolution by
resolution, so both figures come from the same machine in the same minutes.
``--paired`` runs the two trees at once instead, one pinned to each of two CPUs, then with
the CPUs swapped (``bench/_trees.py``: a shared machine's speed drifts between minutes).
Targets: >= 5e6 particle-steps/s on one core (issue 2), >= 1e7 (issue 10). Measured
2026-12-25 against d4819dd, 5b at dx = 0.25 m: alternating, 9.4e6-9.9e6 against 9.0e6-9.8e6
(1b36a3b's kernels, five alternations) and 7.6e6-9.6e6 against 7.9e6-9.0e6 (d290490, three);
paired (d290490) 1.01e7 / 1.05e7 against 8.5e6 / 9.7e6.
"""
import argparse
import json
import os
import subprocess
import sys

from _trees import paired_cpus, run_paired, trees_to_run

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


def _job(root, dx, t_end, repeat):
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PYTHONPATH": root}
    return [sys.executable, "-c", CHILD, str(dx), str(t_end), str(repeat)], env, root


def _result(stdout):
    return json.loads(stdout.strip().splitlines()[-1])


def _bench(root, dx, t_end, repeat):
    argv, env, cwd = _job(root, dx, t_end, repeat)
    out = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, check=True)
    return _result(out.stdout)


def _row(label, r):
    print(f"{label:<14}{'5b':<6}{r['dx']:>8.3g}{r['particles']:>11d}{r['steps']:>8d}"
          f"{r['wall_s']:>10.3f}{r['pps']:>18.3e}{r['peak_rss_mib']:>16.1f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, nargs="+", default=[1.0, 0.25])
    ap.add_argument("--t-end", type=float, default=50.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--against", metavar="REF", help="also benchmark git commit/tag REF")
    ap.add_argument("--paired", action="store_true",
                    help="with --against: both trees at once, one per CPU, then swapped")
    args = ap.parse_args(argv)
    if args.paired and not args.against:
        ap.error("--paired needs --against REF")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees, tmp = trees_to_run(root, args.against)
    print(f"{'tree':<14}{'case':<6}{'dx (m)':>8}{'particles':>11}{'steps':>8}{'wall (s)':>10}"
          f"{'particle-steps/s':>18}{'peak RSS (MiB)':>16}")
    try:
        for dx in args.dx:
            if args.paired:
                cpus = paired_cpus()
                for swap in (False, True):
                    order = trees[::-1] if swap else trees
                    outs = run_paired([_job(tree, dx, args.t_end, args.repeat)
                                       for _, tree in order], cpus)
                    for (label, _), cpu, out in zip(order, cpus, outs):
                        _row(f"{label} @{cpu}", _result(out))
                continue
            for label, tree in trees:
                _row(label, _bench(tree, dx, args.t_end, args.repeat))
    finally:
        if tmp is not None:
            tmp.cleanup()


if __name__ == "__main__":
    main()

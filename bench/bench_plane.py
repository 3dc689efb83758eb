"""Speed of the solver in the plane: particle-steps per second of case 6 (2D dam break over
the conical mound) on one and two threads, beside 5b in 1D.

    .venv/bin/python bench/bench_plane.py [--dx 0.05] [--t-end 2.0] [--threads 1 2] [--set numerics.split=0]
                                          [--against REF [--paired]]

Each run is a process of its own with NUMBA_NUM_THREADS set (kernels from numba's cache;
a short warm-up run is not timed). Target (issue 8): >= 1e6 particle-steps/s on one core
and >= 1.6x that on two. Particle-steps are the steps times the mean of the particle counts
at the start and the end (splitting adds particles). Measured (2-core machine, this
script, alternating with the commit before): 0.3.1 with the default corrected bed term
5.6e5-5.9e5 (1 thread) / 7.8e5 (2 threads), c2191ac 3.1e5-3.2e5 / 4.0e5-4.3e5; the
point bed term (--set numerics.well_balanced=point) 6.6e5 (1 thread); 5b (1D) 6.4e6-6.5e6 /
7.0e6-7.1e6 (c2191ac 5.8e6-6.9e6 / 7.2e6-8.6e6). 0.3.2 (2026-12-24, two runs): case 6
4.75e5 / 5.23e5 (1 thread), 8.62e5 / 9.93e5 (2 threads: 1.81 / 1.90x); 5b 5.6e6 / 6.5e6
and 9.0e6 / 8.2e6. The same solver on 2026-12-25 with the machine otherwise idle (load
below 1), three runs: case 6 8.31e5 / 8.28e5 / 7.90e5 (1 thread), 1.17e6 / 1.22e6 / 1.44e6
(2 threads: 1.41 / 1.47 / 1.82x); 5b 9.99e6 / 6.96e6 / 8.79e6 (1 thread), 1.45e7 / 1.24e7 /
1.42e7 (2 threads). The 2-thread ratio moves with whatever else holds the second core.
``--against REF`` runs the commit REF too, after this tree; ``--paired`` (one thread) both
at once, one pinned to each of two CPUs, then swapped (``bench/_trees.py``). d290490 on
2026-12-25, one thread: case 6 8.5e5 alone in a quiet minute, 6.3e5-6.8e5 in slow ones
beside d4819dd's 6.6e5-6.7e5; paired with d4819dd 7.9e5 / 7.7e5 against 7.1e5 / 5.9e5.
"""
import argparse
import json
import os
import subprocess
import sys

from _trees import paired_cpus, run_paired, trees_to_run

CHILD = r"""
import json, sys, time
from pipeline.scenario import load_scene
from pipeline.simulation import Simulation
path, case, dx, t_end = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
extra = sys.argv[5:]
warm = load_scene(path, case, [f"numerics.dx={4 * dx}", f"output.times=[{t_end / 10}]", *extra])
Simulation(warm, progress=False).run()
scene = load_scene(path, case, [f"numerics.dx={dx}", f"output.times=[{t_end}]", *extra])
sim = Simulation(scene, progress=False)
n0 = sim.model.p.n
t0 = time.perf_counter()
sim.run()
wall = time.perf_counter() - t0
d = sim.diagnostics
# particle-steps: the steps times the mean of the particle counts at the start and the end
# (splitting adds particles along the way)
n_mean = 0.5 * (n0 + sim.model.p.n)
print(json.dumps(dict(particles=sim.model.p.n, n0=n0, steps=d["steps"], wall_s=wall,
                      pps=d["steps"] * n_mean / wall)))
"""


def _job(path, case, dx, t_end, threads, root, extra=()):
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": "1",
           "PYTHONPATH": root}
    return [sys.executable, "-c", CHILD, path, case, str(dx), str(t_end), *extra], env, root


def _result(stdout):
    return json.loads(stdout.strip().splitlines()[-1])


def _run(path, case, dx, t_end, threads, root, extra=()):
    argv, env, cwd = _job(path, case, dx, t_end, threads, root, extra)
    out = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, check=True)
    return _result(out.stdout)


def _row(tree, label, th, r):
    n = f"{r['n0']}->{r['particles']}" if r["n0"] != r["particles"] else str(r["particles"])
    print(f"{tree:<14}{label:<22}{th:>8d}{n:>13}{r['steps']:>8d}{r['wall_s']:>10.2f}"
          f"{r['pps']:>18.3e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override of the 2D scene (e.g. numerics.split=0), repeatable")
    ap.add_argument("--against", metavar="REF", help="also benchmark git commit/tag REF")
    ap.add_argument("--paired", action="store_true",
                    help="with --against and one thread: both trees at once, one per CPU, "
                         "then swapped")
    args = ap.parse_args(argv)
    if args.paired and (not args.against or args.threads != [1]):
        ap.error("--paired needs --against REF and --threads 1")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees, tmp = trees_to_run(root, args.against)
    print(f"{'tree':<14}{'case':<22}{'threads':>8}{'particles':>13}{'steps':>8}{'wall (s)':>10}"
          f"{'particle-steps/s':>18}")
    try:
        _table(args, trees)
    finally:
        if tmp is not None:
            tmp.cleanup()


def _table(args, trees):
    rows = [("case 6 (2D)", "scenarios/case6_mound.toml", "du0", args.dx, args.t_end, args.set),
            ("5b (1D)", "scenarios/case5_dambreak.toml", "wet_bed", 0.25, 50.0, [])]
    for label, path, case, dx, t_end, extra in rows:
        label = f"{label}, dx = {dx:g} m"
        for th in args.threads:
            if args.paired:
                cpus = paired_cpus()
                for order in (trees, trees[::-1]):
                    outs = run_paired([_job(path, case, dx, t_end, th, tree, extra)
                                       for _, tree in order], cpus)
                    for (name, _), cpu, out in zip(order, cpus, outs):
                        _row(f"{name} @{cpu}", label, th, _result(out))
                continue
            for name, tree in trees:
                _row(name, label, th, _run(path, case, dx, t_end, th, tree, extra))


if __name__ == "__main__":
    main()

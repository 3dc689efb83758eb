"""Memory of a run against its number of output times: the writers stream to netCDF, so
peak memory should not grow with the outputs.

    .venv/bin/python bench/bench_output_memory.py [--dx 0.25] [--outputs 10 2000]

Each count runs 5b (wet-bed dam break to t = 50 s) in its own process through
``pipeline.runner.run_to_files`` into a temporary directory and prints the peak resident
memory, the wall time and the size of the files. Target (issue 7): 2,000 output times
within 2x of the peak with 10 (before the streaming writers: 0.29 GiB and 4.9 GiB).
"""
import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import json, pathlib, resource, sys, tempfile, time
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene
dx, n_out, t_end = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
times = [t_end * (k + 1) / n_out for k in range(n_out)]
scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                   [f"numerics.dx={dx}", f"output.times={times}"])
with tempfile.TemporaryDirectory() as d:
    t0 = time.perf_counter()
    paths = run_to_files(scene, d, progress=False)
    wall = time.perf_counter() - t0
    size = sum(p.stat().st_size for p in pathlib.Path(d).rglob("*") if p.is_file())
print(json.dumps(dict(outputs=n_out, wall_s=wall, files_mib=size / 2**20,
                      peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.25)
    ap.add_argument("--outputs", type=int, nargs="+", default=[10, 2000])
    ap.add_argument("--t-end", type=float, default=50.0)
    args = ap.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    print(f"5b, dx = {args.dx:g} m, t_end = {args.t_end:g} s")
    print(f"{'outputs':>8}{'wall (s)':>10}{'files (MiB)':>13}{'peak RSS (MiB)':>16}")
    rows = []
    for n in args.outputs:
        out = subprocess.run([sys.executable, "-c", CHILD, str(args.dx), str(n), str(args.t_end)],
                             cwd=root, capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        print(f"{r['outputs']:>8d}{r['wall_s']:>10.2f}{r['files_mib']:>13.1f}{r['peak_rss_mib']:>16.1f}")
    if len(rows) > 1:
        print(f"peak ratio {rows[-1]['outputs']} / {rows[0]['outputs']} outputs: "
              f"{rows[-1]['peak_rss_mib'] / rows[0]['peak_rss_mib']:.2f}")


if __name__ == "__main__":
    main()

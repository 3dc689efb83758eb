"""Case 6 (the conical mound dam break) in the finite-volume peer ANUGA beside this SPH
solver, both run here in one process, so error and wall time are measured side by side.

    .venv/bin/pip install '.[peers]'          # ANUGA (anuga>=4.2), an optional extra
    .venv/bin/python bench/bench_anuga_case6.py [--sph-dx 0.1 0.05 [0.025]]
        [--anuga-triangles 2000 8000 32000] [--ref-triangles 128000] [--mesh cross|area]
        [--t 4.0] [--out reports/peers_case6_anuga.csv]

The scene is read from ``scenarios/case6_mound.toml`` (case ``du0``) through
``pipeline.scenario``: the domain, the bed formula, the initial water, the walls and the
judged time come from it; ANUGA gets the bed at its mesh vertices and the depth at its
centroids from the same loaders (``bed_elevation``, ``initial_water``).

ANUGA: flow algorithm DE0 (ANUGA 4.2's default), no friction, reflective boundaries on
the four walls, no output files. Meshes: ``cross`` (default) is
``anuga.rectangular_cross_domain`` (n_x x n_y rectangles cut into 4 triangles; a mesh
symmetric about y = 2.5 m, so the symmetry measures the scheme, not the mesh) and
``area`` is ``anuga.create_domain_from_regions`` with a maximum triangle area (an
unstructured Triangle mesh). SPH: the scene as it is at ``numerics.dx`` in ``--sph-dx``
(with the scene's particle splitting, so ``n`` counts the fluid particles at the judged
time and ``n0`` those at t = 0; ANUGA: triangles, both).

Wall time: the solve only (ANUGA's ``evolve`` loop; SPH's ``Simulation.run`` after a short
untimed warm-up that loads numba's cache); the set-up (mesh, quantities; building the
particles) is reported apart, in ``setup_s``; ``cpu_s`` is the solve's CPU time of the
process, which other jobs on a shared machine inflate less than the wall time. Both
single-threaded: NUMBA_NUM_THREADS=1 and OMP_NUM_THREADS=1 are set before numba and ANUGA
are imported.

Error: there is no exact solution. The reference is a finer ANUGA run (``--ref-triangles``,
or the finest of ``--anuga-triangles`` if 0), its depth at the mesh nodes (the mean of the
triangles' reconstructed depths at each node) interpolated linearly on its mesh onto the
common grid (the scene's domain at ``--grid-dx``, default 0.05 m, points on the walls
included); every ANUGA run is sampled so; each SPH run's depth is its own output grid at that
spacing (dry points: 0). ``rel_l1_ref`` = sum |h - h_ref| / sum h_ref over the points wet
(h > 1 mm) in either; ``rel_l1_successive`` the same between a run and the next finer
run of the same method (the finer one in the denominator). ``vol_err``: relative change
of the water volume from t = 0 (ANUGA: ``get_water_volume``; SPH: the run's diagnostics).
Symmetry about the mid-line y_mid of the domain: ``asym_max`` = max |h(x, y) - h(x,
2 y_mid - y)| on the grid (m) and ``asym_rel_l1`` its sum over sum h. ``h_min``: the
smallest depth (ANUGA: at its centroids; SPH: at its particles). The machine is shared
(2 cores, other jobs running): compare ratios and orders of magnitude, not single times.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
import pathlib
import platform
import sys
import time

os.environ["NUMBA_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenarios" / "case6_mound.toml"
WET = 1e-3  # m: a grid point is wet above this depth

COLUMNS = ["method", "scheme", "mesh", "resolution_m", "n", "n0", "steps", "wall_s", "cpu_s",
           "setup_s", "rel_l1_ref", "rel_l1_successive", "vol_err", "asym_max", "asym_rel_l1",
           "h_min", "h_max", "t_end", "grid_dx", "reference", "threads", "machine", "date",
           "anuga_version", "pipeline_version", "notes"]


def load(overrides=()):
    from pipeline.scenario import load_scene

    return load_scene(str(SCENE), "du0", list(overrides))


def common_grid(scene, grid_dx):
    from pipeline.output.grid import grid_axis

    (x0, x1), (y0, y1) = scene.domain.x, scene.domain.y
    return grid_axis(float(x0), float(x1), grid_dx), grid_axis(float(y0), float(y1), grid_dx)


def anuga_mesh_size(n_triangles, scene, mesh):
    """The cross mesh's (n_x, n_y) or the area mesh's maximum triangle area for about
    ``n_triangles`` triangles on the scene's box."""
    (x0, x1), (y0, y1) = scene.domain.x, scene.domain.y
    lx, ly = float(x1) - float(x0), float(y1) - float(y0)
    if mesh == "cross":
        ny = max(1, int(round(np.sqrt(n_triangles / 4.0 * ly / lx))))
        nx = max(1, int(round(n_triangles / 4.0 / ny)))
        return nx, ny
    # Triangle's refinement gives a mean area of about 0.65 of the maximum
    return lx * ly / n_triangles / 0.65


def run_anuga(scene, n_triangles, mesh, t_end, xg, yg):
    import anuga

    from pipeline.scenario import bed_elevation, initial_water

    (x0, x1), (y0, y1) = (tuple(map(float, scene.domain.x)), tuple(map(float, scene.domain.y)))
    sides = {"left": scene.domain.left, "right": scene.domain.right,
             "bottom": scene.domain.south, "top": scene.domain.north}
    if any(v != "wall" for v in sides.values()):
        raise NotImplementedError(f"only walls are set up in ANUGA here, not {sides}")
    t0 = time.perf_counter()
    size = anuga_mesh_size(n_triangles, scene, mesh)
    if mesh == "cross":
        nx, ny = size
        domain = anuga.rectangular_cross_domain(nx, ny, len1=x1 - x0, len2=y1 - y0,
                                                origin=(x0, y0))
        res = (x1 - x0) / nx
        desc = f"rectangular_cross {nx} x {ny}"
    else:
        domain = anuga.create_domain_from_regions(
            [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            boundary_tags={"bottom": [0], "right": [1], "top": [2], "left": [3]},
            maximum_triangle_area=size, use_cache=False, verbose=False)
        res = float(np.sqrt(2.0 * size))
        desc = f"Triangle, max area {size:.4g} m^2"
    domain.set_flow_algorithm("DE0")
    domain.set_store(False)
    domain.set_quantity("friction", 0.0)
    domain.set_quantity("elevation", lambda x, y: bed_elevation(scene, x, y))
    # the meshes here have a zero georeference: relative coordinates are absolute
    cx, cy = domain.get_centroid_coordinates(absolute=True).T
    depth0, _, _ = initial_water(scene, cx, cy)
    elev_c = domain.quantities["elevation"].centroid_values.copy()
    domain.quantities["stage"].set_values(elev_c + depth0, location="centroids")
    wall = anuga.Reflective_boundary(domain)
    domain.set_boundary({tag: wall for tag in domain.get_boundary_tags()})
    v0 = domain.get_water_volume()
    setup = time.perf_counter() - t0
    t1, c1 = time.perf_counter(), time.process_time()
    for _ in domain.evolve(yieldstep=t_end, finaltime=t_end):
        pass
    wall_s, cpu_s = time.perf_counter() - t1, time.process_time() - c1
    v1 = domain.get_water_volume()
    h_c = (domain.quantities["stage"].centroid_values
           - domain.quantities["elevation"].centroid_values)
    hg = _sample_nodes(domain, xg, yg)
    return dict(method="ANUGA", scheme=f"DE0/anuga-{anuga.__version__}", mesh=mesh,
                resolution_m=res, n=int(domain.get_number_of_triangles()),
                n0=int(domain.get_number_of_triangles()),
                steps=int(getattr(domain, "number_of_steps", -1)), wall_s=wall_s, cpu_s=cpu_s,
                setup_s=setup, vol_err=(v1 - v0) / v0, h_min=float(h_c.min()),
                h_max=float(h_c.max()), notes=desc), np.clip(hg, 0.0, None)


def _sample_nodes(domain, xg, yg):
    """ANUGA's depth at the grid points: the node values (the mean of the triangles'
    reconstructed depths at each node, a continuous field) interpolated linearly on its
    own mesh (a continuous field keeps a symmetric mesh's symmetry where a grid point is
    on an edge; points outside the mesh, by round-off: the nearest node)."""
    from matplotlib.tri import LinearTriInterpolator, Triangulation
    from scipy.spatial import cKDTree

    x, y, stage, tris = domain.quantities["stage"].get_vertex_values(xy=True, smooth=True)
    elev, _ = domain.quantities["elevation"].get_vertex_values(xy=False, smooth=True)
    x, y = np.asarray(x) + domain.geo_reference.xllcorner, \
        np.asarray(y) + domain.geo_reference.yllcorner
    depth = np.asarray(stage) - np.asarray(elev)
    X, Y = np.meshgrid(xg, yg)
    hg = LinearTriInterpolator(Triangulation(x, y, np.asarray(tris)), depth)(X, Y)
    hg = np.ma.filled(hg.astype(float), np.nan)
    out = ~np.isfinite(hg)
    if out.any():
        hg[out] = depth[cKDTree(np.c_[x, y]).query(np.c_[X[out], Y[out]])[1]]
    return hg


def run_sph(dx, t_end, grid_dx, warm=True):
    from pipeline.output.memory import MemoryWriter, scene_grid, scene_grid_y
    from pipeline.simulation import Simulation

    times = f"output.times=[{t_end}]"
    if warm:  # loads (or compiles) numba's kernels: not timed
        Simulation(load([f"numerics.dx={4 * dx}", f"output.times=[{t_end / 20}]"]),
                   progress=False).run()
    scene = load([f"numerics.dx={dx}", times, f"output.grid_dx={grid_dx}"])
    t0 = time.perf_counter()
    sim = Simulation(scene, progress=False)
    mem = MemoryWriter(sim.output_schedule, scene_grid(scene), dict(scene.output.interpolation),
                       scene_grid_y(scene))
    sim.output_writers["memory"] = mem
    setup = time.perf_counter() - t0
    n0 = int((sim.model.p.kind[:sim.model.p.n] == 0).sum())
    t1, c1 = time.perf_counter(), time.process_time()
    sim.run()
    wall_s, cpu_s = time.perf_counter() - t1, time.process_time() - c1
    d = sim.diagnostics
    hg = np.nan_to_num(np.asarray(mem.grid["h"][-1], dtype=float), nan=0.0)
    hp = np.asarray(mem.particles["h"][-1])
    vol = d["water_volume"]
    return dict(method="SPH", scheme="this project", mesh="particles", resolution_m=dx,
                n=int(hp.size), n0=n0, steps=int(d["steps"]), wall_s=wall_s, cpu_s=cpu_s,
                setup_s=setup,
                vol_err=(vol[-1] - vol[0]) / vol[0], h_min=float(hp.min()),
                h_max=float(hp.max()), notes=f"h capped at t_end: {d['h_capped'][-1]}"), \
        np.clip(hg, 0.0, None)


def rel_l1(h, ref):
    m = (h > WET) | (ref > WET)
    return float(np.abs(h - ref)[m].sum() / ref[m].sum())


def asymmetry(h):
    """Grid rows mirrored about the domain's mid-line (the grid is symmetric about it)."""
    d = np.abs(h - h[::-1, :])
    return float(d.max()), float(0.5 * d.sum() / h.sum())


def _pct(v):
    return "-" if not np.isfinite(v) else ("(ref)" if v == 0 else f"{v:.3%}")


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{platform.system()} {platform.machine()}, {cpu}, {os.cpu_count()} cpus, " \
           f"Python {platform.python_version()}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sph-dx", type=float, nargs="+", default=[0.1, 0.05],
                    help="SPH particle spacings (m); 0.025 adds a long run (30 min and more "
                    "on a shared 2-core machine)")
    ap.add_argument("--anuga-triangles", type=int, nargs="+", default=[2000, 8000, 32000],
                    help="about how many triangles per ANUGA mesh")
    ap.add_argument("--ref-triangles", type=int, default=128000,
                    help="the reference ANUGA run's triangles (0: the finest of "
                         "--anuga-triangles is the reference)")
    ap.add_argument("--mesh", choices=["cross", "area"], default="cross")
    ap.add_argument("--t", type=float, default=4.0, help="judged time (s), an output "
                    "time of the scene")
    ap.add_argument("--grid-dx", type=float, default=0.05, help="common grid spacing (m)")
    ap.add_argument("--out", default="reports/peers_case6_anuga.csv")
    args = ap.parse_args(argv)
    try:
        import anuga
    except ImportError:
        sys.exit("ANUGA is not installed: .venv/bin/pip install '.[peers]' (anuga>=4.2)")

    import pipeline

    scene = load()
    if not any(abs(args.t - t) < 1e-9 for t in scene.output_times):
        ap.error(f"--t {args.t}: not an output time of the scene {scene.output_times}")
    xg, yg = common_grid(scene, args.grid_dx)
    y_mid = 0.5 * sum(map(float, scene.domain.y))
    if not np.allclose(yg + yg[::-1], 2 * y_mid):
        ap.error(f"--grid-dx {args.grid_dx}: the grid is not symmetric about y = {y_mid}")
    tri = sorted(args.anuga_triangles)
    rows, fields = [], []

    def done(row, h):
        rows.append(row)
        fields.append(h)
        print(f"  {row['method']} {row['notes']}: {row['n']} in {row['wall_s']:.2f} s",
              file=sys.stderr, flush=True)

    print(f"case 6 to t = {args.t:g} s, one thread each; running ...", file=sys.stderr)
    for n in tri:
        done(*run_anuga(scene, n, args.mesh, args.t, xg, yg))
    if args.ref_triangles:
        ref_row, h_ref = run_anuga(scene, args.ref_triangles, args.mesh, args.t, xg, yg)
        print(f"  reference ANUGA {ref_row['notes']}: {ref_row['n']} in "
              f"{ref_row['wall_s']:.2f} s", file=sys.stderr, flush=True)
        ref_row["notes"] += " (the reference)"
    else:
        ref_row, h_ref = rows[-1], fields[-1]
    reference = f"ANUGA DE0 {ref_row['notes'].replace(' (the reference)', '')}, " \
                f"{ref_row['n']} triangles"
    for k, dx in enumerate(sorted(args.sph_dx, reverse=True)):
        done(*run_sph(dx, args.t, args.grid_dx, warm=(k == 0)))
    if args.ref_triangles:
        rows.append(ref_row)
        fields.append(h_ref)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%MZ")
    prov = dict(t_end=args.t, grid_dx=args.grid_dx, reference=reference, threads=1,
                machine=machine(), date=stamp, anuga_version=anuga.__version__,
                pipeline_version=pipeline.__version__ if hasattr(pipeline, "__version__")
                else "")
    for i, (row, h) in enumerate(zip(rows, fields)):
        row.update(prov)
        row["rel_l1_ref"] = rel_l1(h, h_ref)
        row["asym_max"], row["asym_rel_l1"] = asymmetry(h)
        finer = [j for j in range(len(rows)) if rows[j]["method"] == row["method"]
                 and rows[j]["resolution_m"] < row["resolution_m"]]
        nxt = max(finer, key=lambda j: rows[j]["resolution_m"]) if finer else None
        row["rel_l1_successive"] = rel_l1(h, fields[nxt]) if nxt is not None else float("nan")
    print(f"\ncase 6 (scenarios/case6_mound.toml, du0), depth at t = {args.t:g} s on a "
          f"{args.grid_dx:g} m grid; reference: {reference}")
    head = (f"{'method':<7}{'res (m)':>9}{'n':>8}{'steps':>7}{'wall s':>9}{'cpu s':>9}"
            f"{'setup s':>9}"
            f"{'rel L1 ref':>12}{'successive':>12}{'vol err':>10}{'asym max m':>12}"
            f"{'h min':>10}")
    print(head)
    for r in rows:
        print(f"{r['method']:<7}{r['resolution_m']:>9.4g}{r['n']:>8d}{r['steps']:>7d}"
              f"{r['wall_s']:>9.2f}{r['cpu_s']:>9.2f}{r['setup_s']:>9.2f}"
              f"{_pct(r['rel_l1_ref']):>12}"
              f"{_pct(r['rel_l1_successive']):>12}{r['vol_err']:>10.1e}{r['asym_max']:>12.2e}"
              f"{r['h_min']:>10.2e}")
    print(f"(successive: against the next finer run of the same method; machine: "
          f"{prov['machine']}, shared with other jobs: wall times are noisy)")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

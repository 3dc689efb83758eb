"""The 2D dam break over a dry bed (scenarios/dambreak_2d.toml, case dry_bed): centre-line rel.
L1 of depth and velocity, the particle and grid front errors and the domain-mean depth error at
each output, for the spacings given. usage: bench_dambreak2d_centre.py 0.1,0.05,0.025 [overrides]"""
import sys, tempfile, time
from pipeline.scenario import load_scene
from pipeline.runner import run_to_files
from pipeline.compare import run_metrics

dxs = [float(a) for a in sys.argv[1].split(",")]
extra = sys.argv[2:]
for dx in dxs:
    t0 = time.time()
    scene = load_scene("scenarios/dambreak_2d.toml", "dry_bed", [f"numerics.dx={dx}"] + extra)
    with tempfile.TemporaryDirectory() as d:
        paths = run_to_files(scene, d, progress=False)
        r = run_metrics(paths["summary"].parent, scene)
    print(dx, " | ".join(f"t={t}: L1 {r[t]['l1_h']*100:.3f}% L1u {r[t]['l1_u']*100:.2f}% front part {r[t]['front_err_particle_dx']:+.2f}dx grid {r[t]['front_err_grid_dx']:+.2f}dx dommean {r[t]['l1_h_domain_mean']*1e3:.2f}mm" for t in sorted(r) if t > 0), f"{time.time()-t0:.0f}s", flush=True)

"""Stiff diffusion (issue 8): wall time and error for each Du and scheme.

The 1D half-and-half pool (C = 1 over half of a still 50 m pool with walls, depth 1 m,
dx = 1 m) to t = 0.05 s (one CFL step) for Du = 1e2, 1e4, 1e5, 1e7: each scheme's wall time
(compiled kernels, the run loop only), its rate evaluations per step (for "implicit": CG
iterations + 1, each a sparse product, not a neighbour sum), max |C - C_explicit| and
max |C - exp(t L) C0| (L: the SPH operator as a matrix at the still positions, the exact
answer the explicit path converges to). Beside them, dense solves of the same step
(accuracy only): backward Euler (what "implicit" solves, with scipy's CG iterations to
1e-12) and TR-BDF2. Then the same on a 14 x 14 plane of particles (explicit up to
--explicit-2d-max); with --dambreak, case 5b with Du = 100 to 20 s by RKL2 and Chebyshev;
with --case3, case 3 (dx = 10 m) to --case3-t with Du = 0, and Du = 1e5 by "implicit" and
(to --case3-chebyshev-t) "chebyshev".

    .venv/bin/python bench/bench_stiff_diffusion.py [--du 1e2,1e4,1e5,1e7] [--dambreak] [--case3]
        [--case3-repeat N]

The explicit run at Du = 1e7 is 2.4 million steps (about 2 min); --explicit-max 1e5 skips it.

Measured (2 cores shared with other jobs, load 7-10; one numba thread):

    NUMBA_NUM_THREADS=1 .venv/bin/python bench/bench_stiff_diffusion.py --explicit-max 1e5 \
        --explicit-2d-max 1e4 --case3 --case3-chebyshev-t 20

- case 3 to 200 s: Du = 0 11.3 s (681 steps, 16.5 ms/step); Du = 1e5 implicit 30.7 s,
  2.73x the Du = 0 run (43 CG iterations a step on average, 58 at most, none stopped by
  the cap, no excursion beyond the range of C before ``keep_bounds``); Chebyshev 35.5x a
  step (213 rate evaluations, 587 ms/step, to 20 s). The wall-time ratio varies with the
  machine's load: five pairs of CLI runs (``pipeline run scenarios/case3_disk.toml --case
  du0`` / ``--case du1e5``, NUMBA_NUM_THREADS=1) gave 2.1, 2.3, 2.8, 3.4, 3.6 (best times
  8.8 s and 27.1 s: 3.1); after the CG's vector updates were made serial, 8.5 s and
  23.5 s (2.8x). With 2 numba threads (the default there: 4,022 particles) every parallel
  region waits for a busy core: 1.7x and 5.2x in two pairs. With Jacobi alone
  (``Diffusion.coarse = 0``) CG needs 180 iterations a step and the ratio is about 5.
  After the pair forces were computed once per pair (the flow 1.5x faster, the solve not),
  idle machine, 2026-12-15: Du = 0 3.4 s (5.0 ms/step), Du = 1e5 implicit 10.2 s
  (15.0 ms/step, 43.1 CG iterations a step): 2.99x, at the issue's 3x. Per step
  (cProfile): CG 7.1 ms, the pair list of the operator 2.1 ms, the coarse level 1.4 ms,
  the flow's pair pass 2.9 ms, the bed 1.3 ms. A first guess from the last step's change
  left CG at 42.7 iterations a step (not kept);
- case 3 with CG deflated by the aggregates (DEF2; ``sph.implicit``) and stopped at
  max |r| <= 1e-8 max |C| (``Diffusion.cg_tol``; it was 1e-12), 2 cores shared with two
  other jobs (load 2.6-3.6), one thread, 2026-12-15:

      NUMBA_NUM_THREADS=1 .venv/bin/python bench/bench_stiff_diffusion.py --du 1e5 \
          --explicit-max 1e4 --explicit-2d-max 1e4 --case3 --case3-repeat 4 \
          --case3-chebyshev-t 0

  Du = 0 and Du = 1e5 alternately, least of 3 or 4: 2.34x (4.35 s and 10.15 s; CPU
  2.83 s and 6.40 s, 2.26x), 2.67x and 2.09x as the load went from 2.5 to 4 (2.48x
  before the transposed restriction). CG iterations 18.5 a step on average, 31 at most
  (41 and 58 before), none stopped by the cap, no excursion beyond the range of C, the
  solute balance within 1.5e-15 of the solute. Pairs of CLI runs (``pipeline run
  scenarios/case3_disk.toml --case du0`` / ``--case du1e5``), least of 4 each,
  alternately with b4a8b9d: Du = 1e5 6.90 s against Du = 0 2.91 s (2.37x); b4a8b9d
  9.22 s against 2.94 s (3.14x); the CPU time of such runs (least of 4 each, load 2.8-3):
  2.41x (8.31 s, 3.45 s), b4a8b9d 3.27x (11.56 s, 3.54 s). Per step (the step at 60 s,
  least of 100): the operator's pair list 1.6-1.8 ms, the coarse level (aggregates,
  T = S R^T and its transpose, A_c and its factor) 0.35 ms, CG 3.2 ms (20 iterations of
  0.14 ms: the product 0.09 ms, the deflation 0.03 ms); before: 1.8, 1.0 and 6.3 ms (44
  iterations). Against the 1e-12
  stop of b4a8b9d, C at 200 s moves by 1.2e-10 of max C, the solute in the channel by
  1e-10 of itself, and L1 of C against the walled exact (``pipeline compare``) from
  0.9519468031091827 to 0.9519468031046242; at 20 s backward Euler itself is 3 % of max C
  off the Chebyshev exponential. Kept out: aggregates of 2 h (15 iterations instead of
  20 at the step at 60 s, 2 % faster: within the noise), a symmetric gathering of the
  pairs (each fluid pair once: 1.31 ms against 1.67 ms, before the transpose it needs),
  the pair test on r^2 before the square root (no gain), 32-bit columns (no gain);
- pool and plane: "implicit" equals the dense backward-Euler solve (to cg_tol + eps beta;
  to 1e-12 + eps beta at cg_tol = 1e-12), and differs from exp(t L) C0 by backward
  Euler's first-order error, 0.064 (1e2), 0.117 (1e4), 0.029 (1e5), 3.1e-4 (1e7) on the
  line, the same to the digits shown at cg_tol = 1e-8 and 1e-12 (min and max C move in
  the ninth digit at 1e2), in 18-21 iterations (31-49 before deflation and the 1e-8 stop;
  plane 20-38, was 37-65; Chebyshev: 24-6,509 rate evaluations, exact to 1e-11): the
  scheme for the equilibrium of stiff diffusion, not for its transient
  (tests/test_implicit_diffusion.py).
"""
import argparse
import os
import sys
import time

import numpy as np
from scipy.linalg import expm, solve
from scipy.sparse import csr_matrix, diags
from scipy.sparse.linalg import cg

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from test_stiff_diffusion import _pool, explicit_plane, plane_model  # noqa: E402

from pipeline.simulation import Simulation  # noqa: E402
from pipeline.simulation.diffusion import operator_matrix  # noqa: E402

T = 0.05


def run_pool(du, scheme):
    scene = _pool(du, scheme)
    sim = Simulation(scene, progress=False)
    m = sim.model
    m.update()
    f = m.fluid()
    c0 = m.p.conc[0, :m.p.n][f].copy()
    t0 = time.perf_counter()
    steps = 0
    while sim.time < T - 1e-12:
        sim.advance(min(m.stable_dt(scene.numerics.cfl), T - sim.time))
        steps += 1
    wall = time.perf_counter() - t0
    evals = m.diffusion.max_stages if scheme != "explicit" else 2
    return m, f, c0, m.p.conc[0, :m.p.n][f].copy(), wall, steps, evals


def implicit(L, mvec, c0, dt, steps):
    """Backward Euler and TR-BDF2 (gamma = 2 - sqrt 2) over ``steps`` steps of ``dt``, and
    the CG iterations of the backward-Euler system M (I - dt L) C = M C0 (SPD) to 1e-12."""
    n = L.shape[0]
    eye = np.eye(n)
    be = c0.copy()
    tb = c0.copy()
    g = 2.0 - np.sqrt(2.0)
    its = 0
    a = csr_matrix(np.diag(mvec) @ (eye - dt * L))
    pre = diags(1.0 / a.diagonal())
    for _ in range(steps):
        count = [0]
        x, _info = cg(a, mvec * be, x0=be, rtol=1e-12, atol=0.0, M=pre,
                      callback=lambda _x: count.__setitem__(0, count[0] + 1))
        its = max(its, count[0])
        be = solve(eye - dt * L, be)
        u1 = solve(eye - 0.5 * g * dt * L, (eye + 0.5 * g * dt * L) @ tb)
        w = (1.0 - g) / (2.0 - g) * dt
        tb = solve(eye - w * L, (u1 - (1.0 - g) ** 2 * tb) / (g * (2.0 - g)))
    return be, tb, its


def line(dus, explicit_max):
    print("1D pool, 50 particles, t = 0.05 s")
    print(f"{'Du':>8} {'scheme':>10} {'steps':>7} {'evals/step':>10} {'wall s':>8} "
          f"{'max|C-C_expl|':>13} {'max|C-exact|':>13} {'min C':>12} {'max C':>12}")
    for du in dus:
        rows = {}
        ref = None
        for scheme in ("explicit", "rkl2", "chebyshev", "implicit"):
            if scheme == "explicit" and du > explicit_max:
                continue
            m, f, c0, c, wall, steps, evals = run_pool(du, scheme)
            if ref is None or scheme == "chebyshev":
                L = operator_matrix(m, 0)[np.ix_(f, f)]
                ref = expm(T * L) @ c0
                mvec = m.p.m[:m.p.n][f]
            rows[scheme] = (c, wall, steps, evals)
        be, tb, its = implicit(L, mvec, c0, T / rows["chebyshev"][2], rows["chebyshev"][2])
        rows["backward Euler"] = (be, float("nan"), rows["chebyshev"][2], its)
        rows["TR-BDF2"] = (tb, float("nan"), rows["chebyshev"][2], 2 * its)
        ce = rows.get("explicit", (None,))[0]
        for name, (c, wall, steps, evals) in rows.items():
            dex = np.abs(c - ce).max() if ce is not None else float("nan")
            print(f"{du:8.0e} {name:>10} {steps:7d} {evals:10d} {wall:8.3f} {dex:13.2e} "
                  f"{np.abs(c - ref).max():13.2e} {c.min():12.9f} {c.max():12.9f}")


def plane(dus, explicit_max):
    print("\n2D square of 14 x 14 jittered particles (no walls), t = 0.05 s")
    print(f"{'Du':>8} {'scheme':>10} {'steps':>7} {'evals/step':>10} {'wall s':>8} "
          f"{'max|C-C_expl|':>13} {'max|C-exact|':>13} {'min C':>12} {'max C':>12}")
    for du in dus:
        ref = None
        out = {}
        for scheme in ("explicit", "rkl2", "chebyshev", "implicit"):
            if scheme == "explicit" and du > explicit_max:
                continue
            m = plane_model(du, scheme)
            if ref is None:
                ref = expm(T * operator_matrix(m, 0)) @ m.p.conc[0]
            t0 = time.perf_counter()
            if scheme == "explicit":
                steps, evals = explicit_plane(m, T), 2
            else:
                m.diffusion.after_step(m, T)
                steps, evals = 1, m.diffusion.max_stages
            out[scheme] = (m.p.conc[0].copy(), time.perf_counter() - t0, steps, evals)
        ce = out.get("explicit", (None,))[0]
        for name, (c, wall, steps, evals) in out.items():
            dex = np.abs(c - ce).max() if ce is not None else float("nan")
            print(f"{du:8.0e} {name:>10} {steps:7d} {evals:10d} {wall:8.3f} {dex:13.2e} "
                  f"{np.abs(c - ref).max():13.2e} {c.min():12.9f} {c.max():12.9f}")


def dambreak():
    from pipeline.runner import run_scene
    from pipeline.scenario import load_scene

    print("\ncase 5b, Du = 100, to t = 20 s")
    res = {}
    for scheme in ("rkl2", "chebyshev"):
        scene = load_scene("scenarios/case5_dambreak.toml", "wet_bed_du100",
                           ["output.times=[20.0]", f'numerics.diffusion="{scheme}"'])
        t0 = time.perf_counter()
        r = run_scene(scene, progress=False)
        wall = time.perf_counter() - t0
        x, c = r.particle_array("x")[:, -1], r.particle_array("C")[:, -1]
        mass = np.array(r.diagnostics["solute_mass"])[:, 0]
        res[scheme] = (x, c)
        print(f"{scheme:>10}: wall {wall:6.2f} s, evaluations/step <= "
              f"{r.diagnostics['rkl2_max_stages']}, mass drift {abs(mass[-1] - mass[0]) / mass[0]:.1e}, "
              f"C in [{c.min():.12f}, {c.max():.12f}]")
    (xr, cr), (xc, cc) = res["rkl2"], res["chebyshev"]
    print(f"max |C_chebyshev - C_rkl2| = {np.abs(np.interp(xc, xr, cr) - cc).max():.2e}")


def case3(t_end, cheb_t_end, repeat=1):
    """Case 3 (4,000 particles, dx = 10 m) to ``t_end``: Du = 0, Du = 1e5 by the implicit
    scheme and (to ``cheb_t_end``; 0: not run) by Chebyshev; wall time of the run
    (kernels compiled; the least of ``repeat`` runs, Du = 0 and the implicit one
    alternately; beside it the least CPU time of the process, which a busy machine
    inflates less), steps, rate evaluations (CG iterations or Chebyshev terms) per step,
    the ratio of the wall time per step to the Du = 0 run's, and for the implicit run the
    range of C and the solute balance (what the fluid holds against what crossed the open
    sections) relative to the initial solute."""
    from pipeline.scenario import load_scene

    print(f"\ncase 3, dx = 10 m, to t = {t_end:g} s (Chebyshev to {cheb_t_end:g} s), "
          f"{os.environ.get('NUMBA_NUM_THREADS', 'all')} numba threads, least of {repeat}")
    runs = [("du0", None, t_end), ("du1e5", "implicit", t_end)]
    best = {}
    for _ in range(repeat):
        for case, scheme, t in runs:
            over = [f"output.times=[{t}]"] + ([f'numerics.diffusion="{scheme}"'] if scheme else [])
            scene = load_scene("scenarios/case3_disk.toml", case, over)
            t0, c0 = time.perf_counter(), time.process_time()
            sim = Simulation(scene, progress=False).run()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if scheme not in best or wall < best[scheme][0]:
                best[scheme] = (wall, sim, min(cpu, best.get(scheme, (0, 0, cpu))[2]))
            else:
                best[scheme] = best[scheme][:2] + (min(cpu, best[scheme][2]),)
    if cheb_t_end > 0:
        scene = load_scene("scenarios/case3_disk.toml", "du1e5", [
            f"output.times=[{cheb_t_end}]", 'numerics.diffusion="chebyshev"'])
        t0, c0 = time.perf_counter(), time.process_time()
        sim = Simulation(scene, progress=False).run()
        best["chebyshev"] = (time.perf_counter() - t0, sim, time.process_time() - c0)
    base = cpu_base = None
    for scheme, (wall, sim, cpu) in best.items():
        d = sim.diagnostics
        dif = sim.model.diffusion
        per = wall / d["steps"]
        cpu_per = cpu / d["steps"]
        if base is None:
            base, cpu_base = per, cpu_per
        extra = ""
        if scheme == "implicit":
            m0 = d["solute_mass"][0][0]
            lo = min(c[0] for c in d["c_min"])
            hi = max(c[0] for c in d["c_max"])
            bal = max(abs(r[0]) for r in d["solute_balance_residual"]) / m0
            extra = (f", CG iterations/step {dif.iterations / max(dif.solves, 1):.1f} (max "
                     f"{dif.max_stages - 1}), unconverged {dif.unconverged}, "
                     f"max excursion {dif.max_excursion:.1e}, C in [{lo:.3g}, {hi:.3g}], "
                     f"balance {bal:.1e} of the solute")
        elif scheme:
            extra = f", evaluations/step <= {d['rkl2_max_stages']}"
        print(f"{'du0' if scheme is None else 'du1e5':>6} {scheme or '':>9}: "
              f"wall {wall:7.2f} s (CPU {cpu:7.2f} s), {d['steps']} steps, {1e3 * per:6.2f} "
              f"ms/step, x{per / base:5.2f} per step (CPU x{cpu_per / cpu_base:5.2f}){extra}",
              flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--du", default="1e2,1e4,1e5,1e7")
    ap.add_argument("--explicit-max", type=float, default=1e7)
    ap.add_argument("--explicit-2d-max", type=float, default=1e5)
    ap.add_argument("--dambreak", action="store_true")
    ap.add_argument("--case3", action="store_true")
    ap.add_argument("--case3-t", type=float, default=200.0)
    ap.add_argument("--case3-chebyshev-t", type=float, default=200.0)
    ap.add_argument("--case3-repeat", type=int, default=1)
    a = ap.parse_args()
    dus = [float(v) for v in a.du.split(",")]
    run_pool(1e2, "rkl2")              # compile (or load) the kernels outside the timings
    run_pool(1e2, "chebyshev")
    run_pool(1e2, "explicit")
    run_pool(1e2, "implicit")
    line(dus, a.explicit_max)
    plane(dus, a.explicit_2d_max)
    if a.dambreak:
        dambreak()
    if a.case3:
        case3(a.case3_t, a.case3_chebyshev_t, a.case3_repeat)


if __name__ == "__main__":
    main()

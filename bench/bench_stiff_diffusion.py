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
- pool and plane: "implicit" equals the dense backward-Euler solve (to 1e-12 + eps beta),
  and differs from exp(t L) C0 by backward Euler's first-order error, 0.064 (1e2), 0.117
  (1e4), 0.029 (1e5), 3.1e-4 (1e7) on the line, in 31-49 iterations (Chebyshev: 24-6,509
  rate evaluations, exact to 1e-11): the scheme for the equilibrium of stiff diffusion,
  not for its transient (tests/test_implicit_diffusion.py).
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


def case3(t_end, cheb_t_end):
    """Case 3 (4,000 particles, dx = 10 m) to ``t_end``: Du = 0, Du = 1e5 by the implicit
    scheme and (to ``cheb_t_end``) by Chebyshev; wall time of the run (kernels compiled),
    steps, rate evaluations (CG iterations or Chebyshev terms) per step, and the ratio of
    the wall time per step to the Du = 0 run's."""
    from pipeline.scenario import load_scene

    print(f"\ncase 3, dx = 10 m, to t = {t_end:g} s (Chebyshev to {cheb_t_end:g} s), "
          f"{os.environ.get('NUMBA_NUM_THREADS', 'all')} numba threads")
    base = None
    for case, scheme, t in (("du0", None, t_end), ("du1e5", "implicit", t_end),
                            ("du1e5", "chebyshev", cheb_t_end)):
        over = [f"output.times=[{t}]"] + ([f'numerics.diffusion="{scheme}"'] if scheme else [])
        scene = load_scene("scenarios/case3_disk.toml", case, over)
        t0 = time.perf_counter()
        sim = Simulation(scene, progress=False).run()
        wall = time.perf_counter() - t0
        d = sim.diagnostics
        dif = sim.model.diffusion
        per = wall / d["steps"]
        base = per if base is None else base
        extra = ""
        if scheme == "implicit":
            extra = (f", CG iterations/step {dif.iterations / max(dif.solves, 1):.1f} (max "
                     f"{dif.max_stages - 1}), unconverged {dif.unconverged}, "
                     f"max excursion {dif.max_excursion:.1e}")
        elif scheme:
            extra = f", evaluations/step <= {d['rkl2_max_stages']}"
        print(f"{case:>6} {scheme or '':>9}: wall {wall:7.1f} s, {d['steps']} steps, "
              f"{1e3 * per:6.1f} ms/step, x{per / base:5.2f} per step{extra}", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--du", default="1e2,1e4,1e5,1e7")
    ap.add_argument("--explicit-max", type=float, default=1e7)
    ap.add_argument("--explicit-2d-max", type=float, default=1e5)
    ap.add_argument("--dambreak", action="store_true")
    ap.add_argument("--case3", action="store_true")
    ap.add_argument("--case3-t", type=float, default=200.0)
    ap.add_argument("--case3-chebyshev-t", type=float, default=200.0)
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
        case3(a.case3_t, a.case3_chebyshev_t)


if __name__ == "__main__":
    main()

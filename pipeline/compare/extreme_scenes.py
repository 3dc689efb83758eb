"""The scenes and checks of the extremes matrix (:mod:`.extremes`): each builder returns the
dict of a scenario case, each check ``(result, scene) -> (ok, measured text)`` judges a run
against an exact solution (``pipeline.exact``) or an invariant, with its bound said in the
text.
"""
from __future__ import annotations

import math

import numpy as np

from ..exact import ritter, stoker
from ..exact.pool import closed_pool_step
from ..exact.sloshing import thacker_omega, thacker_planar, thacker_shorelines
from ..exact.sloshing import wall_bore

G = 9.81
EPS = np.finfo(float).eps


# ---- helpers --------------------------------------------------------------------------
def _scene(name, x, water, *, left="wall", right="wall", dx, times, bed=None, tracer=None,
           numerics=None, boundary=None, grid_dx=None):
    d = {"name": name, "domain": {"x": list(x), "left": left, "right": right},
         "water": water, "numerics": {"dx": dx, **(numerics or {})},
         "output": {"times": list(times), "grid_dx": grid_dx or dx}}
    if bed:
        d["bed"] = bed
    if tracer:
        d["tracer"] = tracer
    if boundary:
        d["boundary"] = boundary
    return d


def _last(r, name):
    return r.particle_array(name)[:, -1]


def _fluid_last(r, name):
    v = _last(r, name)
    return v[np.isfinite(v)]


def _rel_l1(h, he, x=None):
    """sum |h - he| / sum |he| (on a uniform grid the spacing cancels)."""
    return float(np.abs(h - he).sum() / max(np.abs(he).sum(), 1e-300))


def _volume_drift(r):
    v = np.asarray(r.diagnostics["water_volume"], float)
    return float(np.max(np.abs(v - v[0])) / v[0])


def _solute_drift(r):
    m = np.asarray(r.diagnostics["solute_mass"], float)
    return float(np.max(np.abs(m - m[0])) / max(np.abs(m[0]).max(), 1e-300))


# ---- diffusion in a closed pool --------------------------------------------------------
POOL = 50.0


def _pool(du, scheme, t):
    return _scene(f"pool_du{du:g}_{scheme}".replace("+", ""), (0.0, POOL), [{"x": [0.0, POOL], "depth": 1.0}],
                  dx=0.5, times=[t], numerics={"diffusion": scheme},
                  tracer={"C": {"Du": du, "initial": [{"x": [0.0, POOL / 2], "value": 1.0}]}})


def pool_exact(x, t, du, length=POOL, modes=4000):
    """The exact C of the pool scene (``pipeline.exact.pool.closed_pool_step``)."""
    return closed_pool_step(x, t, du, length, modes)


def _check_pool(bound):
    def check(r, scene):
        du = scene.tracer["C"].Du
        t = r.times[-1]
        x = _last(r, "x")
        c = _last(r, "C")
        err = float(np.max(np.abs(c - pool_exact(x, t, du))))
        drift = _solute_drift(r)
        ok = err <= bound(du, t) and drift <= 1e-12 and c.min() >= -1e-12 and c.max() <= 1 + 1e-12
        return ok, (f"max |C - exact| {err:.2e} (bound {bound(du, t):.1e}), C in "
                    f"[{c.min():.3g}, {c.max():.3g}], solute drift {drift:.1e}")
    return check


def _pool_bound_mixed(du, t):
    # the interface lies between two particles, so the particles' initial state is the same
    # step; the profile spans sqrt(4 Du t) = 14 m = 28 dx at 0.5 s, where the operator's
    # error on its modes is O((k h)^2) ~ 2e-3 relative (measured 5e-5 explicit, 1.2e-4
    # Chebyshev; 2.6e-3 before the lattice moment was divided out of Du)
    return 1e-3


def _pool_bound_uniform(du, t):
    # every mode but the mean has decayed below exp(-Du (pi / L)^2 t): the answer is 1/2
    return max(1e-6, 2.0 * math.exp(-du * (math.pi / POOL) ** 2 * t))


def _check_unchanged(bound_per_du_t_over_dx2):
    def check(r, scene):
        du = scene.tracer["C"].Du
        t = r.times[-1]
        c0 = r.particle_array("C")[:, 0]
        c = _last(r, "C")
        change = float(np.max(np.abs(c - c0)))
        bound = bound_per_du_t_over_dx2 * du * t / scene.numerics.dx ** 2
        terms_ok = du > 0 or "tracer_diffusion" not in " ".join(r.terms)
        return (change <= bound and terms_ok,
                f"max |C(t) - C(0)| {change:.2e} (bound {bound:.1e}); terms {', '.join(r.terms) or '-'}")
    return check


# ---- a slope with friction -------------------------------------------------------------
SLOPE = 1e-3


def _slope(n, t):
    return _scene(f"slope_n{n:g}", (0.0, 1000.0), [{"x": [0.0, 1000.0], "depth": 1.0}],
                  dx=5.0, times=[t], bed={"elevation": f"-{SLOPE} * x", "manning_n": n})


def slope_velocity(t, n, depth=1.0, slope=SLOPE, g=G):
    """Uniform water on a uniform slope from rest: du/dt = g S (1 - u^2 / u_n^2), so
    u = u_n tanh(g S t / u_n) with the normal velocity u_n = d^(2/3) S^(1/2) / n (g S t
    without friction)."""
    if n == 0.0:
        return g * slope * t
    un = depth ** (2.0 / 3.0) * math.sqrt(slope) / n
    return un * math.tanh(g * slope * t / un)


def _check_slope(r, scene):
    n = float(scene.bed.manning_n)
    t = r.times[-1]
    x = _last(r, "x")
    u = _last(r, "u")
    h = _last(r, "h")
    c = math.sqrt(G * 1.0)
    inner = (x > c * t + 50.0) & (x < 1000.0 - c * t - 50.0)   # no wave from a wall yet
    ue = slope_velocity(t, n)
    err = float(np.max(np.abs(u[inner] - ue)) / ue)
    # the friction term is integrated implicitly over steps of ~0.4 s against a time scale
    # u_n / (g S) of 3.2 s (n = 1) to 32 s (n = 0.1): first-order error well below 1e-3
    ok = err <= 1e-3 and u[inner].min() > 0.0 and h.min() > 0.0
    return ok, (f"interior u {u[inner].mean():.4g} m/s, exact {ue:.4g} (max rel. error "
                f"{err:.1e}, bound 1e-3), min u {u[inner].min():.3g}, min depth {h.min():.3g} m")


# ---- dam breaks ------------------------------------------------------------------------
def _dambreak(ratio, dx=0.1, t=6.0, cfl=None, name=None):
    water = [{"x": [0.0, 50.0], "depth": 1.0}]
    if ratio > 0:
        water.append({"x": [50.0, 100.0], "depth": ratio})
    numerics = {} if cfl is None else {"cfl": cfl}
    return _scene(name or f"dambreak_ratio_{ratio:g}", (0.0, 100.0), water, dx=dx, times=[t],
                  numerics=numerics)


def dambreak_exact(x, t, ratio, h_left=1.0, x0=50.0):
    if ratio == 0.0:
        return ritter(x, t, h0=h_left, x0=x0, g=G)
    return stoker(x, t, h_left=h_left, h_right=ratio * h_left, x0=x0, g=G)


def dambreak_error(scene, x, h, t, x0=50.0):
    """The depth error of a dam break scene (h_l = 1 m behind x0, the second water region's
    depth ahead, none: dry) relative to what the flow changed, sum |h - h_exact| /
    sum |h_exact - h(0)| over x at t; with the exact (h, u) there."""
    hs = [w.depth for w in scene.water]
    ratio = float(hs[1]) if len(hs) > 1 else 0.0
    he, ue = dambreak_exact(x, t, ratio, x0=x0)
    h_init = np.where(x < x0, 1.0, ratio)
    return float(np.abs(h - he).sum() / np.abs(he - h_init).sum()), he, ue


def _check_dambreak(bound):
    def check(r, scene):
        err, he, ue = dambreak_error(scene, r.grid_x, np.nan_to_num(r.grid_array("h")[-1]),
                                     r.times[-1])
        u = _fluid_last(r, "u")
        u_bound = 2.0 * math.sqrt(G)                 # Ritter's front: every exact speed is below
        ok = err <= bound and np.abs(u).max() <= 1.05 * u_bound and _volume_drift(r) <= 1e-12
        return ok, (f"depth error / change {err:.3f} (bound {bound:g}), max |u| "
                    f"{np.abs(u).max():.3f} m/s (exact bound {u_bound:.3f}), exact max "
                    f"{np.abs(ue).max():.3f}, steps {r.diagnostics['steps']}")
    return check


# ---- thin film down a slope -----------------------------------------------------------
def _film_slope(t=30.0):
    # the waves of a 1e-5 m film travel at 1 cm/s: the CFL step is set by the speed alone,
    # so the outputs every second make the loop step through the acceleration
    return _scene("film_1e-5_on_slope", (0.0, 400.0), [{"x": [0.0, 400.0], "depth": 1e-5}],
                  dx=0.5, times=[float(k) for k in range(1, int(t) + 1)],
                  bed={"elevation": "-0.01 * x"})


def _check_film(r, scene):
    t = r.times[-1]
    x = _last(r, "x")
    u = _last(r, "u")
    h = _last(r, "h")
    ue = G * 0.01 * t                                 # frictionless: free acceleration g S t
    inner = (x > 0.5 * G * 0.01 * t * t + 10.0) & (x < 390.0)
    err = float(np.max(np.abs(u[inner] - ue)) / ue)
    ok = (err <= 0.02 and h.min() > 0.0 and np.abs(u).max() <= 1.05 * ue
          and _volume_drift(r) <= 1e-12 and r.diagnostics["steps"] < 20_000)
    return ok, (f"interior u {u[inner].mean():.4g} m/s, exact g S t = {ue:.4g} (max rel. error "
                f"{err:.1e}), max |u| {np.abs(u).max():.4g}, min depth {h.min():.2e} m, "
                f"steps {r.diagnostics['steps']}")


# ---- lake at rest with a dry bump crest ------------------------------------------------
BUMP = "where((x > 8) & (x < 12), 0.2 - 0.05 * (x - 10)**2, 0.0)"


def _dry_crest(t=20.0):
    return _scene("lake_dry_bump_crest", (0.0, 25.0), [{"x": [0.0, 25.0], "surface": 0.15}],
                  dx=0.05, times=[t], bed={"elevation": BUMP})


def _check_still(bound_u):
    def check(r, scene):
        u = _fluid_last(r, "u")
        eta = _fluid_last(r, "eta")
        h = _fluid_last(r, "h")
        umax = float(np.abs(u).max())
        ok = umax <= bound_u and h.min() > 0.0 and _volume_drift(r) <= 1e-12
        return ok, (f"max |u| {umax:.2e} m/s (bound {bound_u:g}), surface "
                    f"[{eta.min():.4f}, {eta.max():.4f}] m, min depth {h.min():.2e} m")
    return check


# ---- sloshing in a parabolic basin (Thacker) ------------------------------------------
TH = {"h0": 1.0, "a": 10.0, "amplitude": 0.5, "xc": 15.0}


def _thacker(dx=0.05):
    w = thacker_omega(TH["h0"], TH["a"])
    period = 2.0 * math.pi / w
    slope = TH["amplitude"] * w / G
    times = [round(period * k / 4.0, 6) for k in (1, 2, 3, 4)]
    return _scene("thacker_sloshing", (0.0, 30.0),
                  [{"x": [0.0, 30.0], "surface": f"-{slope!r} * (x - {TH['xc']!r})"}],
                  dx=dx, times=times,
                  bed={"elevation": f"{TH['h0']!r} * ((x - {TH['xc']!r})**2 / {TH['a']!r}**2 - 1)"})


def _check_thacker(r, scene):
    x = r.grid_x
    worst, shore = 0.0, 0.0
    for k, t in enumerate(r.times):
        if t <= 0.0:
            continue
        h = np.nan_to_num(r.grid_array("h")[k])
        he, _ = thacker_planar(x, t, **TH)
        worst = max(worst, _rel_l1(h, he))
        px = r.particle_array("x")[:, k]
        px = px[np.isfinite(px)]
        lo, hi = thacker_shorelines(t, **TH)
        shore = max(shore, abs(px.min() - lo), abs(px.max() - hi))
    dx = scene.numerics.dx
    ok = worst <= 0.01 and shore <= 2.0 * dx and _volume_drift(r) <= 1e-12
    return ok, (f"worst rel. L1 depth over a period {worst:.4f} (bound 0.01), worst shoreline "
                f"offset {shore:.3f} m = {shore / dx:.1f} dx (bound 2 dx)")


# ---- supercritical inflow --------------------------------------------------------------
def _supercritical(froude, t=None):
    d = 0.5
    u = froude * math.sqrt(G * d)
    t = t or 2.0 * 500.0 / u
    return _scene(f"supercritical_fr{froude:g}", (0.0, 500.0),
                  [{"x": [0.0, 500.0], "depth": d, "velocity": u}], left="inflow",
                  right="outflow", dx=2.5, times=[t],
                  boundary={"left": {"velocity": u, "depth": d}, "right": {}})


def _check_uniform(r, scene):
    d = float(scene.water[0].depth)
    u0 = float(scene.water[0].velocity)
    x = _last(r, "x")
    inner = np.isfinite(x) & (x > 20.0) & (x < 480.0)
    h = _last(r, "h")[inner]
    u = _last(r, "u")[inner]
    eh = float(np.max(np.abs(h - d)) / d)
    eu = float(np.max(np.abs(u - u0)) / u0)
    ok = eh <= 0.01 and eu <= 0.01
    return ok, f"max rel. deviation depth {eh:.1e}, velocity {eu:.1e} (bound 1e-2)"


# ---- a flow into a dead-end wall -------------------------------------------------------
def _dead_end(t=80.0):
    return _scene("flow_into_wall", (0.0, 500.0),
                  [{"x": [0.0, 500.0], "depth": 1.0, "velocity": 1.0}], left="inflow",
                  right="wall", dx=1.0, times=[t], boundary={"left": {"velocity": 1.0}})


def _check_bore(r, scene):
    t = r.times[-1]
    h1, s = wall_bore(1.0, 1.0)
    x = r.grid_x
    h = np.nan_to_num(r.grid_array("h")[-1])
    xb = 500.0 + s * t
    behind = (x > xb + 20.0) & (x < 490.0)
    eh = float(np.max(np.abs(h[behind] - h1)) / h1)
    mid = 0.5 * (1.0 + h1)                          # where the bore crosses half height
    above = np.nonzero((h > mid) & (x > 100.0))[0]
    xs = float(x[above[0]]) if above.size else float("nan")
    dx = scene.numerics.dx
    ok = eh <= 5e-3 and abs(xs - xb) <= 3.0 * dx
    return ok, (f"depth behind the bore {np.mean(h[behind]):.4f} m, exact {h1:.4f} (max rel. "
                f"error {eh:.1e}, bound 5e-3); bore at {xs:.1f} m, exact {xb:.1f} m (bound 3 dx)")


# ---- resolution ------------------------------------------------------------------------
def _column(dx, t=0.2):
    return _scene(f"ritter_column_dx{dx:g}", (0.0, 10.0), [{"x": [0.0, 1.0], "depth": 1.0}],
                  dx=dx, times=[t])


def _check_column(r, scene):
    t = r.times[-1]
    x = r.grid_x
    h = np.nan_to_num(r.grid_array("h")[-1])
    he, _ = ritter(x, t, h0=1.0, x0=1.0, g=G)
    err = _rel_l1(h, he)
    u = _fluid_last(r, "u")
    ok = (np.abs(u).max() <= 1.05 * 2.0 * math.sqrt(G) and _volume_drift(r) <= 1e-12
          and _fluid_last(r, "h").min() > 0.0)
    return ok, (f"{int(round(1.0 / scene.numerics.dx))} particles across the column: rel. L1 "
                f"depth {err:.3f} (reported, not judged), max |u| {np.abs(u).max():.3f} m/s "
                f"(bound {1.05 * 2 * math.sqrt(G):.3f}), volume drift {_volume_drift(r):.1e}")


def _fine(t=1.0):
    return _scene("ritter_1e5_particles", (0.0, 2000.0), [{"x": [0.0, 1000.0], "depth": 1.0}],
                  dx=0.01, times=[t], grid_dx=0.01)


def _check_fine(r, scene):
    t = r.times[-1]
    x = r.grid_x
    sel = (x > 980.0) & (x < 1010.0)
    h = np.nan_to_num(r.grid_array("h")[-1])[sel]
    he, _ = ritter(x[sel], t, h0=1.0, x0=1000.0, g=G)
    err = _rel_l1(h, he)
    n = r.diagnostics["n_particles"]
    ok = n >= 100_000 and err <= 0.01 and _volume_drift(r) <= 1e-12
    return ok, (f"{n} particles, rel. L1 depth over the wave {err:.4f} (bound 1e-2: below "
                f"5a's at dx = 0.5 m), {r.diagnostics['steps']} steps")


# ---- a long run ------------------------------------------------------------------------
def _long(steps):
    # 20 particles sloshing in a 20 m box with a diffusing tracer: about 0.1 s a step
    return _scene(f"long_run_{int(steps)}_steps", (0.0, 20.0),
                  [{"x": [0.0, 20.0], "surface": "1 + 0.05 * cos(pi * x / 20)"}], dx=1.0,
                  times=[steps * 0.0875], numerics={"max_steps": int(3 * steps), "cfl": 0.25},
                  tracer={"C": {"Du": 0.01, "initial": [{"x": [0.0, 10.0], "value": 1.0}]}})


def _check_long(r, scene):
    steps = r.diagnostics["steps"]
    vol, sol = _volume_drift(r), _solute_drift(r)
    # round-off grows at most like the number of operations on each sum: a bound of
    # eps sqrt(steps) * 100 (random walk, 100 terms a step)
    bound = 100.0 * EPS * math.sqrt(steps)
    ok = vol <= bound and sol <= bound
    return ok, (f"{steps} steps: water volume drift {vol:.1e}, solute drift {sol:.1e} "
                f"(bound 100 eps sqrt(steps) = {bound:.1e})")

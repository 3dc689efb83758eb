"""The 2D rows of the extremes matrix (issue 9: "carry every check to 2D"): small scenes in
a plane (``domain.y``, walls on the box's sides, open sections across its ends, a
paraboloid basin), each judged by an exact solution or an invariant, with its bound said in
the row's text. The checks share the 1D helpers of :mod:`.extreme_scenes`; what a plane
adds is judged too: the transverse velocity of a flow uniform across (free-slip side walls
keep it zero), every particle inside the box, the particle count.

``rows_2d(Row)`` builds the rows (``Row`` passed in so that this module needs nothing of
:mod:`.extremes`).
"""
from __future__ import annotations

import math

import numpy as np

from ..exact.sloshing import (thacker_omega, thacker_planar_2d, thacker_shoreline_2d,
                              wall_bore)
from .extreme_scenes import (G, _check_long, _check_unchanged, _fluid_last, _last, _long,
                             _pool_bound_mixed,
                             _pool_bound_uniform, _scene, _solute_drift, _volume_drift,
                             dambreak_error, pool_exact, slope_velocity)


# ---- helpers --------------------------------------------------------------------------
def _scene2(name, x, y, water, **kw):
    d = _scene(name, x, water, **kw)
    d["domain"]["y"] = list(y)
    return d


def _inside(r, scene):
    """Every particle present at the last output lies in the box (to 1e-9 m)."""
    x, y = _fluid_last(r, "x"), _fluid_last(r, "y")
    (x0, x1), (y0, y1) = scene.domain.x, scene.domain.y
    tol = 1e-9
    return bool(np.all((x >= x0 - tol) & (x <= x1 + tol) & (y >= y0 - tol) & (y <= y1 + tol)))


def _centre_row(r, scene, k=-1):
    """The grid depth along the centre line y = (y0 + y1) / 2 at output ``k``."""
    y0, y1 = scene.domain.y
    j = int(np.argmin(np.abs(r.grid_y - 0.5 * (y0 + y1))))
    return np.nan_to_num(r.grid_array("h")[k][j])


def _vmax(r):
    return float(np.abs(_fluid_last(r, "v")).max())


# ---- diffusion in a closed basin, tracer uniform in y ----------------------------------
POOL = 50.0


def _pool2(du, scheme, t):
    """The 1D pool (50 m, depth 1 m, C = 1 over the left half) 2.5 m wide: five lattice
    rows between free-slip walls, so C stays uniform in y and the cosine series along x is
    exact."""
    return _scene2(f"pool2d_du{du:g}_{scheme}".replace("+", ""), (0.0, POOL), (0.0, 2.5),
                   [{"x": [0.0, POOL], "depth": 1.0}], dx=0.5, times=[t],
                   numerics={"diffusion": scheme},
                   tracer={"C": {"Du": du, "initial": [{"x": [0.0, POOL / 2], "value": 1.0}]}})


def _check_pool2(bound):
    def check(r, scene):
        du = scene.tracer["C"].Du
        t = r.times[-1]
        x, y, c = _last(r, "x"), _last(r, "y"), _last(r, "C")
        err = float(np.max(np.abs(c - pool_exact(x, t, du))))
        # across y: the spread of C among the particles of one lattice column
        col = np.floor(x / scene.numerics.dx).astype(int)     # the lattice at (k + 1/2) dx
        spread = max(float(np.ptp(c[col == k])) for k in np.unique(col))
        drift = _solute_drift(r)
        b = bound(du, t)
        ok = (err <= b and drift <= 1e-12 and c.min() >= -1e-12 and c.max() <= 1 + 1e-12
              and spread <= b and _inside(r, scene) and np.ptp(y) > 0)
        return ok, (f"max |C - exact| {err:.2e} (bound {b:.1e}), spread across y {spread:.1e}, "
                    f"C in [{c.min():.3g}, {c.max():.3g}], solute drift {drift:.1e}")
    return check


def _check_unchanged2(r, scene):
    c0 = r.particle_array("C")[:, 0]
    c = _last(r, "C")
    change = float(np.max(np.abs(c - c0)))
    no_term = "tracer_diffusion" not in " ".join(r.terms)
    return (change == 0.0 and no_term,
            f"max |C(t) - C(0)| {change:.1e} (bound 0); terms {', '.join(r.terms) or '-'}")


# ---- friction on a slope, a channel with side walls ------------------------------------
SLOPE = 1e-3


def _slope2(n, t=30.0):
    return _scene2(f"slope2d_n{n:g}", (0.0, 1000.0), (0.0, 20.0),
                   [{"x": [0.0, 1000.0], "depth": 1.0}], dx=5.0, times=[t],
                   bed={"elevation": f"-{SLOPE} * x", "manning_n": n})


def _check_slope2(r, scene):
    n = float(scene.bed.manning_n)
    t = r.times[-1]
    x, u, h = _last(r, "x"), _last(r, "u"), _last(r, "h")
    c = math.sqrt(G * 1.0)
    inner = (x > c * t + 50.0) & (x < 1000.0 - c * t - 50.0)   # no wave from an end wall yet
    ue = slope_velocity(t, n)
    err = float(np.max(np.abs(u[inner] - ue)) / ue)
    vmax = _vmax(r)
    ok = (err <= 1e-3 and u[inner].min() > 0.0 and h.min() > 0.0 and vmax <= 1e-6 * ue
          and _inside(r, scene))
    return ok, (f"interior u {u[inner].mean():.4g} m/s, exact {ue:.4g} (max rel. error "
                f"{err:.1e}, bound 1e-3), min u {u[inner].min():.3g}, max |v| {vmax:.1e} "
                f"(bound 1e-6 u), min depth {h.min():.3g} m")


# ---- dam breaks in a channel with side walls -------------------------------------------
DAM_X0, DAM_L = 12.0, 24.0


def _dambreak2(ratio, dx=0.1, t=1.5, cfl=None, name=None):
    """h_l = 1 m behind a dam at x = 12 m in a 24 m x 0.5 m channel (five rows): the
    rarefaction head reaches x = 7.3 m and Ritter's tip 21.4 m at 1.5 s, both clear of
    the end walls."""
    water = [{"x": [0.0, DAM_X0], "depth": 1.0}]
    if ratio > 0:
        water.append({"x": [DAM_X0, DAM_L], "depth": ratio})
    numerics = {} if cfl is None else {"cfl": cfl}
    return _scene2(name or f"dambreak2d_ratio_{ratio:g}", (0.0, DAM_L), (0.0, 0.5), water,
                   dx=dx, times=[t], numerics=numerics)


def _check_dambreak2(bound):
    def check(r, scene):
        err, _, _ = dambreak_error(scene, r.grid_x, _centre_row(r, scene), r.times[-1],
                                   x0=DAM_X0)
        speed = np.hypot(_fluid_last(r, "u"), _fluid_last(r, "v"))
        u_bound = 2.0 * math.sqrt(G)
        # the exact flow has v = 0: the mass-weighted rms of v within 1 % of sqrt(g h_l)
        v, m = _fluid_last(r, "v"), _fluid_last(r, "mass")
        v_rms = float(np.sqrt((m * v * v).sum() / m.sum()))
        v_bound = 0.01 * math.sqrt(G)
        ok = (err <= bound and speed.max() <= 1.05 * u_bound and _volume_drift(r) <= 1e-12
              and v_rms <= v_bound and _inside(r, scene))
        return ok, (f"centre-line depth error / change {err:.3f} (bound {bound:g}), max speed "
                    f"{speed.max():.3f} m/s (exact bound {u_bound:.3f}), rms v {v_rms:.1e} "
                    f"(bound {v_bound:.3f}), max |v| {_vmax(r):.1e} m/s, steps "
                    f"{r.diagnostics['steps']}")
    return check


# ---- sloshing in a paraboloid (Thacker's planar solution) ------------------------------
TH2 = {"h0": 0.2, "a": 2.0, "amplitude": 0.3, "xc": 3.0, "yc": 3.0}


def _thacker2(dx=0.1, quarters=(1, 2, 3, 4)):
    w = thacker_omega(TH2["h0"], TH2["a"])
    period = 2.0 * math.pi / w
    slope = TH2["amplitude"] * w / G
    times = [round(period * k / 4.0, 6) for k in quarters]
    xc, yc, a, h0 = TH2["xc"], TH2["yc"], TH2["a"], TH2["h0"]
    return _scene2("thacker2d_sloshing", (0.0, 6.0), (0.0, 6.0),
                   [{"x": [0.0, 6.0], "surface": f"-{slope!r} * (x - {xc!r})"}],
                   dx=dx, times=times,
                   bed={"elevation": f"{h0!r} * (((x - {xc!r})**2 + (y - {yc!r})**2) / "
                                     f"{a!r}**2 - 1)"})


def _check_thacker2(bound_l1, bound_shore):
    def check(r, scene):
        X, Y = np.meshgrid(r.grid_x, r.grid_y)
        worst, shore = 0.0, 0.0
        for k, t in enumerate(r.times):
            if t <= 0.0:
                continue
            h = np.nan_to_num(r.grid_array("h")[k])
            he, _, _ = thacker_planar_2d(X, Y, t, **TH2)
            worst = max(worst, float(np.abs(h - he).sum() / he.sum()))
            px, py = r.particle_array("x")[:, k], r.particle_array("y")[:, k]
            ok_p = np.isfinite(px)
            px, py = px[ok_p], py[ok_p]
            cx, cy, rad = thacker_shoreline_2d(t, **TH2)
            # the wet disk's extent along x and across y
            shore = max(shore, abs(px.min() - (cx - rad)), abs(px.max() - (cx + rad)),
                        abs(py.min() - (cy - rad)), abs(py.max() - (cy + rad)))
        dx = scene.numerics.dx
        ok = worst <= bound_l1 and shore <= bound_shore * dx and _volume_drift(r) <= 1e-12
        return ok, (f"worst rel. L1 depth over a period {worst:.4f} (bound {bound_l1:g}), worst "
                    f"shoreline extent offset {shore:.3f} m = {shore / dx:.1f} dx (bound "
                    f"{bound_shore:g} dx), steps {r.diagnostics['steps']}")
    return check


# ---- lake at rest with a dry mound crest ----------------------------------------------
MOUND = "where((x - 3)**2 + (y - 3)**2 < 4, 0.2 - 0.05 * ((x - 3)**2 + (y - 3)**2), 0.0)"


def _dry_mound(t=20.0, dx=0.1):
    """The 1D row's bump turned about its axis: a paraboloid mound 0.2 m high, base radius
    2 m, at the centre of a 6 m x 6 m box under a still surface at 0.15 m, its crest
    (r < 1 m) dry; as on the line, from a plain start to 20 s."""
    return _scene2("lake2d_dry_mound_crest", (0.0, 6.0), (0.0, 6.0),
                   [{"x": [0.0, 6.0], "surface": 0.15}], dx=dx, times=[5.0, 10.0, 15.0, t],
                   bed={"elevation": MOUND})


def _check_still2(bound_u):
    def check(r, scene):
        speed = np.hypot(_fluid_last(r, "u"), _fluid_last(r, "v"))
        eta, h = _fluid_last(r, "eta"), _fluid_last(r, "h")
        umax = float(speed.max())
        ok = umax <= bound_u and h.min() > 0.0 and _volume_drift(r) <= 1e-12 and _inside(r, scene)
        return ok, (f"max |v| {umax:.2e} m/s (bound {bound_u:g}), surface "
                    f"[{eta.min():.4f}, {eta.max():.4f}] m, min depth {h.min():.2e} m")
    return check


# ---- supercritical inflow through an open section --------------------------------------
def _supercritical2(froude, length=250.0):
    d = 0.5
    u = froude * math.sqrt(G * d)
    t = 2.0 * length / u
    return _scene2(f"supercritical2d_fr{froude:g}", (0.0, length), (0.0, 10.0),
                   [{"x": [0.0, length], "depth": d, "velocity": u}], left="inflow",
                   right="outflow", dx=2.5, times=[t],
                   boundary={"left": {"velocity": u, "depth": d}, "right": {}})


def _check_uniform2(r, scene):
    d = float(scene.water[0].depth)
    u0 = float(scene.water[0].velocity)
    x1 = float(scene.domain.x[1])
    x = _last(r, "x")
    inner = np.isfinite(x) & (x > 20.0) & (x < x1 - 20.0)
    h, u, v = _last(r, "h")[inner], _last(r, "u")[inner], _last(r, "v")[inner]
    eh = float(np.max(np.abs(h - d)) / d)
    eu = float(np.max(np.abs(u - u0)) / u0)
    ev = float(np.max(np.abs(v)) / u0)
    ok = eh <= 0.01 and eu <= 0.01 and ev <= 0.01 and _inside(r, scene)
    return ok, (f"max rel. deviation depth {eh:.1e}, velocity {eu:.1e}, |v| / u {ev:.1e} "
                f"(bound 1e-2), {int(inner.sum())} particles judged")


# ---- a flow driven into a dead-end wall across a channel -------------------------------
def _dead_end2(t=40.0, length=200.0):
    return _scene2("flow_into_wall_2d", (0.0, length), (0.0, 4.0),
                   [{"x": [0.0, length], "depth": 1.0, "velocity": 1.0}], left="inflow",
                   right="wall", dx=1.0, times=[t], boundary={"left": {"velocity": 1.0}})


def _check_bore2(bound_h, bound_pos):
    def check(r, scene):
        t = r.times[-1]
        h1, s = wall_bore(1.0, 1.0)
        x = r.grid_x
        x1 = float(scene.domain.x[1])
        h = _centre_row(r, scene)
        xb = x1 + s * t
        behind = (x > xb + 20.0) & (x < x1 - 10.0)
        eh = float(np.max(np.abs(h[behind] - h1)) / h1)
        mid = 0.5 * (1.0 + h1)
        above = np.nonzero((h > mid) & (x > 20.0))[0]
        xs = float(x[above[0]]) if above.size else float("nan")
        dx = scene.numerics.dx
        # upstream of the bore the flow is the undisturbed inflow state (h0, u0) = (1, 1)
        px = _last(r, "x")
        up = np.isfinite(px) & (px > 10.0) & (px < xb - 20.0)
        hu, uu = float(_last(r, "h")[up].mean()), float(_last(r, "u")[up].mean())
        e_up = max(abs(hu - 1.0), abs(uu - 1.0))
        ok = (eh <= bound_h and e_up <= bound_h and abs(xs - xb) <= bound_pos * dx
              and _inside(r, scene))
        return ok, (f"centre-line depth behind the bore {np.mean(h[behind]):.4f} m, exact "
                    f"{h1:.4f} (max rel. error {eh:.1e}, bound {bound_h:g}); upstream h "
                    f"{hu:.4f} m, u {uu:.4f} m/s, exact 1, 1 (bound {bound_h:g}); bore at "
                    f"{xs:.1f} m, exact {xb:.1f} m (bound {bound_pos:g} dx); max |v| "
                    f"{_vmax(r):.1e} m/s")
    return check


# ---- resolution: 5 particles across a column ------------------------------------------
def _column2(dx=0.2, t=0.2):
    return _scene2(f"ritter_column2d_dx{dx:g}", (0.0, 10.0), (0.0, 1.0),
                   [{"x": [0.0, 1.0], "depth": 1.0}], dx=dx, times=[t])


def _check_column2(r, scene):
    speed = np.hypot(_fluid_last(r, "u"), _fluid_last(r, "v"))
    b = 1.05 * 2.0 * math.sqrt(G)
    n0 = int(np.isfinite(r.particle_array("x")[:, 0]).sum())
    ok = (speed.max() <= b and _volume_drift(r) <= 1e-12 and _fluid_last(r, "h").min() > 0.0
          and _inside(r, scene))
    return ok, (f"{n0} particles ({int(round(1.0 / scene.numerics.dx))} across the column): "
                f"max speed {speed.max():.3f} m/s (bound {b:.3f}), volume drift "
                f"{_volume_drift(r):.1e}, min depth {_fluid_last(r, 'h').min():.3f} m")


# ---- a long run in a closed box ---------------------------------------------------------
def _long2(steps):
    """The 1D row's box (20 m, a cosine surface sloshing, a diffusing tracer over the left
    half) 5 m wide: 20 x 5 particles, walls all round."""
    d = _long(steps)
    d["name"] = f"long_run_2d_{int(steps)}_steps"
    d["domain"]["y"] = [0.0, 5.0]
    return d


def _check_long2(r, scene):
    ok, text = _check_long(r, scene)
    n = np.asarray(r.diagnostics["n_fluid"])
    ok = ok and n.min() == n.max() and _inside(r, scene)
    return ok, f"{text}; {n.min()} ... {n.max()} particles, all inside: {_inside(r, scene)}"


# ---- the rows --------------------------------------------------------------------------
#: why the paper's point bed term fails the 2D lake at rest with a dry mound crest (measured)
LAKE_REASON = (
    "2D shoreline not at rest: plain start max |v| 1.3e-2, 1.2e-2, 8.7e-2, 1.9e-2 m/s at 5, "
    "10, 15, 20 s, the fastest particles on the shoreline ring (r = 1.15 m, h = 0.012 m, "
    "eta down to 0.118 m at 20 s against 0.15); relaxed start (relax_time = 2 s) 5.3e-3, "
    "3.1e-3, 5.1e-3, 1.0e-2 m/s; the 1D bump meets 5e-3")
# the 1e-6 row failed as on a line until the overrun film was merged (numerics.merge): a film
# particle (1e-6 of a deep particle's mass, h = 2.6e-6 m) overrun by the bore left it at 7.80
# m/s against the bound 2 sqrt(g h_l) = 6.26 (+5 % allowed), in 1,769 steps; now 5.84 m/s
# in 159, the depth error 0.040 (was 0.041). The 1e-3 row: 0.048 -> 0.046, 1,508 -> 623
# steps, rms v 9.9e-3 -> 1.1e-2 m/s (bound 0.031); with the plane's floor below as well,
# 0.047 in 181 steps, rms v 4.6e-3 m/s.
# the 0.05 row failed until a plane's default smoothing-length floor went from 0.2 to 0.6 h0
# (scenario.model.PLANE_H_MIN_FACTOR): the lattice squeezed 6-fold along x under the bore
# shrank h to 0.49 dx, its rows decoupled (2 h below their spacing) and slid apart; 51
# particles in the bore moved across at up to 0.84 m/s (rms v 1.8e-2 m/s; exact v = 0), the
# fastest at 3.35 m/s, 21 % above the exact maximum 2.78. Centre-line depth error / change
# 0.053-0.055 at dx = 0.1 m and 0.046-0.049 at 0.05 (1D on the same scene 0.032 and 0.021);
# with the floor at 0.6 h0: 0.044 at 0.1 m, rms v 4.7e-4 m/s, max |v| 3.9e-3 m/s.


def rows_2d(Row):
    """The 2D rows, each a :class:`Row` of group ``"2D <group>"`` (the 1D group's name)."""
    return [
        Row("2D diffusion", "Du = 0 (2D)", _pool2(0.0, "explicit", 1.0), _check_unchanged2,
            "the 1D pool 2.5 m wide (5 rows, 500 particles): each particle keeps its C "
            "exactly, no diffusion term"),
        Row("2D diffusion", "Du = 1e-9 (2D)", _pool2(1e-9, "explicit", 1.0), _check_unchanged(4.0),
            "C changes by at most 4 Du t / dx^2 (one SPH exchange across the step; the 1D bound)"),
        Row("2D diffusion", "Du = 1e2, explicit (2D)", _pool2(1e2, "explicit", 0.5),
            _check_pool2(_pool_bound_mixed), "max |C - exact cosine series along x| <= 1e-3 "
            "(the 1D bound: the operator's O((k h)^2) error on the resolved modes; measured "
            "4.0e-5) and spread across y <= 1e-3 (measured 1e-16), C in [0, 1], solute to 1e-12"),
        # backward Euler damps the slowest mode by 1 / (1 + dt lambda) a step: 1 / 20 at
        # Du = 1e5 (judged after 10 steps, 0.5 s, as 1D), 1 / 2e4 at 1e8 (two steps, 0.1 s,
        # leave 3e-9). The Chebyshev path at 1e8 costs 5 sqrt(beta) ~ 2e4 rate evaluations a
        # step (24 s): slow
        *[Row("2D diffusion", f"Du = {label}, {scheme} (2D)", _pool2(du, scheme, t),
              _check_pool2(_pool_bound_uniform), f"uniform 1/2 to 1e-6 at {t:g} s (every mode "
              "but the mean decayed), spread across y <= 1e-6, solute to 1e-12", slow=slow)
          for label, du, scheme, t, slow in (("1e5", 1e5, "chebyshev", 0.05, False),
                                             ("1e5", 1e5, "implicit", 0.5, False),
                                             ("1e8", 1e8, "chebyshev", 0.05, True),
                                             ("1e8", 1e8, "implicit", 0.1, False))],
        *[Row("2D friction", f"n = {n:g} on a slope (2D channel)", _slope2(n), _check_slope2,
              "1000 m x 20 m channel, side walls (4 rows): interior u = "
              + ("g S t" if n == 0 else "u_n tanh(g S t / u_n)") + " within 0.1 % (as 1D; "
              f"measured {err}), never reversed, |v| <= 1e-6 u (free slip keeps the flow uniform "
              "across; measured 2e-14 m/s), depth > 0")
          for n, err in ((0.0, "2.1e-5"), (0.1, "9.4e-6"), (1.0, "1.1e-5"))],
        # the error measure falls with c0 t / dx (47 here): the 1D solver on the same scene
        # gives 0.025 / 0.029 / 0.040 / 0.032 / 0.035 (h_r / h_l = 0 / 1e-6 / 1e-3 / 0.05 / 0.5),
        # the 2D one 0.041 / 0.040 / 0.047 / 0.044 / 0.038; the bound 0.05 is 1.25 times the
        # worst 1D number. At 0.99 the change is 0.01 m and its smearing over the bore's few
        # dx dominates: 1D 0.079, 2D 0.095, bound 0.1 (1.25 times 1D). At 1e-3, film
        # particles (7e-4 of the mass) beside the bore move across at up to 0.37 m/s
        # (exact 0): their mass-weighted rms v is 4.6e-3 m/s
        *[Row("2D dam break", f"h_r / h_l = {q:g} (2D channel)", _dambreak2(q),
              _check_dambreak2(b), "24 m x 0.5 m channel (5 rows), dam at 12 m, t = 1.5 s, "
              f"dx = 0.1 m: centre-line sum |h - exact| / sum |exact - h(0)| <= {b:g} (1D on the "
              f"same scene {e1}), every speed within 5 % of 2 sqrt(g h_l), mass-weighted rms v "
              "<= 1 % of sqrt(g h_l) (exact v = 0), volume to 1e-12")
          for q, b, e1 in ((0.0, 0.05, 0.025), (1e-6, 0.05, 0.029), (1e-3, 0.05, 0.040),
                           (0.05, 0.05, 0.032), (0.5, 0.05, 0.035), (0.99, 0.1, 0.079))],
        Row("2D wetting and drying", "sloshing in a paraboloid (Thacker, 2D)", _thacker2(),
            _check_thacker2(0.015, 2.0), "Thacker's planar solution in a paraboloid (h0 0.2 m, "
            "a 2 m, A 0.3 m/s; pipeline.exact.sloshing.thacker_planar_2d), dx = 0.1 m: grid "
            "depth rel. L1 <= 1.5 % (measured 1.13 %, 0.35 % at dx = 0.05: converging at order "
            "1.7) and the wet disk's extent in x and y within 2 dx of the exact circle (as 1D; "
            "measured 1.0 dx, 1.1 dx at 0.05) at T/4 ... T"),
        Row("2D wetting and drying", "lake at rest, mound crest dry (2D)", _dry_mound(),
            _check_still2(5e-3), "the 1D bump turned about its axis: max |v| <= 5e-3 m/s after "
            "20 s from a plain start (the 1D bound), depth > 0. Measured with the default bed "
            "term (numerics.well_balanced = 'corrected', sph.bed) 1.0e-3 m/s; the paper's point "
            "form fails it: " + LAKE_REASON),
        *[Row("2D boundaries", f"supercritical inflow, Froude {fr:g} (2D)", _supercritical2(fr),
              _check_uniform2, "250 m x 10 m, inflow and outflow sections across the ends (4 "
              "rows): uniform depth and velocity within 1 % after two transits (the 1D bound), "
              "|v| <= 1 % of u. Measured: depth 1.3e-14 / 1.0e-14 at Froude 2 / 5, as on a "
              "line (8.9e-3 / 4.0e-3 while the buffer particles had no images across the side "
              "walls, 134fe7a)")
          for fr in (2.0, 5.0)],
        Row("2D boundaries", "flow driven into a dead-end wall (2D channel)", _dead_end2(),
            _check_bore2(5e-3, 3.0), "200 m x 4 m, inflow 1 m/s at 1 m: on the centre line the "
            "reflected bore's depth within 0.5 % (as 1D), the upstream state (1 m, 1 m/s) "
            "within 0.5 %, the bore's position within 3 dx. Measured: 1.3410 m against 1.3418, "
            "upstream 1.0000 m, 1.0000 m/s (the section's buffer particles have their images "
            "across the side walls; without them the inflow delivered 4.9 % less)"),
        Row("2D resolution", "5 particles across a column (2D)", _column2(), _check_column2,
            "a 1 m x 1 m column at dx = 0.2 m (25 particles) released into a 10 m x 1 m box: "
            "runs, speeds within 5 % of 2 sqrt(g h), volume to 1e-12, depth > 0, none outside"),
        Row("2D resolution", "Thacker's paraboloid at dx = 0.05 m (2D, 5,132 particles)",
            {**_thacker2(dx=0.05), "name": "thacker2d_sloshing_dx0.05"},
            _check_thacker2(0.005, 2.0), "as the Thacker row at half the spacing: rel. L1 <= "
            "0.5 % (1.5 % at dx = 0.1 over 2^1.7, the order measured between 0.1 and 0.05; "
            "measured 0.35 %), the disk's extent within 2 dx (measured 1.1 dx)"),
        Row("2D CFL", "CFL 0.05 (2D)", _dambreak2(0.5, cfl=0.05, name="cfl2d_0.05"),
            _check_dambreak2(0.05), "as the 2D dam break h_r / h_l = 0.5"),
        Row("2D CFL", "CFL 1.0 (2D)", _dambreak2(0.5, cfl=1.0, name="cfl2d_1"),
            _check_dambreak2(0.05), "as the 2D dam break h_r / h_l = 0.5, or a clear stop "
            "naming numerics.cfl", may_stop=("numerics.cfl",)),
        Row("2D long run", "1e4 steps (2D box)", _long2(1e4), _check_long2,
            "the 1D row's 20 m box 5 m wide (100 particles sloshing, a diffusing tracer), "
            "closed: particle count constant, none outside, water and solute drift within "
            "100 eps sqrt(steps)"),
    ]

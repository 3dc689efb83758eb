"""Any initial tracer carried by a uniform flow and spread by isotropic diffusion
(``advection_diffusion``, a line or the plane): the exact solution of

    dC/dt + u . grad C = Du lap C        on the unbounded line or plane,

    C(x, t) = bg + integral (C0(xi) - bg) G(x - u t - xi, sigma) dxi,   sigma^2 = 2 Du t,

with G the Gaussian of standard deviation sigma (per axis) and bg the background. The
initial profile is the scene's own (``[case.tracer.NAME]``: formulas, regions, any mix),
sampled on nodes ``1 / resolution`` of a particle spacing apart and taken as their linear
(on a line) or bilinear (in the plane, a tensor grid) interpolant. The convolution of that
interpolant with G is exact on the node lattice (on a line by an FFT convolution, in the
plane by separable weights), then interpolated linearly (bilinearly) between: the hat
function of half-width s centred on a node becomes

    H(a) = [R(a + s) - 2 R(a) + R(a - s)] / s,   R(a) = a Phi(a / sigma) + sigma phi(a / sigma)

(R the Gaussian-smoothed ramp max(a, 0); Phi, phi the standard normal's distribution and
density), and in the plane a node's weight is H(x) H(y). So the reference is exact for
piecewise-linear profiles on the lattice and within O(s^2 C'') of a smooth one between (a
Gaussian pulse of width sigma0 = 50 m: 2e-5 of its peak at s = 0.625 m on a line, 6e-4 at
s = 2.5 m in the plane);
the top hat's jumps are smeared over s (``tophat`` judges it in closed form). With Du = 0
the reference is the scene's profile itself at x - u t (exact; the background where that
lies outside the box).

Walls by images: along an axis whose two ends are walls (a closed pool's ends; the plane's
south and north sides, always walls) the profile is extended by its mirror images about
each wall (the even extension: no flux through a wall), as many as the smoothing reaches,
and the stream along that axis must be 0. No walls inside the box ([[case.walls]]).

Along an open axis, judged while the tracer keeps away from the domain's ends: from t = 0 to the output time
the exact deviation from the background ``margin`` (default 2 dx) inside each end of the box
stays below 1e-6 of the initial largest deviation (in the plane bounded by the profile's
largest deviation across the other axis); later norms are NaN (``valid`` False). An inflow must bring the background. Parameters default to the scene: the uniform
initial depth and velocity, the first tracer, its Du and background.

Record fields: as ``tophat`` (l1_c_particles, l2_c_particles, linf_c_particles; l1_c, l2_c,
linf_c on the grid; c_peak_grid, h_uniformity, u_uniformity, peclet, balance_residual) plus
c_peak_exact, sigma (m), valid.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydantic import Field
from scipy.special import ndtr

from .detect import facts, uniform_stream
from .judge_plane import constant
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, register
from .registry import sample_uniform

__all__ = ["AdvectionDiffusion", "smoothed_hat", "advected_profile"]

#: nodes per particle spacing (per axis) of the initial profile's interpolant
RESOLUTION = {1: 16, 2: 8}
#: most nodes per axis (the plane's weights are (targets x nodes) per axis)
MAX_NODES = {1: 40001, 2: 801}
#: the smoothed hat's reach in sigma (exp(-32) beyond)
SPREAD = 8.0
#: the largest deviation from the background, relative, that may reach the box's ends
TAIL = 1e-6


def _ramp(a, sigma):
    """R(a): max(a, 0) smoothed by the Gaussian of standard deviation sigma."""
    if sigma <= 0.0:
        return np.maximum(a, 0.0)
    z = a / sigma
    return a * ndtr(z) + sigma * np.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)


def smoothed_hat(a, s, sigma):
    """The hat max(0, 1 - |a| / s) convolved with the Gaussian of standard deviation sigma,
    at offsets ``a`` (module docstring)."""
    a = np.asarray(a, float)
    return (_ramp(a + s, sigma) - 2.0 * _ramp(a, sigma) + _ramp(a - s, sigma)) / s


def _weights(targets, nodes, s, sigma, chunk=2000):
    """(targets x nodes) smoothed-hat weights, computed only within reach of each node."""
    reach = s + SPREAD * sigma
    out = np.zeros((targets.size, nodes.size))
    for k0 in range(0, targets.size, chunk):
        a = targets[k0:k0 + chunk, None] - nodes[None, :]
        near = np.abs(a) < reach
        w = np.zeros(a.shape)
        w[near] = smoothed_hat(a[near], s, sigma)
        out[k0:k0 + chunk] = w
    return out


def _line_field(nodes, dev, shift, sigma, x):
    """sum_k dev_k H(x - shift - xi_k) on a line: exact on the node lattice (shifted), by an
    FFT convolution with the smoothed hat sampled there, then linear between its points (so
    memory and time grow with the nodes, not with nodes x targets)."""
    from scipy.signal import fftconvolve

    s = float(nodes[1] - nodes[0])
    if sigma == 0.0:
        return np.interp(x - shift, nodes, dev, left=0.0, right=0.0)
    R = int(math.ceil((s + SPREAD * sigma) / s))
    h = smoothed_hat(np.arange(-R, R + 1) * s, s, sigma)
    full = fftconvolve(dev, h)
    pos = float(nodes[0]) + shift + (np.arange(full.size) - R) * s
    return np.interp(x, pos, full, left=0.0, right=0.0)


def _axis_weights(targets, nodes, sigma, images):
    """(targets x nodes) smoothed-hat weights along one axis of the plane, with ``images``
    mirror images of the nodes about each end folded back onto them (the even extension of
    the profile: a wall at each end; the end nodes, their own images, counted once)."""
    s = float(nodes[1] - nodes[0])
    w = _weights(targets, nodes, s, sigma)
    if images:
        lo, period = float(nodes[0]), 2.0 * float(nodes[-1] - nodes[0])
        inner = np.ones(nodes.size, bool)
        inner[[0, -1]] = False
        for m in range(-images, images + 1):
            if m:
                w += _weights(targets, nodes + m * period, s, sigma)
            w[:, inner] += _weights(targets, (2.0 * lo - nodes + m * period)[inner], s, sigma)
    return w


def advected_profile(nodes, c0, bg, shift, sigma, x, y=None, grid=None, images=(0, 0)):
    """C at (x[, y]) from the profile ``c0`` on ``nodes`` (a line: one array; the plane: a
    pair (xn, yn) with c0[yn, xn]), carried by ``shift`` (a number or (sx, sy)) and spread
    by ``sigma``; the background ``bg`` beyond the nodes. On a line the nodes may come
    mirrored already (:func:`mirrored`); in the plane ``images`` (per axis) folds mirror
    images in, and the field is made exactly on the axes ``grid`` (default: the nodes;
    separable weights) and interpolated bilinearly to (x, y)."""
    x = np.asarray(x, float)
    if y is None:
        dev = np.asarray(c0, float) - bg
        return bg + _line_field(np.asarray(nodes, float), dev, shift, sigma, x.ravel()).reshape(x.shape)
    from scipy.interpolate import RegularGridInterpolator

    xn, yn = (np.asarray(v, float) for v in nodes)
    xg, yg = (xn, yn) if grid is None else (np.asarray(v, float) for v in grid)
    wx = _axis_weights(xg - shift[0], xn, sigma, images[0])
    wy = _axis_weights(yg - shift[1], yn, sigma, images[1])
    field = wy @ (np.asarray(c0, float) - bg) @ wx.T
    y = np.broadcast_to(np.asarray(y, float), x.shape)
    f = RegularGridInterpolator((yg, xg), field, bounds_error=False, fill_value=0.0)
    return bg + f(np.column_stack([y.ravel(), x.ravel()])).reshape(x.shape)


def mirrored(nodes, c, images: int, axis: int = -1):
    """The profile ``c`` on ``nodes`` (evenly spaced, both ends walls) extended by
    ``images`` mirror images beyond each end along ``axis``: the even extension about each
    wall, whose smoothing keeps dC/dn = 0 there (no flux through a wall)."""
    nodes = np.asarray(nodes, float)
    n = nodes.size - 1
    j = np.arange(-images * n, (images + 1) * n + 1)
    k = np.mod(j, 2 * n)
    k = np.where(k > n, 2 * n - k, k)
    return nodes[0] + j * (nodes[1] - nodes[0]), np.take(np.asarray(c, float), k, axis=axis)


class AdvectionParams(Parameters):
    tracer: Optional[str] = None
    u: Optional[float] = Field(default=None, allow_inf_nan=False)
    v: Optional[float] = Field(default=None, allow_inf_nan=False)
    depth: Optional[float] = Field(default=None, gt=0, allow_inf_nan=False)
    Du: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    background: Optional[float] = Field(default=None, allow_inf_nan=False)
    margin: Optional[float] = Field(default=None, ge=0, allow_inf_nan=False)
    resolution: Optional[int] = Field(default=None, ge=1, le=64)


def _summary(r, f):
    return (f"L1 C at the particles {f(r.get('l1_c_particles'))}, on the grid {f(r.get('l1_c'))} "
            f"(grid peak {f(r.get('c_peak_grid'), '.4g')}, exact {f(r.get('c_peak_exact'), '.4g')}); "
            f"sigma {f(r.get('sigma'), '.4g')} m; depth and velocity uniform to "
            f"{f(r.get('h_uniformity'))} / {f(r.get('u_uniformity'))}; solute balance "
            f"residual {f(r.get('balance_residual'))}")


@register
class AdvectionDiffusion(ExactSolution):
    """Any initial tracer in a uniform flow, carried and spread (module docstring)."""

    name = "advection_diffusion"
    title = "any initial tracer carried at u and spread by Du"
    dims = (1, 2)
    Params = AdvectionParams
    report = ReportSpec(sweep_quantities=lambda applies: ["l1_c", "l2_c", "linf_c"],
                        sweep_sets=lambda applies: {"L1 C on the grid": "l1_c"},
                        summary=_summary)

    def from_scene(self, scene):
        def tracer():
            if not scene.tracer_names:
                raise ParameterError("tracer", "the scene has no tracer", self.name)
            return scene.tracer_names[0]

        def water(k):
            def get():
                a, b = (float(v) for v in scene.domain.x)
                xs = np.linspace(a, b, 257)
                ys = None
                if scene.ndim == 2:
                    X, Y = np.meshgrid(xs, np.linspace(*map(float, scene.domain.y), 33))
                    xs, ys = X.ravel(), Y.ravel()
                from ..scenario import initial_water

                d, vel, wet = initial_water(scene, xs, ys)
                inside = np.asarray(wet, bool) & (np.asarray(d) > 0.0)
                if k == "depth":
                    return sample_uniform(d[inside], "depth", self.name, "initial depth")
                vel = np.asarray(vel)
                comp = vel[inside] if vel.ndim == 1 else vel[inside, 0 if k == "u" else 1]
                return sample_uniform(comp, k, self.name, f"initial velocity ({k})")
            return get

        out = {"tracer": tracer, "depth": water("depth"), "u": water("u"),
               "Du": lambda: float(scene.tracer[tracer()].Du),
               "background": lambda: float(scene.tracer[tracer()].background),
               "margin": lambda: 2.0 * float(scene.numerics.dx),
               "resolution": lambda: RESOLUTION[scene.ndim]}
        if scene.ndim == 2:
            out["v"] = water("v")
        return out

    def detect(self, scene):
        """A uniform stream (or still water) over a flat frictionless bed with a tracer
        whose initial value varies."""
        return uniform_stream(scene) and bool(facts(scene).tracers_varying)

    def closed(self, scene) -> tuple:
        """Per axis (x[, y]): both ends walls (the profile mirrored there)."""
        ends = (scene.domain.left, scene.domain.right)
        return (ends == ("wall", "wall"),) + ((True,) if scene.ndim == 2 else ())

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if getattr(scene, "walls", ()):
            raise ParameterError("tracer", "the scene has walls inside its box ([[case.walls]]); "
                                 "the exact solution knows only the box's own sides", self.name)
        for k, shut in zip(("u", "v"), self.closed(scene)):
            vel = getattr(p, k) or 0.0
            if shut and abs(vel) > 1e-12:
                raise ParameterError(k, f"walls at both ends of the {'xy'['uv'.index(k)]} axis "
                                     f"but the stream along it is {vel:g} m/s (uniform flow "
                                     "needs it 0 there)", self.name)
        for side in ("left", "right"):
            if getattr(scene.domain, side) != "inflow":
                continue
            bnd = getattr(scene.boundary, side)
            c_in = None if bnd is None else bnd.tracer.get(p.tracer)
            c_in = constant(c_in) if c_in is not None else p.background
            if c_in is None or abs(c_in - p.background) > 1e-12 * max(1.0, abs(p.background)):
                raise ParameterError("background", f"the {side} inflow brings {p.tracer} other "
                                     f"than the background {p.background:g} (the exact solution "
                                     "is the unbounded line's or plane's)", self.name)
        return p

    # ---- the reference
    def _nodes(self, p, scene):
        """Nodes and the initial profile on them (cached per scene and parameters)."""
        key = (id(scene), p.tracer, p.resolution)
        cache = getattr(self, "_node_cache", None)
        if cache is not None and cache[0] == key:
            return cache[1]
        from ..scenario import initial_tracer

        dx = float(scene.numerics.dx)

        def axis(lo, hi, dim):
            n = min(int(math.ceil((hi - lo) / dx * p.resolution)) + 1, MAX_NODES[dim])
            return np.linspace(lo, hi, max(n, 3))

        a, b = (float(v) for v in scene.domain.x)
        if scene.ndim == 1:
            nodes = axis(a, b, 1)
            c0 = initial_tracer(scene, p.tracer, nodes)
        else:
            ya, yb = (float(v) for v in scene.domain.y)
            nodes = (axis(a, b, 2), axis(ya, yb, 2))
            X, Y = np.meshgrid(*nodes)
            c0 = initial_tracer(scene, p.tracer, X, Y)
        self._node_cache = (key, (nodes, c0))
        return nodes, c0

    def _valid(self, p, scene, nodes, c0, t):
        """Whether, from 0 to t, the disturbance stayed below ``TAIL`` of its largest value
        ``margin`` inside each end of the box (on each axis the largest deviation over the
        other, carried and spread: a bound on the plane's)."""
        dev = np.abs(np.asarray(c0, float) - p.background)
        top = float(dev.max())
        if top == 0.0:
            return True
        axes = [(np.asarray(nodes), dev, p.u, scene.domain.x)] if scene.ndim == 1 else [
            (nodes[0], dev.max(axis=0), p.u, scene.domain.x),
            (nodes[1], dev.max(axis=1), p.v, scene.domain.y)]
        for (n, prof, vel, (lo, hi)), shut in zip(axes, self.closed(scene)):
            if shut:
                continue                # mirrored: valid at all times
            ends = np.array([float(lo) + p.margin, float(hi) - p.margin])
            for tau in np.linspace(0.0, t, 101):
                c = advected_profile(n, prof, 0.0, vel * tau, math.sqrt(2.0 * p.Du * tau), ends)
                if np.max(np.abs(c)) > TAIL * top:
                    return False
        return True

    def concentration(self, p, scene, t, x, y=None):
        sigma = math.sqrt(2.0 * p.Du * t)
        if sigma == 0.0:                    # carried only: the scene's profile itself
            from ..scenario import initial_tracer

            xs = np.asarray(x, float) - p.u * t
            inside = (xs >= float(scene.domain.x[0])) & (xs <= float(scene.domain.x[1]))
            ys = None
            if y is not None:
                ys = np.broadcast_to(np.asarray(y, float), xs.shape) - p.v * t
                inside &= (ys >= float(scene.domain.y[0])) & (ys <= float(scene.domain.y[1]))
            return np.where(inside, initial_tracer(scene, p.tracer, xs, ys), p.background)
        nodes, c0 = self._nodes(p, scene)
        shut = self.closed(scene)
        if y is None:
            if shut[0]:
                nodes, c0 = mirrored(nodes, c0, self._images(nodes, sigma))
            return advected_profile(nodes, c0, p.background, p.u * t, sigma, x)
        images = tuple(self._images(n, sigma) if closed else 0 for n, closed in zip(nodes, shut))
        return advected_profile(nodes, c0, p.background, (p.u * t, p.v * t), sigma, x, y,
                                images=images)

    @staticmethod
    def _images(nodes, sigma) -> int:
        """Mirror images needed beyond each wall: the smoothed hats' reach."""
        return int(math.ceil((SPREAD * sigma) / float(nodes[-1] - nodes[0]))) + 1

    def profiles(self, p, x, t, tracer=None):
        x = np.asarray(x, float)
        scene = p.scene
        c = None
        if tracer is not None and scene is not None:
            y = None if scene.ndim == 1 else np.full_like(x, 0.5 * sum(map(float, scene.domain.y)))
            c = self.concentration(p, scene, t, x, y)
        return np.full_like(x, p.depth), np.full_like(x, p.u), c

    def metrics(self, rec, run, i, t, p):
        from ..compare.norms import norms, put

        scene = run.scene()
        nodes, c0 = self._nodes(p, scene)
        sigma = math.sqrt(2.0 * p.Du * t)
        rec["sigma"] = sigma
        rec["valid"] = self._valid(p, scene, nodes, c0, t)
        plane = scene.ndim == 2
        xp = run.particles["x"][:, i]
        ok = np.isfinite(xp)
        yp = run.particles["y"][ok, i] if plane else None
        if rec["valid"]:
            put(rec, "c_particles", norms(run.particles[p.tracer][ok, i],
                                          self.concentration(p, scene, t, xp[ok], yp)))
            if plane:
                X, Y = np.meshgrid(run.grid["x"], run.grid["y"])
                ce = self.concentration(p, scene, t, X, Y)
                solid = ~np.isfinite(np.asarray(run.grid["h"][i], float))
                put(rec, "c", norms(run.grid[p.tracer][i], ce, mask=~solid))
            else:
                ce = self.concentration(p, scene, t, run.grid["x"])
                put(rec, "c", norms(run.grid[p.tracer][i], ce))
            rec["c_peak_exact"] = float(np.max(ce))
        else:
            for k in ("c_particles", "c"):
                put(rec, k, {"l1": math.nan, "l2": math.nan, "linf": math.nan})
            rec["c_peak_exact"] = math.nan
        rec["c_peak_grid"] = float(np.nanmax(run.grid[p.tracer][i]))
        hp = run.particles["h"][ok, i]
        rec["h_uniformity"] = float(np.max(np.abs(hp - p.depth)) / p.depth)
        speed = math.hypot(p.u, p.v or 0.0)
        up = run.particles["u"][ok, i]
        dev = (up - p.u) ** 2
        if plane:
            dev = dev + (run.particles["v"][ok, i] - p.v) ** 2
        rec["u_uniformity"] = float(np.sqrt(dev.max()) / speed) if speed > 0 else \
            float(np.sqrt(dev.max()))
        rec["peclet"] = float(speed * rec["dx"] / p.Du) if p.Du > 0 else math.inf
        diag = run.summary.get("diagnostics") or {}
        res = diag.get("solute_balance_residual")
        if res and len(res) > i:
            m0 = (diag["solute_mass"][0] or [math.nan])[0]
            rec["balance_residual"] = float(res[i][0] / m0) if m0 else float(res[i][0])

"""Particle fields interpolated to a regular grid (the numba sums live in ``sph.line.scatter``).

Methods, chosen per variable:

- ``"shepard"``: f(x_g) = sum_j V_j f_j W_j / sum_j V_j W_j (velocity, bed, tracers);
- ``"summation"``: the SPH depth itself, d(x_g) = sum_j m_j W_j / rho_w, which conserves
  the water volume on the grid and tapers smoothly at a front instead of ending in a step;
- ``"blend"`` (depth by default): Shepard where the kernel support is full and the summation
  where it is truncated (a front), d = sum m W / rho_w / (w S + 1 - w) with S = sum V W and
  w = smoothstep((S - 0.5) / 0.4). In full support it returns the particle depths exactly
  (no lattice ripple of the plain summation, +-0.3 % at h = 1.3 dx); at a front it is the
  summation. On 5a it cut the depth error from 1.59 % to 1.38 % at dx = 0.5 m (plain
  Shepard: 5.3 %), on 5b from 0.53 % to 0.40 %.

- ``"sharp"``: the value of the particle whose Lagrangian cell holds the grid point (in
  1D the nearest particle): no smearing over the kernel support, fronts stay as sharp as the
  particles carry them (a top hat keeps its edges to within half a particle spacing).

Grid points that no particle's kernel reaches are dry: every field is NaN there.
"""
import numpy as np

from ..sph.line.scatter import scatter_sums
from ..sph.plane.scatter import scatter_sums as scatter_sums_2d

DEFAULT_METHODS = {"h": "blend"}


def grid_axis(x_min, x_max, dxg):
    """Grid points x_min, x_min + dxg, ..., x_max (inclusive where it divides)."""
    n = int(np.floor((x_max - x_min) / dxg + 1e-9)) + 1
    return x_min + np.arange(n) * dxg


def _depth(sum_vw, sum_mw, rho_w, meth):
    """Depth on the grid by ``meth`` from the scatter sums (see the module docstring)."""
    if meth == "summation":
        return sum_mw / rho_w
    if meth == "blend":
        c = np.clip((sum_vw - 0.5) / 0.4, 0.0, 1.0)
        om = c * c * (3.0 - 2.0 * c)
        return sum_mw / rho_w / (om * sum_vw + (1.0 - om))
    return sum_mw / sum_vw / rho_w


def interpolate_1d(xg, x, m, rho, h, rho_w, fields, methods=None):
    """Interpolate particle ``fields`` (dict name -> array over the particles) to ``xg``.

    ``x, m, rho, h`` cover every particle that should contribute (ghosts included).
    The depth ``h`` is always returned. Returns dict name -> grid array.
    """
    methods = {**DEFAULT_METHODS, **(methods or {})}
    names = list(fields)
    stack = np.ascontiguousarray(np.array([np.asarray(fields[k], float) for k in names]).reshape(len(names), -1))
    ng = xg.size
    sum_vw = np.zeros(ng)
    sum_mw = np.zeros(ng)
    sum_vwf = np.zeros((len(names), ng))
    dxg = float(xg[1] - xg[0]) if ng > 1 else 1.0
    scatter_sums(x.size, np.ascontiguousarray(x), np.ascontiguousarray(m),
                 np.ascontiguousarray(rho), np.ascontiguousarray(h), stack,
                 float(xg[0]), dxg, ng, sum_vw, sum_mw, sum_vwf)
    dry = sum_vw <= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"h": np.where(dry, np.nan, _depth(sum_vw, sum_mw, rho_w, methods.get("h")))}
        order = None
        for k, name in enumerate(names):
            if name == "h":
                continue
            if methods.get(name) == "sharp":
                if order is None:
                    order = np.argsort(x, kind="stable")
                    xs = x[order]
                    j = np.clip(np.searchsorted(xs, xg), 1, xs.size - 1)
                    nearest = np.where(np.abs(xg - xs[j - 1]) <= np.abs(xs[j] - xg), j - 1, j)
                val = np.asarray(fields[name], float)[order][nearest]
            else:
                val = sum_vwf[k] / sum_vw
            out[name] = np.where(dry, np.nan, val)
    return out


def interpolate_2d(xg, yg, x, m, rho, h, rho_w, fields, methods=None):
    """The same on the plane grid (``yg``, ``xg``): ``x`` is (n, 2); returns (ny, nx) arrays.
    Methods as in 1D except ``"sharp"`` (1D only)."""
    methods = {**DEFAULT_METHODS, **(methods or {})}
    if "sharp" in methods.values():
        raise ValueError("interpolation \"sharp\" is for 1D grids only")
    names = list(fields)
    stack = np.ascontiguousarray(np.array([np.asarray(fields[k], float) for k in names]).reshape(len(names), -1))
    nx, ny = xg.size, yg.size
    sum_vw = np.zeros((ny, nx))
    sum_mw = np.zeros((ny, nx))
    sum_vwf = np.zeros((len(names), ny, nx))
    dxg = float(xg[1] - xg[0]) if nx > 1 else 1.0
    scatter_sums_2d(x.shape[0], np.ascontiguousarray(x), np.ascontiguousarray(m),
                    np.ascontiguousarray(rho), np.ascontiguousarray(h), stack, float(xg[0]),
                    float(yg[0]), dxg, nx, ny, sum_vw, sum_mw, sum_vwf)
    dry = sum_vw <= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"h": np.where(dry, np.nan, _depth(sum_vw, sum_mw, rho_w, methods.get("h")))}
        for k, name in enumerate(names):
            if name != "h":
                out[name] = np.where(dry, np.nan, sum_vwf[k] / sum_vw)
    return out


def grid_record(sim, xg, methods=None, yg=None):
    """The fields of a running simulation on the grid ``xg`` (and ``yg`` in 2D): depth
    ``h``, ``u`` (and ``v``), ``b``, ``eta = h + b`` and every tracer (from
    ``sim.grid_sources()``)."""
    x, m, rho, h, fields = sim.grid_sources()
    if yg is None:
        grid = interpolate_1d(xg, x, m, rho, h, sim.model.rho_w, fields, methods)
    else:
        grid = interpolate_2d(xg, yg, x, m, rho, h, sim.model.rho_w, fields, methods)
        solid = sim.solid(xg, yg) if hasattr(sim, "solid") else None
        if solid is not None and solid.any():           # no water inside walls
            for v in grid.values():
                v[solid] = np.nan
    grid["eta"] = grid["h"] + grid["b"]
    return grid

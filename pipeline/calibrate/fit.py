"""Calibrate the tracer diffusivity Du against station time series (docs/calibration.md).

Observations are a long table ``t, x, C`` (s, m, -). A forward model is any callable
``forward(Du, times, stations) -> array (len(times), len(stations))``; two are provided:
``forward_solver`` (the SPH solver; bind the scene with ``functools.partial``) and
``forward_exact`` (the Ogata-Banks + slug solution ``pipeline.exact.unit_step``).

``calibrate`` scans Du on a log grid, refines with a bounded 1D minimisation of the RMS
misfit over log Du, and puts a band on the result from the curvature of the sum of
squared residuals at the optimum (see ``CalibrationResult``).
"""
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

COLUMNS = ("t", "x", "C")


# ---- observations ------------------------------------------------------------------
def load_observations(csv):
    """Read a ``t,x,C`` CSV (``#`` lines are comments) into a DataFrame sorted by x, t."""
    try:
        df = pd.read_csv(csv, comment="#", skipinitialspace=True)
    except (pd.errors.EmptyDataError, pd.errors.ParserError) as exc:
        raise ValueError(f"{csv}: cannot read observations as t,x,C CSV: {exc}") from exc
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{csv}: missing column(s) {', '.join(missing)}; "
                         f"need columns t,x,C, found {','.join(df.columns) or 'none'}")
    df = df[list(COLUMNS)]
    for c in COLUMNS:
        bad = pd.to_numeric(df[c], errors="coerce").isna() & df[c].notna()
        if bad.any():
            raise ValueError(f"{csv}: column {c} has non-numeric value {df[c][bad].iloc[0]!r}")
        df[c] = pd.to_numeric(df[c])
    if df.empty:
        raise ValueError(f"{csv}: no observation rows")
    if (df["t"] < 0).any():
        raise ValueError(f"{csv}: column t has negative times")
    return df.sort_values(["x", "t"]).reset_index(drop=True)


def observation_matrix(obs):
    """``(times, stations, C)`` with ``C[i, j]`` the observation at ``times[i]``,
    ``stations[j]`` (NaN where the table has none; duplicates averaged)."""
    table = obs.pivot_table(index="t", columns="x", values="C", aggfunc="mean")
    return (table.index.to_numpy(float), table.columns.to_numpy(float),
            table.to_numpy(float))


# ---- forward models ----------------------------------------------------------------
def forward_solver(scene_path, case, Du, times, stations, extra_overrides=()):
    """C at ``stations`` (m) and ``times`` (s) from one solver run with ``tracer.C.Du=Du``.

    The run's output times are the unique observation times > 0 (t = 0 is the initial
    state, which the solver records anyway). C is sampled by linear interpolation of the
    particle values sorted by x (particles carry C; the grid is itself an interpolation).
    ``extra_overrides``: more ``KEY=VALUE`` strings, e.g. ``("numerics.dx=100.0",)``.
    """
    from ..scenario import load_scene
    from ..runner import run_scene

    times = np.asarray(times, float)
    stations = np.asarray(stations, float)
    out_times = sorted({float(t) for t in times if t > 0})
    overrides = [f"tracer.C.Du={float(Du)!r}"]
    if out_times:
        overrides.append("output.times=[" + ", ".join(repr(t) for t in out_times) + "]")
    overrides += list(extra_overrides)
    result = run_scene(load_scene(scene_path, case, overrides), progress=False)
    rec_t = np.asarray(result.times, float)
    px, pc = result.particle_array("x"), result.particle_array("C")
    pred = np.full((times.size, stations.size), np.nan)
    for i, t in enumerate(times):
        k = np.flatnonzero(np.isclose(rec_t, t, rtol=0.0, atol=1e-6 * max(1.0, abs(t))))
        if k.size == 0:
            raise RuntimeError(f"solver run has no record at t = {t} s (has {result.times})")
        x, c = px[:, k[0]], pc[:, k[0]]
        ok = np.isfinite(x) & np.isfinite(c)
        order = np.argsort(x[ok])
        pred[i] = np.interp(stations, x[ok][order], c[ok][order])
    return pred


def forward_exact(Du, times, stations, u=0.5, c_boundary=1.0, slug=(0.0, 1000.0),
                  c_slug=1.0):
    """The same as ``forward_solver`` from ``pipeline.exact.unit_step`` (paper case 2)."""
    from ..exact import unit_step

    times = np.asarray(times, float)
    stations = np.asarray(stations, float)
    pred = np.empty((times.size, stations.size))
    for i, t in enumerate(times):
        pred[i] = unit_step(stations, float(t), u, float(Du), c_boundary=c_boundary,
                            slug=slug, c_slug=c_slug)
    return pred


def misfit(pred, obs):
    """Root-mean-square of ``pred - obs`` over the entries where both are finite."""
    pred, obs = np.asarray(pred, float), np.asarray(obs, float)
    ok = np.isfinite(pred) & np.isfinite(obs)
    if not ok.any():
        return math.nan
    return float(np.sqrt(np.mean((pred[ok] - obs[ok]) ** 2)))


# ---- calibration -------------------------------------------------------------------
@dataclass
class CalibrationResult:
    """The fitted Du and how well it is constrained.

    ``Du`` (m^2/s) minimises the RMS misfit ``s`` (``misfit_min``) over the ``n_obs``
    observations. ``curve``: every (Du, misfit) evaluated, sorted by Du (coarse scan,
    optimiser and curvature points). ``sigma_logDu``: standard error of ln Du from the
    curvature, treating the residuals as independent Gaussian with variance ``s^2``:
    with ``SSR(theta)`` the sum of squared residuals, ``theta = ln Du`` and ``d2`` its
    second derivative (central differences, step ``h_logDu``),
    ``sigma = sqrt(2 s^2 / d2)`` (equivalently ``sqrt(2 s^2 / (N d2'))`` with ``d2'`` that
    of the mean squared residual). ``band`` = ``Du * exp(-/+ sigma)`` (about 68 %).
    """

    Du: float
    misfit_min: float
    n_obs: int
    sigma_logDu: float
    band: tuple
    curve: np.ndarray                 # (n, 2): Du, misfit
    coarse: np.ndarray                # (coarse, 2): Du, misfit of the scan
    n_evaluations: int = 0
    wall_s: float = 0.0
    d2: float = math.nan
    h_logDu: float = 0.05
    details: dict = field(default_factory=dict)

    def __str__(self):
        lo, hi = self.band
        return (f"Du = {self.Du:.4g} m^2/s (band {lo:.4g} .. {hi:.4g}, sigma_lnDu = "
                f"{self.sigma_logDu:.3g}), RMS misfit {self.misfit_min:.3g} over "
                f"{self.n_obs} obs, {self.n_evaluations} forward runs, {self.wall_s:.1f} s")


def calibrate(obs, forward, bounds=(0.1, 50.0), coarse=8, xatol=1e-4, h_logDu=0.05,
              client=None):
    """Fit Du in ``bounds`` (m^2/s) to ``obs`` (a ``load_observations`` DataFrame).

    ``forward(Du, times, stations)`` gives the predictions on the observation grid.
    1. Coarse scan: ``coarse`` log-spaced Du values in ``bounds``; with a dask
       ``client`` (``distributed.Client``: a LocalCluster, a scheduler, a batch cluster)
       the scan's forward runs fan out as one task each (``forward`` must pickle:
       a module-level function or a ``functools.partial`` of one).
    2. ``minimize_scalar(method="bounded")`` on ln Du between the neighbours of the best
       coarse point (clipped to ``bounds``), to ``xatol`` in ln Du.
    3. Band from the curvature of SSR at the optimum (``CalibrationResult``).
    """
    t_start = _time.perf_counter()
    times, stations, C = observation_matrix(obs)
    n_obs = int(np.isfinite(C).sum())
    lo, hi = math.log(bounds[0]), math.log(bounds[1])
    if not lo < hi:
        raise ValueError(f"bounds must be 0 < low < high, got {bounds}")
    cache = {}

    def f(theta):
        key = round(float(theta), 12)
        if key not in cache:
            cache[key] = misfit(forward(math.exp(key), times, stations), C)
        return cache[key]

    grid = np.linspace(lo, hi, max(int(coarse), 3))
    if client is not None:
        keys = [round(float(th), 12) for th in grid]
        futs = client.map(forward, [math.exp(k) for k in keys], times=times, stations=stations,
                          pure=False)
        for k, fut in zip(keys, futs):
            cache[k] = misfit(fut.result(), C)
    scan = np.array([f(th) for th in grid])
    k = int(np.nanargmin(scan))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    opt = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": xatol})
    theta = float(opt.x) if f(opt.x) <= scan[k] else float(grid[k])
    s = f(theta)

    # curvature of SSR = N * misfit^2 in ln Du, one-sided near the bounds
    h = h_logDu
    tm, tp = max(theta - h, lo), min(theta + h, hi)
    if tp - theta < h:
        t0, t1, t2 = theta - 2 * h, theta - h, theta
    elif theta - tm < h:
        t0, t1, t2 = theta, theta + h, theta + 2 * h
    else:
        t0, t1, t2 = theta - h, theta, theta + h
    ssr = [n_obs * f(t) ** 2 for t in (t0, t1, t2)]
    d2 = (ssr[0] - 2 * ssr[1] + ssr[2]) / h ** 2
    if d2 > 0:
        sigma = math.sqrt(2 * s ** 2 / d2)
    else:
        sigma = math.inf
    Du = math.exp(theta)
    band = (Du * math.exp(-sigma), Du * math.exp(sigma)) if math.isfinite(sigma) \
        else (bounds[0], bounds[1])

    curve = np.array(sorted((math.exp(t), m) for t, m in cache.items()))
    return CalibrationResult(
        Du=Du, misfit_min=s, n_obs=n_obs, sigma_logDu=sigma, band=band, curve=curve,
        coarse=np.column_stack([np.exp(grid), scan]), n_evaluations=len(cache),
        wall_s=_time.perf_counter() - t_start, d2=d2, h_logDu=h,
        details={"optimizer": opt, "bracket_Du": (math.exp(a), math.exp(b))})


#: y-axis label of :func:`plot_misfit` unless the result's ``details["misfit_label"]`` says
MISFIT_LABEL = "RMS misfit of C at the stations (-)"


def plot_misfit(result, path, title=None, ylabel=None):
    """PNG of the misfit curve: RMS misfit against Du (log axes), fit and band marked.
    ``ylabel``: what the misfit measures (default ``result.details["misfit_label"]``,
    else :data:`MISFIT_LABEL`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    cur = result.curve
    ax.plot(cur[:, 0], cur[:, 1], "-", color="0.6", lw=1, label="all evaluations")
    ax.plot(result.coarse[:, 0], result.coarse[:, 1], "o", color="C0", label="coarse scan")
    ax.axvline(result.Du, color="C3", lw=1.2, label=f"fit Du = {result.Du:.4g} m$^2$/s")
    lo, hi = result.band
    ax.axvspan(lo, hi, color="C3", alpha=0.15, label="band (±1 σ in ln Du)")
    ax.set_xscale("log")
    if np.all(cur[:, 1] > 0):
        ax.set_yscale("log")
    ax.set_xlabel("tracer diffusivity Du (m$^2$/s)")
    ax.set_ylabel(ylabel or (result.details or {}).get("misfit_label") or MISFIT_LABEL)
    ax.set_title(title or "Du calibration: misfit curve")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

"""The dispersion page: the speed at which the model carries small waves against sqrt(g d),
from the linear analysis of ``pipeline.compare.dispersion`` beside the solver's own
standing waves (``dispersion.html``, ``figures/dispersion.png``, ``tables/dispersion.csv``).
"""
from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from .figures import save
from .layout import fmt, img, page, write

#: smoothing lengths shown on a line (the paper's 1.3 among them)
H_FACTORS = (1.0, 1.2, 1.3, 1.5)
#: smoothing lengths shown in a plane (its default 1.2 and the scenes' 1.3)
PLANE_FACTORS = (1.2, 1.3)
#: (h_factor, lattice mode of 128, dim) of the solver's standing waves beside the curves
SOLVER_POINTS = ((1.3, 4, 1), (1.3, 8, 1), (1.3, 16, 1), (1.3, 24, 1), (1.0, 8, 1),
                 (1.0, 16, 1), (1.3, 2, 2), (1.3, 8, 2))


def dispersion_table() -> pd.DataFrame:
    """One row per curve point: ``curve``, ``h_factor``, ``dim``, ``direction``,
    ``k_dx``, ``c_over_sqrt_gd`` and ``source`` (analysis or solver)."""
    from ..compare.dispersion import dispersion_curve, standing_wave_speed

    rows = []

    def add(curve, hf, dim, direction, k, c, source):
        rows.extend(dict(curve=curve, h_factor=hf, dim=dim, direction=direction, k_dx=kk,
                         c_over_sqrt_gd=cc, source=source) for kk, cc in zip(k, c))

    for hf in H_FACTORS:
        k, c = dispersion_curve(hf, 1, 64)
        add(f"line, h = {hf:g} dx", hf, 1, "x", k, c, "analysis")
    k, c = dispersion_curve(1.3, 1, 64, fixed_h=True)
    add("line, h = 1.3 dx held fixed (not the model)", 1.3, 1, "x", k, c, "analysis, fixed h")
    for hf in PLANE_FACTORS:
        k, c = dispersion_curve(hf, 2, 64)
        add(f"plane, h = {hf:g} dx, along x", hf, 2, "x", k, c, "analysis")
        k, c = dispersion_curve(hf, 2, 32, direction=(1, 1), modes=range(1, 13))
        add(f"plane, h = {hf:g} dx, along the diagonal", hf, 2, "diagonal", k, c, "analysis")
    for hf, mode, dim in SOLVER_POINTS:
        k, c = standing_wave_speed(hf, mode, 64, dim)
        name = f"line, h = {hf:g} dx" if dim == 1 else f"plane, h = {hf:g} dx, along x"
        add(name, hf, dim, "x", [k], [c], "solver")
    return pd.DataFrame(rows)


def _figure(df, path):
    fig = Figure(figsize=(7.5, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    ana = df[df["source"] != "solver"]
    colours = {}
    for curve, g in ana.groupby("curve", sort=False):
        style = "--" if "fixed" in curve else (":" if g["dim"].iloc[0] == 2 else "-")
        (line,) = ax.plot(g["k_dx"], g["c_over_sqrt_gd"], style, lw=1.3, label=curve)
        colours[curve] = line.get_color()
    for curve, g in df[df["source"] == "solver"].groupby("curve", sort=False):
        ax.plot(g["k_dx"], g["c_over_sqrt_gd"], "o", ms=5, mfc="none",
                color=colours.get(curve, "k"))
    ax.plot([], [], "o", mfc="none", color="k", label="the solver's standing waves")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xlim(0.0, 3.2)
    ax.set_ylim(0.6, 1.08)
    ax.set_xlabel("wavenumber k dx")
    ax.set_ylabel("wave speed c / sqrt(g d)")
    ax.set_title("Small waves on the particle lattice (flat bed, no viscosity)")
    ax.legend(fontsize=7.5, loc="lower left")
    fig.tight_layout()
    return save(fig, path)


def _facts(df):
    """(fastest wave per line curve, long-wave speeds in the plane, worst solver gap)."""
    model = df[(df["source"] == "analysis")]
    fastest = {c: g.loc[g["c_over_sqrt_gd"].idxmax()] for c, g in model.groupby("curve",
                                                                                 sort=False)}
    gaps = []
    for r in df[df["source"] == "solver"].itertuples():
        a = model[(model["curve"] == r.curve)]
        if not a.empty:
            near = a.iloc[(a["k_dx"] - r.k_dx).abs().argmin()]
            if abs(near["k_dx"] - r.k_dx) < 1e-9:
                gaps.append(abs(near["c_over_sqrt_gd"] - r.c_over_sqrt_gd))
    return fastest, (max(gaps) if gaps else float("nan"))


def dispersion_page(out_dir, log):
    """Write the page; returns ``(page path, SUMMARY.md lines)``."""
    log("dispersion: the linear analysis and the solver's standing waves")
    df = dispersion_table()
    tables = out_dir / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    df.to_csv(tables / "dispersion.csv", index=False)
    fig = _figure(df, out_dir / "figures" / "dispersion.png")
    fastest, gap = _facts(df)
    from ..compare.dispersion import cfl_limit

    limits = "; ".join(f"h = {hf:g} dx: {fmt(cfl_limit(hf), '.3f')}" for hf in H_FACTORS)
    limit_2d = fmt(min(cfl_limit(1.3, 2, 32), cfl_limit(1.3, 2, 32, (1, 1))), ".3f")

    def lead(curve):
        r = fastest[curve]
        return f"{fmt(r['c_over_sqrt_gd'], '.4f')} at k dx = {fmt(r['k_dx'], '.2f')}"

    def first(curve):
        a = df[(df["curve"] == curve) & (df["source"] == "analysis")].iloc[0]
        return f"{fmt(a['c_over_sqrt_gd'], '.4f')} at k dx = {fmt(a['k_dx'], '.2f')}"

    plane = "; ".join(f"h = {hf:g} dx: {first(f'plane, h = {hf:g} dx, along x')} along a "
                      f"lattice axis, {first(f'plane, h = {hf:g} dx, along the diagonal')} "
                      "along its diagonal" for hf in PLANE_FACTORS)
    line = [f"h = {hf:g} dx: {lead(f'line, h = {hf:g} dx')}" for hf in H_FACTORS]
    text = (
        "The model's particles move in the potential of their summation depth (variational "
        "form, MODEL.md section 3), so the speed of a small wave on the particle lattice "
        "follows from that potential's second variation (pipeline/compare/dispersion.py). "
        "With h held fixed every wave would run slower than sqrt(g d) (the kernel's "
        "smoothing). The variable h (h ~ 1 / rho) stiffens waves of k h ~ 0.3-1.5 above "
        "sqrt(g d); the fastest wave on a line: " + "; ".join(line) + ". "
        "At the paper's h = 1.3 dx a rarefaction head or a bore sheds such waves, which "
        "outrun it and stand ahead of it as a precursor (SUMMARY.md's error budget of 5b "
        "shows what it costs). At h = 1.0 dx on a line no wave is faster than sqrt(g d). "
        f"In a plane the square lattice is anisotropic, and even long waves are not at "
        f"sqrt(g d) (c / sqrt(g d) of the longest waves shown): {plane} (flat bed; where a scene has a bed the pair form of the bed term "
        "replaces the pressure, and this analysis does not cover it). The solver's own "
        "standing waves (a closed basin, amplitude 1e-4 m/s, CFL 0.05, viscosity off) "
        f"agree with the analysis to {fmt(gap, '.1e')} of sqrt(g d). "
        "The step's linear stability limit: leap-frog keeps a wave of frequency omega "
        "bounded for omega dt <= 2, and dt = CFL h / sqrt(g d) in still water, so the "
        "largest stable CFL is 2 / (h_factor max_k k dx c(k) / sqrt(g d)): on a line "
        f"{limits}; in a plane at h = 1.3 dx {limit_2d} (numerics.cfl is validated <= 1; "
        "the paper's 0.25 is a quarter of the limit; flow, varying h and the viscosity "
        "move it, bench/bench_cfl.py measures it on 5a, 5b and the bump).")
    body = [f"<p>{text}</p>", img("figures/dispersion.png", "wave speed against k dx"),
            '<p><a href="tables/dispersion.csv">tables/dispersion.csv</a></p>']
    path = write(out_dir / "dispersion.html", page("Wave speed on the particle lattice",
                                                    "\n".join(body), "index.html"), log)
    log(f"writing {fig}")
    lines = ["## Wave speed on the particle lattice", "", text + " ([dispersion.html]"
             "(dispersion.html), [CSV](tables/dispersion.csv))", ""]
    return path, lines

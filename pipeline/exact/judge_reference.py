"""A published or converged solution given as data (``exact = "reference"``): a CSV table of
the reference state, for solutions this package has no formula for (MacDonald's steady
flows with friction, Carrier-Greenspan run-up, Dressler's dam break with friction, a
finer run of another code).

    [case.compare]
    exact = "reference"
    file = "macdonald_sub.csv"   # columns x [, y] [, t], h [, u] [, v] [, <tracer> ...]

The file is looked for as given, next to the scenario file, under ``scenarios/`` of the
working directory and of the package. Without a ``t`` column the table is one steady state,
judged at every output; with one, an output is judged by the rows of its own time (to 1e-9
s; none: ``reference_rows`` 0 and no norms). The run's grid is interpolated to the table's
points (linearly on a line, bilinearly in the plane; dry points count as 0).

Record fields: reference_rows; l1_h = sum |h - h_ref| / sum |h_ref|, l2_h, linf_h = max |h -
h_ref| (m) (``compare.norms``), and the same for u, v and each tracer column found in the
table (``l1_c_<name>`` ...; ``l1_c`` the first).
"""
from __future__ import annotations

import pathlib
from typing import Optional

import numpy as np
from pydantic import Field, PrivateAttr

from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["Reference", "read_reference"]

#: the reference table's time tolerance (s): an output judged by the rows of its time
T_TOL = 1e-9


class ReferenceParams(Parameters):
    file: str = Field(min_length=1)
    #: where the file was found (set when resolved)
    path: Optional[str] = None
    _table: dict = PrivateAttr(default_factory=dict)


def _candidates(file: str, scene) -> list[pathlib.Path]:
    f = pathlib.Path(file)
    if f.is_absolute():
        return [f]
    out = [pathlib.Path.cwd() / f]
    src = getattr(scene, "source", None) if scene is not None else None
    if src:
        out.append(pathlib.Path(src).parent / f)
    here = pathlib.Path(__file__).resolve().parents[2]
    out += [pathlib.Path.cwd() / "scenarios" / f, here / "scenarios" / f]
    return out


def read_reference(path) -> dict:
    """The table's columns as float arrays (``ParameterError`` on ``file`` where it has no
    ``x`` or ``h`` column or a value is not a finite number)."""
    import pandas as pd

    df = pd.read_csv(path, comment="#")
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in ("x", "h") if c not in df.columns]
    if missing:
        raise ParameterError("file", f"{path}: no column {', '.join(missing)} (columns: "
                             f"{', '.join(df.columns)})", "reference")
    out = {}
    for c in df.columns:
        a = pd.to_numeric(df[c], errors="coerce").to_numpy(float)
        if not np.isfinite(a).all():
            bad = int(np.nonzero(~np.isfinite(a))[0][0])
            raise ParameterError("file", f"{path}: column {c!r}, row {bad + 1}: not a finite "
                                 "number", "reference")
        out[c] = a
    return out


def _interp_grid(run, name, i, x, y):
    """The run's grid field ``name`` at output ``i`` at the points (dry = 0)."""
    f = np.nan_to_num(np.asarray(run.grid[name][i], float), nan=0.0)
    xg = run.grid["x"]
    if run.ndim == 1:
        return np.interp(x, xg, f)
    from scipy.interpolate import RegularGridInterpolator

    g = RegularGridInterpolator((run.grid["y"], xg), f, bounds_error=False, fill_value=None)
    return g(np.column_stack([y, x]))


@register
class Reference(ExactSolution):
    """A reference solution given as a CSV table of the state (module docstring)."""

    name = "reference"
    title = "reference table"
    dims = (1, 2)
    Params = ReferenceParams
    report = ReportSpec(
        tables=(Table("Against the reference table", ("t", "dx", "reference_rows", "l1_h",
                                                       "linf_h", "l1_u", "linf_u", "l1_c")),),
        summary=lambda r, f: (f"against the reference table ({r.get('reference_rows')} "
                              f"points): L1 h = {f(r.get('l1_h'))}, L1 u = {f(r.get('l1_u'))}"))

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        if p.path is None:
            found = next((c for c in _candidates(p.file, scene) if c.is_file()), None)
            if found is None:
                raise ParameterError("file", f"{p.file!r} not found (looked in the working "
                                     "directory, next to the scenario file and under "
                                     "scenarios/)", self.name)
            p = p.model_copy(update={"path": str(found)})
            p._scene = scene
        p._table = read_reference(p.path)
        return p

    def _rows(self, p, t):
        tab = p._table
        if "t" not in tab:
            return np.ones(tab["x"].size, bool)
        return np.abs(tab["t"] - t) <= T_TOL * max(1.0, abs(t))

    def profiles(self, p, x, t, tracer=None):
        tab = p._table
        if "y" in tab:
            raise NotImplementedError("a plane table has no profile along a line")
        k = self._rows(p, t)
        if not k.any():
            raise NotImplementedError(f"no rows at t = {t:g} s")
        order = np.argsort(tab["x"][k])
        xr = tab["x"][k][order]
        x = np.asarray(x, float)

        def at(col):
            return np.interp(x, xr, tab[col][k][order], left=np.nan, right=np.nan) \
                if col in tab else None
        return at("h"), at("u"), None if tracer is None else at(tracer)

    def metrics(self, rec, run, i, t, p):
        tab = p._table
        k = self._rows(p, t)
        rec["reference_rows"] = int(k.sum())
        if not k.any():
            return
        x = tab["x"][k]
        y = tab["y"][k] if "y" in tab else None
        names = [c for c in ("h", "u", "v") if c in tab and c in run.grid]
        tracers = [c for c in run.tracer_names if c in tab and c in run.grid]
        from ..compare.norms import norms, put

        for c in names + tracers:
            n = norms(_interp_grid(run, c, i, x, y), tab[c][k])
            put(rec, c if c in ("h", "u", "v") else f"c_{c}", n)
            if tracers and c == tracers[0]:
                put(rec, "c", n)

"""Judge finished runs by their scene's exact solution.

:func:`run_metrics` reads one run and returns, per output time ``t > 0``, one flat record
(a dict of scalars); :func:`metrics_table` stacks the records of many runs into a
:class:`pandas.DataFrame` (one row per run and time). ``python -m pipeline compare
RUN_DIR`` prints the same records.

Which exact solution applies, and its parameters, come from the scene's
``[case.compare]`` table (``exact`` a name of :mod:`pipeline.exact.registry`, plus that
solution's parameters). That table is not part of the run parameters, so
:func:`run_metrics` takes it from the ``scene`` argument, else from the run's own
``run.json`` (``"compare"``), else from the scenario file ``scenarios/<scenario>.toml``
(looked up in the working directory and next to the package), else infers it from the
initial state (one water column against a dry bed, two still depths, ...). Parameters
left out of the table are read from the run's scene (its ``run.json`` parameters).

Record fields (``<n>`` = tracer name; the unsuffixed ``Du``, ``mass_drift``, ``c_min``,
``c_max``, ``c_exact_kept``, ``l1_c`` ... refer to the first tracer), always: scenario,
case, key, status, exact, t, dx, grid_dx, L, n_particles, steps, wall_s, terms,
``Du_<n>``, ``mass_drift_<n>`` = (M(t) - M(0)) / M(0), ``c_min_<n>``, ``c_max_<n>`` over
the particles, ``c_exact_kept_<n>`` (every particle's C equals its own initial value
exactly), h_min (particles), volume_drift (water volume), run_dir. Each exact solution
adds its own (see the ``judge_*`` modules of :mod:`pipeline.exact`).
"""
from __future__ import annotations

import pathlib
from typing import Iterable, Mapping

import pandas as pd

from ..exact import registry
from .record import common_record
from .runs import Run, load_run

__all__ = ["run_metrics", "metrics_table", "judge_settings", "judge", "format_judgement"]


def _scenario_candidates(scenario: str) -> list[pathlib.Path]:
    here = pathlib.Path(__file__).resolve().parents[2]
    return [pathlib.Path.cwd() / "scenarios" / f"{scenario}.toml",
            here / "scenarios" / f"{scenario}.toml"]


def _compare_from_file(scenario: str, case: str):
    """The scene's Compare table from its scenario file, or None if not found."""
    if not scenario or not case:
        return None
    from ..scenario import load_scene

    for p in _scenario_candidates(scenario):
        if p.exists():
            try:
                return load_scene(p, case).compare
            except Exception:  # noqa: BLE001 - the file changed under us: infer instead
                continue
    return None


def _compare_from_run(run: Run):
    table = run.compare
    if not isinstance(table, dict):
        return None
    from ..scenario.compare import Compare

    try:
        return Compare.model_validate(table)
    except ValueError:
        return None


def judge_settings(run: Run, scene=None, exact=..., reach_margin=None):
    """``(exact name or None, given parameters)`` for ``run``: ``scene.compare``, else the
    run's run.json, else its scenario file; where none of them names a solution, the one
    ``registry.infer`` finds for the run's scene; ``exact``/``reach_margin`` given here
    win."""
    compare = None
    if scene is not None:
        compare = scene.compare
    else:
        compare = _compare_from_run(run) or _compare_from_file(
            run.summary.get("scenario", ""), run.summary.get("case", ""))
    given = {} if compare is None else compare.given()
    if exact is ...:
        exact = compare.exact if compare is not None else None
        if exact is None:               # no solution named: the one the scene evidently is
            exact = registry.infer(run.scene())
    elif compare is None or exact != compare.exact:
        given = {}
    if reach_margin is not None:
        given["reach_margin"] = float(reach_margin)
    if exact is not None:
        fields = registry.get(exact).Params.model_fields
        given = {k: v for k, v in given.items() if k in fields}
    return exact, given


def run_metrics(run_dir, scene=None, *, exact=..., reach_margin=None) -> dict:
    """Metrics of one finished run, ``{t: record}`` for every output time ``t > 0``.

    ``scene`` (optional) supplies ``compare`` (the exact solution and its given
    parameters); ``exact``/``reach_margin`` given here win over it. The parameters not
    given come from the run's own ``run.json`` parameters.
    """
    run = load_run(run_dir)
    exact, given = judge_settings(run, scene, exact, reach_margin)
    sol = params = None
    if exact is not None:
        sol = registry.get(exact)
        if run.ndim not in sol.dims:
            raise ValueError(f"{run.path}: exact solution {exact!r} judges "
                             f"{' or '.join(f'{d}D' for d in sol.dims)} runs, this run is "
                             f"{run.ndim}D")
        params = sol.resolve(run.scene(), given)
    out: dict[float, dict] = {}
    for i, t in enumerate(run.times):
        if t <= 0.0:
            continue
        rec = common_record(run, i, float(t), exact)
        if sol is not None:
            sol.metrics(rec, run, i, float(t), params)
        rec["run_dir"] = str(run.path)
        out[float(t)] = rec
    return out


def metrics_table(run_dirs: Iterable, scenes: Mapping | None = None) -> pd.DataFrame:
    """One row per (run, output time t > 0) of :func:`run_metrics`.

    ``run_dirs``: run directories (a run that cannot be read is skipped with a
    warning row ``status = 'unreadable'``). ``scenes``: optional mapping run dir ->
    Scene (for the compare settings)."""
    rows = []
    for d in run_dirs:
        sc = None
        if scenes is not None:
            sc = scenes.get(d, scenes.get(str(d)))
        try:
            rows.extend(run_metrics(d, sc).values())
        except (FileNotFoundError, ValueError, OSError) as exc:
            rows.append({"run_dir": str(d), "status": "unreadable", "error": str(exc)})
    return pd.DataFrame(rows)


_IDENTITY = ("scenario", "case", "key", "status", "exact", "t", "run_dir", "terms")


def judge(run_dir, scene=None) -> dict:
    """What ``python -m pipeline compare RUN_DIR`` prints: the run, its exact solution,
    the solution's resolved parameters and the records of :func:`run_metrics`."""
    run = load_run(run_dir)
    exact, given = judge_settings(run, scene)
    params = None
    if exact is not None:
        params = registry.get(exact).resolve(run.scene(), given).model_dump(mode="json")
    s = run.summary
    return {"run_dir": str(run.path), "scenario": s.get("scenario", ""),
            "case": s.get("case", ""), "key": s.get("key", run.path.name),
            "status": s.get("status"), "exact": exact, "parameters": params,
            "records": list(run_metrics(run_dir, scene).values())}


def _fmt(v, spec=".4g") -> str:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return str(v)
    try:
        return format(float(v), spec)
    except (TypeError, ValueError):
        return str(v)


def format_judgement(j: dict) -> str:
    """The text form of :func:`judge`: a headline per output time (the exact solution's
    summary line) and every metric as ``name = value``."""
    sol = registry.get(j["exact"]) if j["exact"] else None
    head = f"{j['scenario']}/{j['case']} ({j['key']}, {j['status']}): exact " + (
        f"{j['exact']} ({sol.describe()})" if sol else "none")
    lines = [head]
    if j["parameters"]:
        # parameters in full (positions such as x0 = 512005 m need more than four digits)
        lines.append("  parameters: " + ", ".join(f"{k} = {_fmt(v, '.10g') if not isinstance(v, dict) else v}"
                                                 for k, v in j["parameters"].items()))
    for r in j["records"]:
        lines.append(f"t = {_fmt(r['t'], 'g')} s:")
        if sol is not None and sol.report.summary is not None:
            lines.append("  " + sol.report.summary(r, _fmt))
        keys = [k for k in r if k not in _IDENTITY]
        width = max((len(k) for k in keys), default=0)
        lines += [f"  {k:<{width}}  {_fmt(r[k])}" for k in keys]
    return "\n".join(lines)

"""Combine the finished runs of a run table into one xarray Dataset.

The swept keys (``numerics.dx``, ``tracer.C.Du``, ...) become new dimensions, plus
``case`` when the table holds several cases. A product sweep gives one dimension per key;
runs that do not fill a product (a ``zip`` sweep, or failed runs missing) are stacked
along a ``run`` dimension with the swept values as coordinates on it.

Runs with different ``numerics.dx`` share the same output grid only if ``output.grid_dx``
is fixed; where grids differ the datasets are aligned with ``join="outer"`` (missing
values where a run has no grid point).
"""
from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Iterable, Optional, Union

from ..output.reader import read_particles
from .dask_sweep import TABLE_COLUMNS

__all__ = ["combine_runs", "swept_keys"]

_FINISHED = ("completed", "skipped")
_KNOWN = set(TABLE_COLUMNS) | {"numba_threads", "pid", "task_s"}


def swept_keys(table) -> list[str]:
    """The swept-key columns of a run table (``table.attrs['swept_keys']`` when present,
    else every column that is not a standard one)."""
    keys = table.attrs.get("swept_keys") if hasattr(table, "attrs") else None
    if keys is not None:
        return [k for k in keys if k in table.columns]
    return [c for c in table.columns if c not in _KNOWN]


def _file_of(run_dir: Path, which: str) -> Path:
    summary = run_dir / "run.json"
    if summary.is_file():
        files = json.loads(summary.read_text()).get("files") or {}
        if which in files:
            return run_dir / files[which]
    return run_dir / f"{which}.nc"


def _scalar(v):
    return v.item() if hasattr(v, "item") else v


def combine_runs(table, variable: Union[None, str, Iterable[str]] = None, which: str = "grid",
                 *, dims: Optional[list[str]] = None, decode_times: bool = True):
    """Open the finished runs' ``grid`` (or ``particles``) files and combine them.

    ``table``: a run table from :func:`run_sweep` or the path of its CSV. ``variable``: a
    name or list of names to keep (default: every data variable). ``dims``: the swept
    keys to turn into dimensions (default: :func:`swept_keys`). Only rows whose status is
    completed or skipped are used. Returns an :class:`xarray.Dataset`, loaded in memory
    (the files are closed).
    """
    import pandas as pd
    import xarray as xr

    if isinstance(table, (str, Path)):
        table = pd.read_csv(table, keep_default_na=False, na_values=[""])
    keys = list(dims) if dims is not None else swept_keys(table)
    rows = table[table["status"].isin(_FINISHED)]
    if rows.empty:
        raise ValueError("no finished runs in the table")
    if rows["case"].nunique() > 1 and "case" not in keys:
        keys = ["case"] + keys
    variables = [variable] if isinstance(variable, str) else \
        (list(variable) if variable is not None else None)

    datasets = []
    for _, row in rows.iterrows():
        path = _file_of(Path(row["run_dir"]), which)
        # particle files of either layout (ragged where particles enter) as one view
        opened = read_particles(path, decode_times) if which == "particles" else \
            xr.open_dataset(path, decode_times=decode_times)
        with opened as ds:
            if variables is not None:
                missing = [v for v in variables if v not in ds.variables]
                if missing:
                    raise KeyError(f"{path}: no variable {', '.join(missing)}; "
                                   f"has {', '.join(map(str, ds.data_vars))}")
                ds = ds[variables]
            ds = ds.load()
        ds.attrs.pop("history", None)
        datasets.append((tuple(_scalar(row[k]) for k in keys), row["key"], ds))

    combine = dict(join="outer", compat="no_conflicts", coords="different",
                   data_vars="all", combine_attrs="drop_conflicts", fill_value=float("nan"))
    if not keys:
        if len(datasets) == 1:
            return datasets[0][2]
        keys_dim = [k for _, k, _ in datasets]
        out = xr.concat([d for _, _, d in datasets], dim="run", **combine)
        return out.assign_coords(run=keys_dim)

    levels = [list(dict.fromkeys(v[i] for v, _, _ in datasets)) for i in range(len(keys))]
    by_values = {v: d for v, _, d in datasets}
    full = len(by_values) == len(datasets) and \
        len(datasets) == _product_size(levels) and \
        all(v in by_values for v in itertools.product(*levels))
    if full:
        def nest(prefix, depth):
            if depth == len(keys):
                return by_values[prefix].expand_dims({k: [prefix[i]] for i, k in enumerate(keys)})
            return [nest(prefix + (val,), depth + 1) for val in levels[depth]]

        out = xr.combine_nested(nest((), 0), concat_dim=keys, **combine)
    else:
        parts = [d.assign_coords(run=k) for _, k, d in datasets]
        out = xr.concat(parts, dim="run", **combine)
        out = out.assign_coords({k: ("run", [v[i] for v, _, _ in datasets])
                                 for i, k in enumerate(keys)})
    out.attrs["swept_keys"] = ", ".join(keys)
    return out


def _product_size(levels) -> int:
    n = 1
    for lv in levels:
        n *= len(lv)
    return n

"""CF compliance of written files, via IOOS compliance-checker (in-process).

``compliance-checker`` is a test dependency (``pip install -e '.[test]'``);
it is imported only when :func:`cf_findings` is called.

Ragged particle files (indexed ragged array, CF 1.11 section 9.3.4): compliance-checker
6.1.0's ``check_domain_variables`` raises on every valid ragged representation
(``resolve_ragged_array_dimension`` returns one value, its caller unpacks two:
ioos/compliance-checker issue #1318), and its other checks do not look at the ragged
structure (an ``instance_dimension`` naming no dimension passes). So for a ragged file
:func:`cf_findings` skips that one check (``skipped`` in its result) and adds the findings of
:func:`ragged_findings`, which checks the structure itself, as high-priority failures.
"""
from __future__ import annotations

import os
import warnings
from typing import Any

__all__ = ["cf_findings", "format_findings", "ragged_findings"]

#: compliance-checker checks that crash on every valid ragged file (see above).
RAGGED_SKIP = ("check_domain_variables",)

_PRIORITY = {3: "high", 2: "medium", 1: "low"}


def _walk(result, out: list[str], prefix: str) -> None:
    for msg in result.msgs or ():
        out.append(f"{prefix}{result.name}: {msg}")
    for child in result.children or ():
        _walk(child, out, prefix)


def cf_findings(path: str | os.PathLike, checker: str = "cf:1.11",
                skip_checks=None) -> dict[str, Any]:
    """Run compliance-checker's ``checker`` on ``path``.

    ``skip_checks`` (names of checks) defaults to :data:`RAGGED_SKIP` for a ragged file
    (which then also gets :func:`ragged_findings`) and to none otherwise.

    Returns ``{"high": int, "medium": int, "low": int, "errors": int,
    "messages": [str, ...]}``: the number of failed checks per priority (as
    in the checker's ``high_count`` etc.), the number of checks that crashed
    (``errors``; such a check reports nothing, so count it as a failure), and
    one line per message, prefixed ``[high]``/``[medium]``/``[low]`` or
    ``[error]``, and the checks ``skipped``.
    """
    ragged = _is_ragged(path)
    if skip_checks is None:
        skip_checks = list(RAGGED_SKIP) if ragged else []
    with warnings.catch_warnings():
        # importing the plugins warns that the ioos_sos checker is deprecated
        warnings.simplefilter("ignore", DeprecationWarning)
        from compliance_checker.runner import CheckSuite

        CheckSuite.load_all_available_checkers()
    suite = CheckSuite()
    ds = suite.load_dataset(os.fspath(path))
    try:
        results = suite.run_all(ds, [checker], skip_checks=list(skip_checks))
    finally:
        close = getattr(ds, "close", None)
        if close is not None:
            try:
                close()
            except Exception:  # already closed
                pass
    if checker not in results:
        raise RuntimeError(f"compliance-checker has no checker {checker!r}")
    groups, errors = results[checker]
    summary = suite.build_structure(checker, groups, os.fspath(path), limit=1)
    messages: list[str] = []
    for weight, level in _PRIORITY.items():
        for res in summary[f"{level}_priorities"]:
            if res.value[0] < res.value[1]:
                _walk(res, messages, f"[{level}] ")
    for name, (exc, _tb) in errors.items():
        messages.append(f"[error] {name}: {type(exc).__name__}: {exc}")
    own = ragged_findings(path) if ragged else []
    messages.extend(f"[high] ragged array: {m}" for m in own)
    return {
        "high": int(summary["high_count"]) + len(own),
        "medium": int(summary["medium_count"]),
        "low": int(summary["low_count"]),
        "errors": len(errors),
        "messages": messages,
        "skipped": list(skip_checks),
    }


def _is_ragged(path) -> bool:
    import netCDF4

    from .reader import particle_layout

    with netCDF4.Dataset(path, "r") as nc:
        return particle_layout(nc) == "ragged"


def ragged_findings(path: str | os.PathLike) -> list[str]:
    """What breaks the indexed ragged array representation of trajectories (CF 1.11
    section 9.3.4, appendix H.4.4) in ``path``; an empty list where nothing does.

    Checked: ``featureType = "trajectory"``; one variable with ``cf_role =
    "trajectory_id"``, 1D over the instance dimension, unique values; one integer index
    variable with ``instance_dimension`` naming that dimension, 1D over the sample
    dimension, without missing values, every value a valid instance index; every variable
    that names ``coordinates`` lies on the sample dimension, and its coordinates exist on
    the sample or the instance dimension and include a time (``standard_name = "time"``)
    and ``x``.
    """
    import netCDF4
    import numpy as np

    out: list[str] = []
    with netCDF4.Dataset(path, "r") as nc:
        if getattr(nc, "featureType", "").lower() != "trajectory":
            out.append(f"featureType is {getattr(nc, 'featureType', None)!r}, not 'trajectory'")
        roles = [v for v in nc.variables.values() if getattr(v, "cf_role", None) == "trajectory_id"]
        index = [v for v in nc.variables.values() if "instance_dimension" in v.ncattrs()]
        if len(roles) != 1 or len(index) != 1:
            return out + [f"{len(roles)} variables with cf_role = 'trajectory_id' and "
                          f"{len(index)} with instance_dimension (one of each wanted)"]
        role, idx = roles[0], index[0]
        if len(role.dimensions) != 1:
            return out + [f"{role.name} has dimensions {role.dimensions}, wanted one"]
        inst = role.dimensions[0]
        n_inst = len(nc.dimensions[inst])
        ids = np.ma.asarray(role[:])
        if np.ma.count_masked(ids) or np.unique(ids).size != ids.size:
            out.append(f"{role.name}: missing or repeated ids")
        if idx.instance_dimension != inst:
            out.append(f"{idx.name}: instance_dimension = {idx.instance_dimension!r}, but the "
                       f"trajectory ids lie on {inst!r}")
        if len(idx.dimensions) != 1 or idx.dimensions[0] == inst:
            return out + [f"{idx.name} has dimensions {idx.dimensions}: wanted the sample "
                          f"dimension alone"]
        obs = idx.dimensions[0]
        if not np.issubdtype(idx.dtype, np.integer):
            out.append(f"{idx.name} has type {idx.dtype}, not an integer")
        k = np.ma.asarray(idx[:])
        if np.ma.count_masked(k):
            out.append(f"{idx.name} has missing values")
        elif k.size and (k.min() < 0 or k.max() >= n_inst):
            out.append(f"{idx.name} holds values outside 0 .. {n_inst - 1}")
        for v in nc.variables.values():
            if "coordinates" not in v.ncattrs():
                continue
            if v.dimensions != (obs,):
                out.append(f"{v.name} has dimensions {v.dimensions}, not ({obs!r},)")
            names = v.coordinates.split()
            missing = [n for n in names if n not in nc.variables]
            if missing:
                out.append(f"{v.name}: coordinates {missing} are not in the file")
                continue
            bad = [n for n in names if nc[n].dimensions not in ((obs,), (inst,))]
            if bad:
                out.append(f"{v.name}: coordinates {bad} lie on neither {obs!r} nor {inst!r}")
            if not any(getattr(nc[n], "standard_name", None) == "time" for n in names):
                out.append(f"{v.name}: no time among its coordinates")
            if "x" not in names:
                out.append(f"{v.name}: x is not among its coordinates")
    return out


def format_findings(findings: dict[str, Any]) -> str:
    """Human-readable summary of :func:`cf_findings`' result."""
    head = (
        f"high={findings['high']} medium={findings['medium']} "
        f"low={findings['low']} errors={findings['errors']}"
    )
    return "\n".join([head, *findings["messages"]])

"""CF compliance of written files, via IOOS compliance-checker (in-process).

``compliance-checker`` is a test dependency (``pip install -e '.[test]'``);
it is imported only when :func:`cf_findings` is called.
"""
from __future__ import annotations

import os
import warnings
from typing import Any

__all__ = ["cf_findings", "format_findings"]

_PRIORITY = {3: "high", 2: "medium", 1: "low"}


def _walk(result, out: list[str], prefix: str) -> None:
    for msg in result.msgs or ():
        out.append(f"{prefix}{result.name}: {msg}")
    for child in result.children or ():
        _walk(child, out, prefix)


def cf_findings(path: str | os.PathLike, checker: str = "cf:1.11") -> dict[str, Any]:
    """Run compliance-checker's ``checker`` on ``path``.

    Returns ``{"high": int, "medium": int, "low": int, "errors": int,
    "messages": [str, ...]}``: the number of failed checks per priority (as
    in the checker's ``high_count`` etc.), the number of checks that crashed
    (``errors``; such a check reports nothing, so count it as a failure), and
    one line per message, prefixed ``[high]``/``[medium]``/``[low]`` or
    ``[error]``.
    """
    with warnings.catch_warnings():
        # importing the plugins warns that the ioos_sos checker is deprecated
        warnings.simplefilter("ignore", DeprecationWarning)
        from compliance_checker.runner import CheckSuite

        CheckSuite.load_all_available_checkers()
    suite = CheckSuite()
    ds = suite.load_dataset(os.fspath(path))
    try:
        results = suite.run_all(ds, [checker], skip_checks=[])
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
    return {
        "high": int(summary["high_count"]),
        "medium": int(summary["medium_count"]),
        "low": int(summary["low_count"]),
        "errors": len(errors),
        "messages": messages,
    }


def format_findings(findings: dict[str, Any]) -> str:
    """Human-readable summary of :func:`cf_findings`' result."""
    head = (
        f"high={findings['high']} medium={findings['medium']} "
        f"low={findings['low']} errors={findings['errors']}"
    )
    return "\n".join([head, *findings["messages"]])

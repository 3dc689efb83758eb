"""From validation errors to message lines: ``FILE: case 'NAME': KEY.PATH = VALUE: expected``.

:func:`error_lines` turns a pydantic ``ValidationError`` into one line per problem (the
problems a model validator raised together as
:class:`~pipeline.scenario.errors.SceneIssues` become one line each), says where a bad
value came from (``(set in [defaults])``) and suggests the nearest allowed key for a
misspelt one; :func:`raise_lines` raises them as one
:class:`~pipeline.scenario.errors.ScenarioError`. Which keys are allowed where is asked
of a function the caller passes (the scene model knows its own schema).
"""
from __future__ import annotations

import difflib
from typing import Any, Callable, Iterable, Optional

from pydantic import ValidationError

from .errors import ScenarioError, SceneIssues, format_loc, format_value
from .series import SPEC_TAGS

__all__ = ["NOVALUE", "AllowedAt", "error_lines", "line", "raise_lines"]

#: Marks "no value to show" in a message line.
NOVALUE = ...

#: ``allowed_at(parent_path) -> [allowed keys] or None`` (None: no suggestion).
AllowedAt = Callable[[tuple], Optional[list[str]]]


def _clean_loc(loc: Iterable) -> tuple:
    return tuple(p for p in loc if p not in SPEC_TAGS and p != "[key]")


def _clean_msg(msg: str) -> str:
    for lead in ("Value error, ", "Assertion failed, "):
        if msg.startswith(lead):
            return msg[len(lead):]
    return msg


def _suggest(loc: tuple, allowed_at: AllowedAt) -> str:
    if not loc or not isinstance(loc[-1], str):
        return ""
    allowed = allowed_at(loc[:-1])
    if not allowed:
        return ""
    close = difflib.get_close_matches(loc[-1], allowed, n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return " (allowed: " + ", ".join(allowed) + ")"


def _has_path(d: Any, loc: tuple) -> bool:
    cur = d
    for p in loc:
        if isinstance(cur, dict) and isinstance(p, str) and p in cur:
            cur = cur[p]
        elif isinstance(cur, list) and isinstance(p, int) and 0 <= p < len(cur):
            cur = cur[p]
        else:
            return False
    return True


def line(prefix: str, loc: tuple, value: Any, msg: str, note: str = "") -> str:
    """One message line: ``PREFIX KEY.PATH = VALUE NOTE: MSG`` (``PREFIX MSG`` without a path)."""
    if not loc:
        return f"{prefix}{msg}"
    val = "" if value is NOVALUE else f" = {format_value(value)}"
    return f"{prefix}{format_loc(loc)}{val}{note}: {msg}"


def error_lines(exc: ValidationError, prefix: str, allowed_at: AllowedAt,
                own: Any = None, defaults: Any = None,
                overridden: Iterable[tuple] = ()) -> list[str]:
    """One line per pydantic error. ``own``/``defaults``/``overridden``: the case's own
    table, the file's [defaults] and the overridden paths, to say where a bad value came
    from."""
    overridden = [tuple(o) for o in overridden]

    def note(loc: tuple) -> str:
        if any(loc[:len(o)] == o for o in overridden):
            return ""
        if own is not None and defaults and loc and not _has_path(own, loc) \
                and _has_path(defaults, loc):
            return " (set in [defaults])"
        return ""

    out: list[str] = []
    for err in exc.errors(include_url=False):
        loc = _clean_loc(err["loc"])
        ctx_err = (err.get("ctx") or {}).get("error")
        if isinstance(ctx_err, SceneIssues):
            for sub, value, msg in ctx_err.issues:
                full = loc + tuple(sub)
                out.append(line(prefix, full, value, msg, note(full)))
            continue
        msg = _clean_msg(err["msg"])
        value = NOVALUE if err["type"] == "missing" else err.get("input", NOVALUE)
        if err["type"] == "extra_forbidden":
            msg += _suggest(loc, allowed_at)
        out.append(line(prefix, loc, value, msg, note(loc)))
    # keep order, drop repeats
    return list(dict.fromkeys(out))


def raise_lines(lines: list[str], path: Optional[str]) -> None:
    """Raise the lines (if any) as one :class:`ScenarioError`."""
    if lines:
        raise ScenarioError("\n".join(lines), lines=lines, path=path)

"""``--set`` style overrides of a raw (merged, unvalidated) case table.

An override is ``KEY=VALUE``: KEY a dotted path as written (``numerics.dx``,
``tracer.C.Du``, ``water[0].depth``) or a bare leaf name (``dx``) that names one path
only; VALUE read as a TOML value (``0.25``, ``[1, 2]``, ``"wall"``, ``true``), else taken
as a bare string. The paths a table does not spell out but a model would accept (keys
left at their defaults) come from a ``settable(raw)`` function the caller passes, so
this module knows nothing of the scene's schema. Problems raise :class:`OverrideError`.
"""
from __future__ import annotations

import copy
import difflib
import re
import tomllib
from typing import Any, Callable, Iterable, Mapping, Union

from .errors import format_loc, format_value

__all__ = ["Overrides", "Settable", "OverrideError", "parse_path", "parse_overrides",
           "resolve_path", "apply", "plain"]

Overrides = Union[None, Mapping[str, Any], Iterable[str], str]
#: ``settable(raw) -> {path, ...}``: the paths a table may set beyond those it holds.
Settable = Callable[[Mapping[str, Any]], set[tuple]]


class OverrideError(ValueError):
    """A bad override (its message says which and why)."""


_SEG = re.compile(r"^([^\[\]]*)((?:\[\s*\d+\s*\])*)$")


def parse_path(key: str) -> tuple:
    """``"water[0].depth"`` -> ``("water", 0, "depth")``."""
    parts: list[Union[str, int]] = []
    for seg in key.split("."):
        seg = seg.strip()
        m = _SEG.match(seg)
        if not seg or not m:
            raise OverrideError(f"{key!r} is not a key path (expected e.g. numerics.dx, "
                                f"tracer.C.Du or water[0].depth)")
        name = m.group(1)
        if name:
            parts.append(int(name) if name.isdigit() else name)
        parts.extend(int(i) for i in re.findall(r"\d+", m.group(2)))
    return tuple(parts)


def _candidates(raw: Mapping[str, Any], settable: Settable) -> set[tuple]:
    """Every key path of the table, plus the settable keys left at their defaults (so
    ``cfl=0.3`` works when the file does not mention cfl)."""
    out: set[tuple] = set()

    def walk(d: Any, path: tuple) -> None:
        if isinstance(d, dict):
            for k, v in d.items():
                out.add(path + (k,))
                walk(v, path + (k,))
        elif isinstance(d, list):
            for i, v in enumerate(d):
                if isinstance(v, dict):
                    walk(v, path + (i,))

    walk(raw, ())
    return out | settable(raw)


def resolve_path(raw: Mapping[str, Any], key: str, settable: Settable) -> tuple:
    """Turn an override key into a path tuple: a dotted path as written, or a bare leaf
    name resolved to the unique path ending in it."""
    key = key.strip()
    if not key:
        raise OverrideError("empty key")
    if "." in key or "[" in key:
        return parse_path(key)
    cands = _candidates(raw, settable)
    found = sorted((c for c in cands if c[-1] == key), key=format_loc)
    if len(found) == 1:
        return found[0]
    if not found:
        leaves = sorted({c[-1] for c in cands if isinstance(c[-1], str)})
        close = difflib.get_close_matches(key, leaves, n=3, cutoff=0.6)
        hint = f" (did you mean {', '.join(close)}?)" if close else \
            " (use a dotted path such as numerics.dx)"
        raise OverrideError(f"no key named {key!r} in this case{hint}")
    raise OverrideError(f"{key!r} is ambiguous; use one of "
                        + ", ".join(format_loc(c) for c in found))


def _parse_value(text: str) -> Any:
    text = text.strip()
    try:
        parsed = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return text
    if set(parsed) != {"v"}:
        return text
    return parsed["v"]


def parse_overrides(overrides: Overrides) -> list[tuple[str, Any]]:
    """``["numerics.dx=0.25", "left=\\"wall\\""]`` or ``{"numerics.dx": 0.25}`` ->
    ``[(key, value), ...]``. A string VALUE is read as a TOML value (``0.25``,
    ``[1, 2]``, ``"wall"``, ``true``), else taken as a bare string."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(k), v) for k, v in overrides.items()]
    if isinstance(overrides, str):
        overrides = [overrides]
    out = []
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise OverrideError(f"override {item!r} is not of the form KEY=VALUE")
        key, _, value = item.partition("=")
        out.append((key.strip(), _parse_value(value)))
    return out


def _set_path(raw: dict, path: tuple, value: Any) -> None:
    cur: Any = raw
    for i, p in enumerate(path):
        last = i == len(path) - 1
        where = format_loc(path[:i]) or "the case table"
        if isinstance(cur, dict):
            if not isinstance(p, str):
                raise OverrideError(f"{where} is a table, not an array: use a name, not [{p}]")
            if last:
                cur[p] = copy.deepcopy(value)
                return
            if p not in cur:
                if isinstance(path[i + 1], int):
                    raise OverrideError(f"{format_loc(path[:i + 1])} does not exist, "
                                        f"so it has no element [{path[i + 1]}]")
                cur[p] = {}
            cur = cur[p]
        elif isinstance(cur, list):
            if not isinstance(p, int):
                raise OverrideError(f"{where} is an array of tables: use {where}[0].{p}")
            if not 0 <= p < len(cur):
                raise OverrideError(f"{where} has {len(cur)} element(s); [{p}] is out of range")
            if last:
                cur[p] = copy.deepcopy(value)
                return
            cur = cur[p]
        else:
            raise OverrideError(f"{where} = {format_value(cur)} is a value, not a table")


def apply(raw: Mapping[str, Any], overrides: Overrides,
          settable: Settable) -> tuple[dict, dict[str, Any]]:
    """Apply overrides to a copy of a raw case table. Returns the new table and
    ``{resolved.dotted.path: value}``; the case name and scenario cannot be overridden."""
    new = copy.deepcopy(dict(raw))
    done: dict[str, Any] = {}
    for key, value in parse_overrides(overrides):
        try:
            path = resolve_path(new, key, settable)
        except OverrideError as exc:
            raise OverrideError(f"override {key} = {format_value(value)}: {exc}") from None
        if path and path[0] in ("name", "scenario"):
            raise OverrideError(f"override {key} = {format_value(value)}: "
                                f"the case name and scenario cannot be overridden")
        try:
            _set_path(new, path, value)
        except OverrideError as exc:
            raise OverrideError(f"override {format_loc(path)} = {format_value(value)}: "
                                f"{exc}") from None
        done[format_loc(path)] = value
    return new, done


def plain(v: Any) -> Any:
    """Tuples as lists, recursively (a dumped model as a raw table)."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    return v

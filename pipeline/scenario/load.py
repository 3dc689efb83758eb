"""Reading scenario files: TOML -> merged raw tables -> overrides -> validated Scenes.

Every problem becomes one :class:`~pipeline.scenario.model.ScenarioError` whose message
has one line per problem: ``FILE: case 'NAME': KEY.PATH = VALUE: what was expected``.
All of it happens before anything runs.
"""
from __future__ import annotations

import copy
import difflib
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .model import (
    Bed,
    Domain,
    Numerics,
    Output,
    Physics,
    ScenarioError,
    Scene,
    SceneIssues,
    Sweep,
    Table,
    Tracer,
    TracerRegion,
    WaterRegion,
    _SPEC_TAGS,
    format_loc,
    format_value,
)

__all__ = [
    "ScenarioFile",
    "load_scenario",
    "load_scene",
    "expand_sweep",
    "parse_overrides",
    "apply_overrides",
    "resolve_key",
]

Overrides = Union[None, Mapping[str, Any], Iterable[str], str]

_NOVALUE = ...
_MAX_LINES_PER_SWEEP = 20

_SECTIONS: dict[str, type[BaseModel]] = {
    "domain": Domain,
    "bed": Bed,
    "physics": Physics,
    "numerics": Numerics,
    "output": Output,
}
_SPEC_FIELDS = {"elevation", "manning_n", "depth", "surface", "velocity", "value"}


class _FileModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    title: str = ""
    description: str = ""
    references: str = ""
    defaults: dict[str, Any] = {}
    case: list[dict[str, Any]] = Field(min_length=1)
    sweep: list[dict[str, Any]] = []


# --------------------------------------------------------------------------- messages

class _OverrideError(ValueError):
    pass


def _clean_loc(loc: Iterable) -> tuple:
    return tuple(p for p in loc if p not in _SPEC_TAGS and p != "[key]")


def _clean_msg(msg: str) -> str:
    for lead in ("Value error, ", "Assertion failed, "):
        if msg.startswith(lead):
            return msg[len(lead):]
    return msg


def _scene_allowed(parent: tuple) -> list[str] | None:
    p = parent
    if p == ():
        return [f for f in Scene.model_fields if f not in ("scenario",)]
    if len(p) == 1 and p[0] in _SECTIONS:
        return list(_SECTIONS[p[0]].model_fields)
    if len(p) == 2 and p[0] == "water" and isinstance(p[1], int):
        return list(WaterRegion.model_fields)
    if len(p) == 2 and p[0] == "tracer":
        return list(Tracer.model_fields)
    if len(p) == 4 and p[0] == "tracer" and p[2] == "initial":
        return list(TracerRegion.model_fields)
    if p and p[-1] in _SPEC_FIELDS:
        return list(Table.model_fields)
    return None


def _file_allowed(parent: tuple) -> list[str] | None:
    return list(_FileModel.model_fields) if parent == () else None


def _sweep_allowed(parent: tuple) -> list[str] | None:
    return list(Sweep.model_fields) if parent == () else None


def _suggest(loc: tuple, allowed_at) -> str:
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


def _line(prefix: str, loc: tuple, value: Any, msg: str, note: str = "") -> str:
    if not loc:
        return f"{prefix}{msg}"
    val = "" if value is _NOVALUE else f" = {format_value(value)}"
    return f"{prefix}{format_loc(loc)}{val}{note}: {msg}"


def _lines(exc: ValidationError, prefix: str, allowed_at=_scene_allowed,
           own: Any = None, defaults: Any = None, overridden: Iterable[tuple] = ()) -> list[str]:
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
                out.append(_line(prefix, full, value, msg, note(full)))
            continue
        msg = _clean_msg(err["msg"])
        value = _NOVALUE if err["type"] == "missing" else err.get("input", _NOVALUE)
        if err["type"] == "extra_forbidden":
            msg += _suggest(loc, allowed_at)
        out.append(_line(prefix, loc, value, msg, note(loc)))
    # keep order, drop repeats
    return list(dict.fromkeys(out))


def _raise(lines: list[str], path: str | None) -> None:
    if lines:
        raise ScenarioError("\n".join(lines), lines=lines, path=path)


# --------------------------------------------------------------------------- overrides

_SEG = re.compile(r"^([^\[\]]*)((?:\[\s*\d+\s*\])*)$")


def _parse_path(key: str) -> tuple:
    parts: list[Union[str, int]] = []
    for seg in key.split("."):
        seg = seg.strip()
        m = _SEG.match(seg)
        if not seg or not m:
            raise _OverrideError(f"{key!r} is not a key path (expected e.g. numerics.dx, "
                                 f"tracer.C.Du or water[0].depth)")
        name = m.group(1)
        if name:
            parts.append(int(name) if name.isdigit() else name)
        parts.extend(int(i) for i in re.findall(r"\d+", m.group(2)))
    return tuple(parts)


def _candidates(raw: Mapping[str, Any]) -> set[tuple]:
    """Every key path of the merged case table, plus the settable keys left at their
    defaults (so ``cfl=0.3`` works when the file does not mention cfl)."""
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
    for f in Scene.model_fields:
        if f not in ("name", "scenario"):
            out.add((f,))
    for sec, model in _SECTIONS.items():
        for f in model.model_fields:
            out.add((sec, f))
    water = raw.get("water")
    if isinstance(water, list):
        for i, w in enumerate(water):
            if isinstance(w, dict):
                out.add(("water", i, "velocity"))
    tracers = raw.get("tracer")
    if isinstance(tracers, dict):
        for name, tr in tracers.items():
            if isinstance(tr, dict):
                for f in Tracer.model_fields:
                    out.add(("tracer", name, f))
    return out


def resolve_key(raw: Mapping[str, Any], key: str) -> tuple:
    """Turn an override key into a path tuple: a dotted path as written, or a bare leaf
    name (``dx``) resolved to the unique path ending in it. Raises ``ValueError``."""
    try:
        return _resolve_key(raw, key)
    except _OverrideError as exc:
        raise ValueError(str(exc)) from None


def _resolve_key(raw: Mapping[str, Any], key: str) -> tuple:
    key = key.strip()
    if not key:
        raise _OverrideError("empty key")
    if "." in key or "[" in key:
        return _parse_path(key)
    cands = sorted((c for c in _candidates(raw) if c[-1] == key), key=format_loc)
    if len(cands) == 1:
        return cands[0]
    if not cands:
        leaves = sorted({c[-1] for c in _candidates(raw) if isinstance(c[-1], str)})
        close = difflib.get_close_matches(key, leaves, n=3, cutoff=0.6)
        hint = f" (did you mean {', '.join(close)}?)" if close else \
            " (use a dotted path such as numerics.dx)"
        raise _OverrideError(f"no key named {key!r} in this case{hint}")
    raise _OverrideError(f"{key!r} is ambiguous; use one of "
                         + ", ".join(format_loc(c) for c in cands))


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
            raise _OverrideError(f"override {item!r} is not of the form KEY=VALUE")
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
                raise _OverrideError(f"{where} is a table, not an array: use a name, not [{p}]")
            if last:
                cur[p] = copy.deepcopy(value)
                return
            if p not in cur:
                if isinstance(path[i + 1], int):
                    raise _OverrideError(f"{format_loc(path[:i + 1])} does not exist, "
                                         f"so it has no element [{path[i + 1]}]")
                cur[p] = {}
            cur = cur[p]
        elif isinstance(cur, list):
            if not isinstance(p, int):
                raise _OverrideError(f"{where} is an array of tables: use {where}[0].{p}")
            if not 0 <= p < len(cur):
                raise _OverrideError(f"{where} has {len(cur)} element(s); [{p}] is out of range")
            if last:
                cur[p] = copy.deepcopy(value)
                return
            cur = cur[p]
        else:
            raise _OverrideError(f"{where} = {format_value(cur)} is a value, not a table")


def apply_overrides(raw: Mapping[str, Any], overrides: Overrides) -> tuple[dict, dict[str, Any]]:
    """Apply overrides to a copy of a raw (merged, unvalidated) case table. Returns the
    new table and ``{resolved.dotted.path: value}``. Raises ``ValueError``."""
    try:
        return _apply(raw, overrides)
    except _OverrideError as exc:
        raise ValueError(str(exc)) from None


def _apply(raw: Mapping[str, Any], overrides: Overrides) -> tuple[dict, dict[str, Any]]:
    new = copy.deepcopy(dict(raw))
    done: dict[str, Any] = {}
    for key, value in parse_overrides(overrides):
        try:
            path = _resolve_key(new, key)
        except _OverrideError as exc:
            raise _OverrideError(f"override {key} = {format_value(value)}: {exc}") from None
        if path and path[0] in ("name", "scenario"):
            raise _OverrideError(f"override {key} = {format_value(value)}: "
                                 f"the case name and scenario cannot be overridden")
        try:
            _set_path(new, path, value)
        except _OverrideError as exc:
            raise _OverrideError(f"override {format_loc(path)} = {format_value(value)}: "
                                 f"{exc}") from None
        done[format_loc(path)] = value
    return new, done


# --------------------------------------------------------------------------- files

def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict:
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _to_lists(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _to_lists(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_to_lists(x) for x in v]
    return v


@dataclass
class _Parsed:
    label: str
    path: Path
    stem: str
    title: str
    description: str
    references: str
    defaults: dict
    cases: dict  # name -> the case's own table
    sweeps: list

    def merged(self, name: str) -> dict:
        m = _merge(self.defaults, self.cases[name])
        m["scenario"] = self.stem
        m.setdefault("title", self.title)
        m.setdefault("description", self.description)
        m.setdefault("references", self.references)
        return m

    def pick(self, case: Optional[str]) -> str:
        names = list(self.cases)
        if case is None:
            if len(names) == 1:
                return names[0]
            _raise([f"{self.label}: several cases, name one of: {', '.join(names)}"], self.label)
        if case not in self.cases:
            _raise([f"{self.label}: no case {case!r}; cases: {', '.join(names)}"], self.label)
        return case


def _read(path: Union[str, os.PathLike]) -> _Parsed:
    label = os.fspath(path)
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        _raise([f"{label}: no such scenario file"], label)
    except IsADirectoryError:
        _raise([f"{label}: is a directory, not a scenario file"], label)
    except (OSError, UnicodeDecodeError) as exc:
        _raise([f"{label}: cannot read: {exc}"], label)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        _raise([f"{label}: TOML syntax error: {exc}"], label)
    for key in ("case", "sweep"):
        if isinstance(data.get(key), dict):
            _raise([f"{label}: {key} = {format_value(data[key])}: write [[{key}]] "
                    f"(an array of tables), not [{key}]"], label)
    try:
        fm = _FileModel.model_validate(data)
    except ValidationError as exc:
        lines = _lines(exc, f"{label}: ", _file_allowed)
        lines = [ln + " (at least one [[case]] table)" if ln.endswith(": case: Field required")
                 else ln for ln in lines]
        _raise(lines, label)

    lines: list[str] = []
    for bad in ("name", "scenario"):
        if bad in fm.defaults:
            lines.append(f"{label}: defaults.{bad} = {format_value(fm.defaults[bad])}: "
                         f"not allowed in [defaults]"
                         + (" (each case names itself)" if bad == "name" else
                            " (the scenario id is the file name)"))
    cases: dict[str, dict] = {}
    for i, c in enumerate(fm.case):
        name = c.get("name", _NOVALUE)
        if name is _NOVALUE:
            lines.append(f"{label}: case[{i}].name: Field required (every [[case]] needs a name)")
            continue
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*", name):
            lines.append(f"{label}: case[{i}].name = {format_value(name)}: expected a name of "
                         f"letters, digits, '_', '-', '.'")
            continue
        if name in cases:
            lines.append(f"{label}: case[{i}].name = {format_value(name)}: duplicate case name")
            continue
        if "scenario" in c:
            lines.append(f"{label}: case '{name}': scenario = {format_value(c['scenario'])}: "
                         f"not allowed (the scenario id is the file name)")
        cases[name] = c
    _raise(lines, label)
    return _Parsed(label=label, path=p, stem=p.stem, title=fm.title or p.stem,
                   description=fm.description, references=fm.references,
                   defaults=fm.defaults, cases=cases, sweeps=fm.sweep)


def _validate(raw: dict, prefix: str, source: Optional[str], own: Any = None,
              defaults: Any = None, overridden: Iterable[tuple] = ()) -> Scene:
    try:
        scene = Scene.model_validate(raw)
    except ValidationError as exc:
        _raise(_lines(exc, prefix, _scene_allowed, own, defaults, overridden), source)
    scene._source = source
    return scene


def _csv_series(spec: Any, base: Path, where: str, prefix: str, label: str) -> Any:
    """A boundary time series ``{csv = "FILE", column = "NAME"[, time = "t"]}`` read into a
    table ``{t = [...], value = [...]}`` (FILE relative to the scenario file). The data, not
    the file name, go into the run key, so editing the CSV makes a new run."""
    if not (isinstance(spec, dict) and "csv" in spec):
        return spec
    extra = set(spec) - {"csv", "column", "time"}
    if extra or "column" not in spec:
        _raise([f"{prefix}{where} = {spec!r}: a CSV series is {{csv = \"FILE\", column = "
                f"\"NAME\"}} (optional time = \"t\")"], label)
    f = (base / str(spec["csv"])).resolve()
    tcol, col = str(spec.get("time", "t")), str(spec["column"])
    try:
        import pandas as pd

        df = pd.read_csv(f, comment="#")
    except (OSError, ValueError) as exc:
        _raise([f"{prefix}{where}: cannot read {f}: {exc}"], label)
    missing = [c for c in (tcol, col) if c not in df.columns]
    if missing:
        _raise([f"{prefix}{where}: {f} has no column(s) {', '.join(missing)} "
                f"(columns: {', '.join(map(str, df.columns))})"], label)
    return {"t": [float(v) for v in df[tcol]], "value": [float(v) for v in df[col]]}


def _read_csv_series(raw: dict, base: Path, prefix: str, label: str) -> dict:
    for side, ob in (raw.get("boundary") or {}).items():
        if not isinstance(ob, dict):
            continue
        for key in ("velocity", "discharge", "depth"):
            if key in ob:
                ob[key] = _csv_series(ob[key], base, f"boundary.{side}.{key}", prefix, label)
        for name, v in (ob.get("tracer") or {}).items():
            ob["tracer"][name] = _csv_series(v, base, f"boundary.{side}.tracer.{name}", prefix,
                                             label)
    return raw


def _build(parsed: _Parsed, name: str, overrides: Overrides = None,
           prefix: Optional[str] = None) -> tuple[Scene, dict[str, Any]]:
    prefix = prefix if prefix is not None else f"{parsed.label}: case '{name}': "
    raw = parsed.merged(name)
    try:
        raw, done = _apply(raw, overrides)
    except _OverrideError as exc:
        _raise([f"{prefix}{exc}"], parsed.label)
    raw = _read_csv_series(raw, Path(parsed.path).parent, prefix, parsed.label)
    paths = [_parse_path(k) for k in done]
    scene = _validate(raw, prefix, parsed.label, parsed.cases[name], parsed.defaults, paths)
    return scene, done


def _scene_with_overrides(scene: Scene, overrides: Overrides) -> Scene:
    source = scene._source
    prefix = f"{source or '<scene>'}: case '{scene.name}': "
    base = _to_lists(scene.model_dump(exclude_none=True))
    try:
        raw, _ = _apply(base, overrides)
    except _OverrideError as exc:
        _raise([f"{prefix}{exc}"], source)
    return _validate(raw, prefix, source)


# --------------------------------------------------------------------------- public

Run = tuple[str, dict[str, Any], Scene]


@dataclass(frozen=True)
class ScenarioFile:
    """A loaded scenario file: every case validated, every sweep expanded and validated."""

    path: Path
    title: str
    description: str
    references: str
    cases: dict[str, Scene]
    sweeps: dict[str, Sweep]
    _parsed: _Parsed = field(repr=False, compare=False)
    _runs: dict[str, list[Run]] = field(repr=False, compare=False)

    @property
    def name(self) -> str:
        """The scenario id (the file stem)."""
        return self.path.stem

    def scene(self, case: Optional[str] = None, overrides: Overrides = None) -> Scene:
        """One case, optionally with overrides applied to its raw table (re-validated)."""
        name = self._parsed.pick(case)
        if not overrides:
            return self.cases[name]
        return _build(self._parsed, name, overrides)[0]

    def expand(self, sweep: str) -> list[Run]:
        return expand_sweep(self, sweep)


def _expand(parsed: _Parsed, sweep: Sweep, lines: list[str]) -> list[Run]:
    runs: list[Run] = []
    failed = 0
    base = f"{parsed.label}: sweep '{sweep.name}': "
    for case in sweep.cases:
        for combo in sweep.combinations():
            label = ", ".join(f"{k} = {format_value(v)}" for k, v in combo.items())
            prefix = f"{base}case '{case}' ({label}): "
            try:
                scene, done = _build(parsed, case, combo, prefix)
            except ScenarioError as exc:
                failed += 1
                if failed <= _MAX_LINES_PER_SWEEP:
                    lines.extend(exc.lines)
                continue
            runs.append((case, done, scene))
    if failed > _MAX_LINES_PER_SWEEP:
        lines.append(f"{base}... and {failed - _MAX_LINES_PER_SWEEP} more failing run(s)")
    return runs


def load_scenario(path: Union[str, os.PathLike]) -> ScenarioFile:
    """Read and validate a whole scenario file (every case and every sweep run).
    Raises :class:`ScenarioError` listing every problem."""
    parsed = _read(path)
    lines: list[str] = []
    cases: dict[str, Scene] = {}
    for name in parsed.cases:
        try:
            cases[name] = _build(parsed, name)[0]
        except ScenarioError as exc:
            lines.extend(exc.lines)
    sweeps: dict[str, Sweep] = {}
    runs: dict[str, list[Run]] = {}
    for i, raw in enumerate(parsed.sweeps):
        sname = raw.get("name")
        label = f"sweep '{sname}'" if isinstance(sname, str) else f"sweep[{i}]"
        prefix = f"{parsed.label}: {label}: "
        if "cases" not in raw:
            raw = {**raw, "cases": list(parsed.cases)}
        try:
            sw = Sweep.model_validate(raw)
        except ValidationError as exc:
            lines.extend(_lines(exc, prefix, _sweep_allowed))
            continue
        if sw.name in sweeps:
            lines.append(f"{prefix}name = {format_value(sw.name)}: duplicate sweep name")
            continue
        unknown = [c for c in sw.cases if c not in parsed.cases]
        if unknown:
            lines.append(f"{prefix}cases = {format_value(list(sw.cases))}: unknown case(s) "
                         f"{', '.join(unknown)}; cases: {', '.join(parsed.cases)}")
            continue
        sweeps[sw.name] = sw
        runs[sw.name] = _expand(parsed, sw, lines)
    _raise(list(dict.fromkeys(lines)), parsed.label)
    return ScenarioFile(path=parsed.path, title=parsed.title, description=parsed.description,
                        references=parsed.references, cases=cases, sweeps=sweeps,
                        _parsed=parsed, _runs=runs)


def load_scene(path: Union[str, os.PathLike], case: Optional[str] = None,
               overrides: Overrides = None) -> Scene:
    """Read one case of a scenario file, apply overrides (``["KEY=VALUE", ...]`` or a dict)
    to its raw table and validate it. ``case`` may be left out when the file has one case.
    Other cases and sweeps of the file are not validated."""
    parsed = _read(path)
    name = parsed.pick(case)
    return _build(parsed, name, overrides)[0]


def expand_sweep(scenario_file: Union[ScenarioFile, str, os.PathLike], name: str) -> list[Run]:
    """The runs of a sweep: ``[(case name, {dotted.key: value}, Scene), ...]``, cases in the
    sweep's order, then combinations (``product``: last key fastest; ``zip``: pairwise)."""
    sf = scenario_file if isinstance(scenario_file, ScenarioFile) else load_scenario(scenario_file)
    if name not in sf.sweeps:
        known = ", ".join(sf.sweeps) or "none"
        _raise([f"{sf._parsed.label}: no sweep {name!r}; sweeps: {known}"], sf._parsed.label)
    return [(c, dict(o), s) for c, o, s in sf._runs[name]]

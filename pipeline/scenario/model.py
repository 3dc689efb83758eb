"""Validated scene models (pydantic v2, frozen, unknown keys forbidden).

A :class:`Scene` is one fully validated case of a scenario file. Its sub-models:

* :class:`Domain`      ``x`` (x_min, x_max), ``left``, ``right`` (boundary kinds)
* :class:`Bed`         ``elevation``, ``manning_n`` (field specs), ``dx_b`` (m or None)
* :class:`WaterRegion` ``x``, ``depth`` | ``surface``, ``velocity``
* :class:`Tracer`      ``Du``, ``background``, ``initial`` (tuple of :class:`TracerRegion`:
  ``x``, ``value``)
* :class:`Physics`     ``g``, ``rho_w``
* :class:`Numerics`    ``dx``, ``cfl``, ``dt_initial``, ``h_factor``, ``h_max_factor``,
  ``newton_tol``, ``artificial_viscosity``, ``max_steps``
* :class:`Output`      ``times``, ``grid_dx``, ``t_end``

A *field spec* is a float, a formula string (see :mod:`pipeline.scenario.fields`) or a
:class:`Table`. Optional values left out are ``None`` in the model; the resolved values
are the Scene properties ``t_end``, ``grid_dx`` and ``dx_b``.
"""
from __future__ import annotations

import hashlib
import json
import keyword
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Strict,
    Tag,
    model_validator,
)

from . import fields as _fields
from .compare import EXACT_SOLUTIONS, Compare  # noqa: F401  (the [case.compare] table)

__all__ = [
    "ScenarioError",
    "SceneIssues",
    "BoundaryKind",
    "BOUNDARY_KINDS",
    "RESERVED_NAMES",
    "Table",
    "FieldSpec",
    "Domain",
    "Bed",
    "WaterRegion",
    "TracerRegion",
    "Tracer",
    "Physics",
    "Numerics",
    "Output",
    "Scene",
    "Sweep",
    "format_loc",
    "format_value",
]


class ScenarioError(ValueError):
    """Bad scenario input: one message, one line per problem, each naming the file,
    the case, the key path, the value and what was expected."""

    def __init__(self, message: str, lines: list[str] | None = None, path: str | None = None):
        super().__init__(message)
        self.lines = list(lines) if lines is not None else message.splitlines()
        self.path = path


class SceneIssues(ValueError):
    """Raised inside model validators: several problems ``(loc, value, message)``, each
    with a key path relative to the model that raised it (value ``...`` for none). The
    loader turns them into one line each."""

    def __init__(self, issues: list[tuple[tuple, Any, str]]):
        self.issues = list(issues)
        text = "; ".join(
            (f"{format_loc(loc)}" + ("" if v is ... else f" = {format_value(v)}") + f": {msg}"
             if loc else msg)
            for loc, v, msg in self.issues
        )
        super().__init__(text)


# --------------------------------------------------------------------------- formatting

def format_loc(loc: tuple | list) -> str:
    """``('water', 0, 'depth')`` -> ``water[0].depth``."""
    out = ""
    for p in loc:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out


def format_value(v: Any, limit: int = 160) -> str:
    """A value as TOML-like text, shortened to ``limit`` characters."""
    text = _fmt(v)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items()) + "}"
    if isinstance(v, BaseModel):
        return _fmt(v.model_dump())
    return repr(v)


# --------------------------------------------------------------------------- base types

class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Positive = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]

#: Boundary kinds: a wall (mirror particles) or an open section (buffer particles whose
#: state comes from the Riemann invariants, MODEL.md section 7).
BoundaryKind = Literal["wall", "inflow", "outflow"]
BOUNDARY_KINDS: tuple[str, ...] = ("wall", "inflow", "outflow")

#: Names a tracer may not take (output variables and coordinates).
RESERVED_NAMES = frozenset({"h", "u", "v", "b", "eta", "x", "y", "time", "manning_n"})


def _check_range(v: tuple[float, float]) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise ValueError("expected [x_min, x_max] with x_min < x_max")
    return v


XRange = Annotated[tuple[Finite, Finite], AfterValidator(_check_range)]


def _check_name(v: str) -> str:
    if not v.isidentifier() or keyword.iskeyword(v):
        raise ValueError("a tracer name must be a valid identifier (letters, digits, _)")
    if v in RESERVED_NAMES:
        raise ValueError(
            "a tracer name must not clash with " + ", ".join(sorted(RESERVED_NAMES))
        )
    return v


TracerName = Annotated[str, AfterValidator(_check_name)]
CaseName = Annotated[str, Strict(), Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")]


class Table(_Model):
    """Piecewise-linear field: ``x`` strictly increasing (m), ``value`` at those points.
    Constant beyond the ends, but a table must cover the interval where it is used."""

    x: tuple[Finite, ...] = Field(min_length=2)
    value: tuple[Finite, ...] = Field(min_length=2)

    @model_validator(mode="after")
    def _check(self) -> "Table":
        if len(self.x) != len(self.value):
            raise SceneIssues([((), {"x": list(self.x), "value": list(self.value)},
                                f"x and value need the same length (got {len(self.x)} and "
                                f"{len(self.value)})")])
        if any(b <= a for a, b in zip(self.x, self.x[1:])):
            raise SceneIssues([(("x",), list(self.x), "must be strictly increasing")])
        return self


def _check_formula(v: str) -> str:
    _fields.check_formula(v)  # FormulaError is a ValueError: pydantic reports it
    return v


Formula = Annotated[str, Strict(), AfterValidator(_check_formula)]

_SPEC_TAGS = ("<number>", "<formula>", "<table>")


def _tagger(table_cls):
    """Discriminator of a number / formula / table spec (tables of ``table_cls``)."""
    def tag(v: Any) -> str | None:
        if isinstance(v, bool):
            return None
        if isinstance(v, (int, float)):
            return "<number>"
        if isinstance(v, str):
            return "<formula>"
        if isinstance(v, (dict, table_cls)):
            return "<table>"
        return None
    return tag


_spec_tag = _tagger(Table)


#: A spatial field: a number, a formula string in x (and y), or a table.
FieldSpec = Annotated[
    Union[
        Annotated[Finite, Tag("<number>")],
        Annotated[Formula, Tag("<formula>")],
        Annotated[Table, Tag("<table>")],
    ],
    Discriminator(
        _spec_tag,
        custom_error_type="field_spec",
        custom_error_message=(
            "Input should be a number, a formula string in x, or a table "
            "{x = [...], value = [...]}"
        ),
    ),
]


class TimeTable(_Model):
    """Piecewise-linear time series: ``t`` strictly increasing (s), ``value`` at those times."""

    t: tuple[Finite, ...] = Field(min_length=2)
    value: tuple[Finite, ...] = Field(min_length=2)

    @model_validator(mode="after")
    def _check(self) -> "TimeTable":
        if len(self.t) != len(self.value):
            raise SceneIssues([((), {"t": list(self.t), "value": list(self.value)},
                                "t and value need the same length")])
        if any(b <= a for a, b in zip(self.t, self.t[1:])):
            raise SceneIssues([(("t",), list(self.t), "must be strictly increasing")])
        return self


def _check_time_formula(v: str) -> str:
    _fields.check_time_formula(v)
    return v


_series_tag = _tagger(TimeTable)


#: A boundary value in time: a number, a formula in t, or a table {t = [...], value = [...]}.
TimeSeries = Annotated[
    Union[
        Annotated[Finite, Tag("<number>")],
        Annotated[Annotated[str, Strict(), AfterValidator(_check_time_formula)], Tag("<formula>")],
        Annotated[TimeTable, Tag("<table>")],
    ],
    Discriminator(
        _series_tag,
        custom_error_type="time_series",
        custom_error_message=("Input should be a number, a formula string in t, or a table "
                              "{t = [...], value = [...]}"),
    ),
]


class OpenBoundary(_Model):
    """What an open section imposes (MODEL.md section 7). Velocities and discharges are
    along +x. Inflow, subcritical: ``velocity`` or ``discharge`` (depth from the outgoing
    Riemann invariant); inflow, supercritical: ``depth`` too. Outflow, subcritical:
    ``depth`` (velocity from the invariant); outflow, supercritical: nothing. A choice the
    local regime cannot accept is reported once per run as a warning (see README)."""

    velocity: Optional[TimeSeries] = None
    discharge: Optional[TimeSeries] = None
    depth: Optional[TimeSeries] = None
    tracer: dict[str, TimeSeries] = {}
    buffer_layers: Annotated[int, Strict(), Field(ge=2, le=50)] = 4


class Boundaries(_Model):
    left: Optional[OpenBoundary] = None
    right: Optional[OpenBoundary] = None


# --------------------------------------------------------------------------- sections

class Domain(_Model):
    x: XRange
    left: BoundaryKind = "wall"
    right: BoundaryKind = "wall"

    @property
    def x_min(self) -> float:
        return self.x[0]

    @property
    def x_max(self) -> float:
        return self.x[1]

    @property
    def length(self) -> float:
        return self.x[1] - self.x[0]


class Bed(_Model):
    elevation: FieldSpec = 0.0
    manning_n: FieldSpec = 0.0
    dx_b: Optional[Positive] = None


class WaterRegion(_Model):
    x: XRange
    depth: Optional[FieldSpec] = None
    surface: Optional[FieldSpec] = None
    velocity: FieldSpec = 0.0

    @model_validator(mode="after")
    def _one_of(self) -> "WaterRegion":
        if (self.depth is None) == (self.surface is None):
            raise ValueError(
                "give exactly one of depth (m) or surface (free-surface level eta, m)"
            )
        return self


class TracerRegion(_Model):
    x: XRange
    value: FieldSpec


class Tracer(_Model):
    Du: NonNegative = 0.0
    background: NonNegative = 0.0
    initial: tuple[TracerRegion, ...] = ()


class Physics(_Model):
    g: Positive = 9.81
    rho_w: Positive = 1000.0


class Numerics(_Model):
    dx: Positive
    cfl: Annotated[float, Strict(), Field(gt=0, le=1, allow_inf_nan=False)] = 0.25
    dt_initial: Optional[Positive] = None
    h_factor: Positive = 1.3
    h_max_factor: Annotated[float, Strict(), Field(ge=1, allow_inf_nan=False)] = 25.0
    newton_tol: Positive = 1e-6
    artificial_viscosity: Annotated[bool, Strict()] = True
    max_steps: Annotated[int, Strict(), Field(gt=0)] = 10_000_000
    relax_time: NonNegative = 0.0
    diffusion: Literal["explicit", "rkl2"] = "explicit"


GridMethod = Literal["shepard", "sharp", "summation", "blend"]


class Output(_Model):
    times: tuple[NonNegative, ...] = ()
    grid_dx: Optional[Positive] = None
    t_end: Optional[Positive] = None
    #: per-variable grid interpolation (variable -> method); defaults: h "blend", others
    #: "shepard". "sharp": each grid point takes the value of the particle whose Lagrangian
    #: cell (the nearest particle in 1D) holds it, which keeps fronts as sharp as the particles.
    interpolation: dict[str, GridMethod] = {}

    @model_validator(mode="after")
    def _check(self) -> "Output":
        issues = []
        t = self.times
        if any(b <= a for a, b in zip(t, t[1:])):
            issues.append((("times",), list(t), "output times must be strictly increasing"))
        if self.t_end is None and not t:
            issues.append(((), ..., "give output.times or output.t_end"))
        if self.t_end is None and t and max(t) <= 0:
            issues.append((("times",), list(t), "need a time > 0 (or set output.t_end)"))
        if self.t_end is not None:
            late = [x for x in t if x > self.t_end]
            if late:
                issues.append((("times",), list(t),
                               f"output times must lie within [0, t_end = {self.t_end!r}]"))
        if issues:
            raise SceneIssues(issues)
        return self


# --------------------------------------------------------------------------- scene

_DESCRIPTIVE = ("title", "description", "references", "compare")
_SAMPLES = 1025


def _sample(a: float, b: float) -> np.ndarray:
    return np.linspace(a, b, _SAMPLES)


def _check_spec(spec: Any, loc: tuple, a: float, b: float, issues: list,
                minimum: float | None = None, what: str = "value") -> None:
    """Evaluate a field spec over [a, b]; record issues (non-finite, below minimum,
    table not covering the interval, formula errors)."""
    if spec is None:
        return
    if isinstance(spec, Table):
        if spec.x[0] > a or spec.x[-1] < b:
            issues.append((loc + ("x",), list(spec.x),
                           f"table must cover [{a!r}, {b!r}] where it is used"))
            return
    xs = _sample(a, b)
    try:
        vals = _fields.evaluate(spec, xs)
    except _fields.FormulaError as exc:
        issues.append((loc, spec, str(exc)))
        return
    bad = ~np.isfinite(vals)
    if bad.any():
        i = int(np.argmax(bad))
        issues.append((loc, spec, f"{what} must be finite over [{a!r}, {b!r}]; "
                                  f"got {vals[i]!r} at x = {xs[i]!r}"))
        return
    if minimum is not None and (vals < minimum).any():
        i = int(np.argmin(vals))
        issues.append((loc, spec, f"{what} must be >= {minimum!r} over [{a!r}, {b!r}]; "
                                  f"min {float(vals[i])!r} at x = {float(xs[i])!r}"))


def _inside(r: tuple[float, float], d: tuple[float, float]) -> bool:
    tol = 1e-12 * max(1.0, abs(d[0]), abs(d[1]))
    return r[0] >= d[0] - tol and r[1] <= d[1] + tol


def _normalise(v: Any) -> Any:
    if isinstance(v, float):
        return 0.0 if v == 0.0 else float(v)
    if isinstance(v, dict):
        return {str(k): _normalise(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_normalise(x) for x in v]
    return v


def _canon_spec(v: Any) -> Any:
    return _fields.canonical_formula(v) if isinstance(v, str) else v


class Scene(_Model):
    """One validated case: everything a run needs."""

    name: CaseName
    scenario: str = ""
    title: str = ""
    description: str = ""
    references: str = ""
    domain: Domain
    bed: Bed = Bed()
    water: tuple[WaterRegion, ...]
    tracer: dict[TracerName, Tracer] = {}
    physics: Physics = Physics()
    numerics: Numerics
    output: Output
    compare: Compare = Compare()
    boundary: Boundaries = Boundaries()

    _source: Optional[str] = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _cross_check(self) -> "Scene":
        issues: list[tuple[tuple, Any, str]] = []
        d = self.domain.x
        a, b = d
        length = self.domain.length
        dom = f"domain.x = [{a!r}, {b!r}]"
        if not self.water:
            issues.append((("water",), [], "give at least one [[case.water]] region"))
        if self.numerics.dx >= length:
            issues.append((("numerics", "dx"), self.numerics.dx,
                           f"must be smaller than the domain length {length!r} m"))
        if self.bed.dx_b is not None and self.bed.dx_b >= length:
            issues.append((("bed", "dx_b"), self.bed.dx_b,
                           f"must be smaller than the domain length {length!r} m"))
        if self.output.grid_dx is not None and self.output.grid_dx >= length:
            issues.append((("output", "grid_dx"), self.output.grid_dx,
                           f"must be smaller than the domain length {length!r} m"))
        _check_spec(self.bed.elevation, ("bed", "elevation"), a, b, issues, what="bed elevation")
        _check_spec(self.bed.manning_n, ("bed", "manning_n"), a, b, issues, minimum=0.0,
                    what="Manning n")
        for i, w in enumerate(self.water):
            loc = ("water", i)
            if not _inside(w.x, d):
                issues.append((loc + ("x",), list(w.x), f"region must lie inside {dom}"))
                continue
            _check_spec(w.depth, loc + ("depth",), *w.x, issues, minimum=0.0, what="depth")
            _check_spec(w.surface, loc + ("surface",), *w.x, issues, what="surface level")
            _check_spec(w.velocity, loc + ("velocity",), *w.x, issues, what="velocity")
        for name, tr in self.tracer.items():
            for i, r in enumerate(tr.initial):
                loc = ("tracer", name, "initial", i)
                if not _inside(r.x, d):
                    issues.append((loc + ("x",), list(r.x), f"region must lie inside {dom}"))
                    continue
                _check_spec(r.value, loc + ("value",), *r.x, issues, minimum=0.0,
                            what="concentration")
        for side in ("left", "right"):
            kind = getattr(self.domain, side)
            ob = getattr(self.boundary, side)
            loc = ("boundary", side)
            if kind == "wall":
                if ob is not None:
                    issues.append((loc, "...", f"domain.{side} is a wall: an open-boundary table "
                                   f"[case.boundary.{side}] needs domain.{side} = \"inflow\" or "
                                   f"\"outflow\""))
                continue
            if ob is None:
                issues.append((loc, None, f"domain.{side} = {kind!r} needs a [case.boundary.{side}] "
                               "table saying what it imposes"))
                continue
            if kind == "inflow":
                if ob.velocity is None and ob.discharge is None:
                    issues.append((loc, "...", "an inflow imposes velocity or discharge (and depth "
                                   "too where it is supercritical)"))
                if ob.velocity is not None and ob.discharge is not None:
                    issues.append((loc + ("discharge",), ob.discharge,
                                   "give velocity or discharge, not both"))
                missing = [k for k in self.tracer if k not in ob.tracer]
                if missing:
                    issues.append((loc + ("tracer",), dict(ob.tracer),
                                   f"an inflow needs the concentration of every tracer entering "
                                   f"(missing: {', '.join(missing)})"))
            else:
                if ob.velocity is not None or ob.discharge is not None:
                    issues.append((loc, "...", "an outflow imposes its depth (subcritical) or "
                                   "nothing (supercritical), never a velocity or discharge"))
                if ob.tracer:
                    issues.append((loc + ("tracer",), dict(ob.tracer),
                                   "an outflow takes the concentration of the water leaving"))
            unknown = [k for k in ob.tracer if k not in self.tracer]
            if unknown:
                issues.append((loc + ("tracer",), dict(ob.tracer),
                               f"unknown tracer(s) {', '.join(unknown)}"))
        if issues:
            raise SceneIssues(issues)
        return self

    # ---- resolved values -------------------------------------------------------------
    @property
    def ndim(self) -> int:
        return 1

    @property
    def t_end(self) -> float:
        """End time, s: ``output.t_end`` or else ``max(output.times)``."""
        if self.output.t_end is not None:
            return self.output.t_end
        return max(self.output.times)

    @property
    def output_times(self) -> tuple[float, ...]:
        """Times written, s: 0, every ``output.times`` and ``t_end``, sorted."""
        return tuple(sorted({0.0, *self.output.times, self.t_end}))

    @property
    def grid_dx(self) -> float:
        """Output grid spacing, m: ``output.grid_dx`` or else ``numerics.dx``."""
        return self.output.grid_dx if self.output.grid_dx is not None else self.numerics.dx

    @property
    def dx_b(self) -> float:
        """Bottom-particle spacing, m: ``bed.dx_b`` or else ``numerics.dx``."""
        return self.bed.dx_b if self.bed.dx_b is not None else self.numerics.dx

    @property
    def h0(self) -> float:
        """Initial smoothing length, m: ``numerics.h_factor * numerics.dx``."""
        return self.numerics.h_factor * self.numerics.dx

    @property
    def has_tracer(self) -> bool:
        return bool(self.tracer)

    @property
    def tracer_names(self) -> tuple[str, ...]:
        return tuple(self.tracer)

    @property
    def source(self) -> Optional[str]:
        """The scenario file this scene came from (for messages), if any."""
        return self._source

    # ---- identity --------------------------------------------------------------------
    def params(self) -> dict[str, Any]:
        """The canonical parameter dict: every value that affects a run, defaults
        resolved, formulas in a normalised spelling, floats as floats; no descriptive
        fields (title, description, references)."""
        p = self.model_dump(mode="json", exclude=set(_DESCRIPTIVE))
        p["output"]["t_end"] = self.t_end
        p["output"]["grid_dx"] = self.grid_dx
        p["bed"]["dx_b"] = self.dx_b
        for k in ("elevation", "manning_n"):
            p["bed"][k] = _canon_spec(p["bed"][k])
        for w in p["water"]:
            for k in ("depth", "surface", "velocity"):
                w[k] = _canon_spec(w[k])
        for tr in p["tracer"].values():
            for r in tr["initial"]:
                r["value"] = _canon_spec(r["value"])
        return _normalise(p)

    def canonical_json(self) -> str:
        return json.dumps(self.params(), sort_keys=True, separators=(",", ":"),
                          ensure_ascii=False, allow_nan=False)

    def key(self) -> str:
        """Run key: first 16 hex digits of sha256(canonical JSON + package version)."""
        import pipeline

        text = self.canonical_json() + "\n" + str(pipeline.__version__)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]

    def with_overrides(self, overrides: Any) -> "Scene":
        """A re-validated copy with ``overrides`` (dict or ``["KEY=VALUE", ...]``) applied;
        raises :class:`ScenarioError`."""
        from .load import _scene_with_overrides

        return _scene_with_overrides(self, overrides)


# --------------------------------------------------------------------------- sweeps

class Sweep(_Model):
    """A named family of runs: ``values`` maps a key (dotted path or bare leaf name) to
    the list of values it takes; ``product`` runs every combination, ``zip`` pairs the
    lists element by element. ``cases`` defaults to every case of the file."""

    name: CaseName
    description: str = ""
    cases: tuple[CaseName, ...] = Field(min_length=1)
    mode: Literal["product", "zip"] = "product"
    values: dict[str, Annotated[tuple[Any, ...], Field(min_length=1)]] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> "Sweep":
        if self.mode == "zip":
            lengths = {k: len(v) for k, v in self.values.items()}
            if len(set(lengths.values())) > 1:
                raise SceneIssues([(("values",), {k: list(v) for k, v in self.values.items()},
                                    "mode = \"zip\" needs lists of equal length; got "
                                    + ", ".join(f"{k}: {n}" for k, n in lengths.items()))])
        return self

    def combinations(self) -> list[dict[str, Any]]:
        """The override dicts of the runs for one case (keys as written in the file)."""
        import itertools

        keys = list(self.values)
        lists = [self.values[k] for k in keys]
        combos = zip(*lists) if self.mode == "zip" else itertools.product(*lists)
        return [dict(zip(keys, c)) for c in combos]

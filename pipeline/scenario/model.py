"""The scene model: :class:`Scene`, one fully validated case of a scenario file.

A Scene holds its parts (:mod:`pipeline.scenario.sections`), checks what needs the
whole scene (regions inside the domain, fields finite and in range where they are used,
what each open boundary imposes), resolves defaults (``t_end``, ``grid_dx``, ``dx_b``),
and gives its identity: the canonical parameters and the run key. It knows its own
schema, which the loader asks for (allowed keys, settable paths), and re-validates a
copy with overrides applied (:meth:`Scene.with_overrides`).
"""
from __future__ import annotations

import hashlib
import json
from typing import Any, Iterable, Mapping, Optional

import numpy as np
from pydantic import PrivateAttr, ValidationError, model_validator

from . import overrides as _ov
from .compare import EXACT_SOLUTIONS, Compare, compare_issues  # noqa: F401  ([case.compare])
from .boundary_checks import boundary_issues
from .errors import SceneIssues
from .messages import error_lines, raise_lines
from .resources import memory_issue
from .sections import (SECTIONS, Bed, Boundaries, CaseName, Domain, Numerics, Output, Physics,
                       Tracer, TracerName, TracerRegion, WaterRegion, _Model, inside)
from .series import SeriesT, SeriesX, Table, TimeTable
from .spill import Receptor, Release, spill_issues, spill_params
from .terrain import terrain_issues
from .walls import Wall, wall_issues

__all__ = ["Scene"]

_DESCRIPTIVE = ("title", "description", "references", "compare")
_SERIES_KEYS = {"elevation", "manning_n", "depth", "surface", "velocity", "value"}
_BOUNDARY_SERIES = {"velocity", "discharge", "depth"}


def _normalise(v: Any) -> Any:
    if isinstance(v, float):
        return 0.0 if v == 0.0 else float(v)
    if isinstance(v, dict):
        return {str(k): _normalise(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_normalise(x) for x in v]
    return v


def _check(issues: list, loc: tuple, spec: Any, a: float, b: float,
           minimum: Optional[float] = None, what: str = "value", y: Any = None) -> None:
    if spec is not None:
        issues.extend((loc + sub, v, msg)
                      for sub, v, msg in SeriesX.of(spec).problems_over(a, b, minimum, what, y))


def _canon(spec: Any) -> Any:
    return None if spec is None else SeriesX.of(spec).canonical()


#: the arrays of tables of a case, by key
_LISTS = {"water": WaterRegion, "walls": Wall, "release": Release, "receptor": Receptor}

#: ``numerics.h_factor`` in a plane unless a scene gives it (``Scene._plane_defaults``)
PLANE_H_FACTOR = 1.2
#: ``numerics.h_min_factor`` in a plane unless a scene gives it (``Scene._plane_defaults``)
PLANE_H_MIN_FACTOR = 0.6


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
    walls: tuple[Wall, ...] = ()
    release: tuple[Release, ...] = ()
    receptor: tuple[Receptor, ...] = ()

    _source: Optional[str] = PrivateAttr(default=None)

    @model_validator(mode="before")
    @classmethod
    def _plane_defaults(cls, data: Any) -> Any:
        """Defaults in a plane where the scene does not give them. ``h_factor`` 1.2 (1.3 on a
        line): the square lattice at 1.3 dx is unstable in 2D (perturbed still water grows
        to 4.9e-2 m/s in 8 s; at 1.2 it decays to 4e-6). ``h_min_factor`` 0.6 (0.2 on a
        line): water squeezed along x under a bore keeps its rows dx apart, and below
        h = dx / 2 (0.42 h0) they decouple and slide apart (the extremes matrix's 2D bore
        over h_r / h_l = 0.05: error 0.055, rms v 1.9e-2 m/s with 0.2; 0.044, 4.7e-4 with 0.6)."""
        if isinstance(data, dict):
            dom, num = data.get("domain"), data.get("numerics")
            if isinstance(dom, dict) and dom.get("y") is not None and isinstance(num, dict):
                plane = {}
                if "h_factor" not in num:
                    plane["h_factor"] = PLANE_H_FACTOR
                if "h_min_factor" not in num:
                    plane["h_min_factor"] = PLANE_H_MIN_FACTOR
                if plane:
                    data = {**data, "numerics": {**num, **plane}}
        return data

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
        too_big = memory_issue(self.domain, self.numerics.dx)
        if too_big:
            issues.append((("numerics", "dx"), self.numerics.dx, too_big))
        if self.bed.dx_b is not None and self.bed.dx_b >= length:
            issues.append((("bed", "dx_b"), self.bed.dx_b,
                           f"must be smaller than the domain length {length!r} m"))
        if self.output.grid_dx is not None and self.output.grid_dx >= length:
            issues.append((("output", "grid_dx"), self.output.grid_dx,
                           f"must be smaller than the domain length {length!r} m"))
        _check(issues, ("bed", "elevation"), self.bed.elevation, a, b, what="bed elevation",
               y=self.domain.y)
        _check(issues, ("bed", "manning_n"), self.bed.manning_n, a, b, minimum=0.0,
               what="Manning n", y=self.domain.y)
        dy = self.domain.y

        def region_y(loc, r):
            """The region's y range (the domain's when left out), or None after an issue."""
            if r.y is None:
                return dy
            if dy is None:
                issues.append((loc + ("y",), list(r.y), "a 1D scene (no domain.y) has no y "
                               "ranges: give domain.y = [y_min, y_max] for a 2D box"))
                return None
            if not inside(r.y, dy):
                issues.append((loc + ("y",), list(r.y),
                               f"region must lie inside domain.y = [{dy[0]!r}, {dy[1]!r}]"))
                return None
            return r.y

        for i, w in enumerate(self.water):
            loc = ("water", i)
            if not inside(w.x, d):
                issues.append((loc + ("x",), list(w.x), f"region must lie inside {dom}"))
                continue
            ry = region_y(loc, w)
            if dy is not None and ry is None:
                continue
            _check(issues, loc + ("depth",), w.depth, *w.x, minimum=0.0, what="depth", y=ry)
            _check(issues, loc + ("surface",), w.surface, *w.x, what="surface level", y=ry)
            _check(issues, loc + ("velocity",), w.velocity, *w.x, what="velocity", y=ry)
            _check(issues, loc + ("velocity_y",), w.velocity_y, *w.x, what="velocity", y=ry)
        for name, tr in self.tracer.items():
            for i, r in enumerate(tr.initial):
                loc = ("tracer", name, "initial", i)
                if not inside(r.x, d):
                    issues.append((loc + ("x",), list(r.x), f"region must lie inside {dom}"))
                    continue
                ry = region_y(loc, r)
                if dy is not None and ry is None:
                    continue
                _check(issues, loc + ("value",), r.value, *r.x, minimum=0.0,
                       what="concentration", y=ry)
        for side in ("left", "right"):
            issues.extend(boundary_issues(self, side))
        issues.extend(wall_issues(self.walls, self.domain) + spill_issues(self)
                      + terrain_issues(self) + compare_issues(self))
        if issues:
            raise SceneIssues(issues)
        return self

    # ---- resolved values -------------------------------------------------------------
    @property
    def ndim(self) -> int:
        """1 for a channel, 2 for a box (``domain.y`` given)."""
        return self.domain.ndim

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
    def receptor_dt(self) -> float:
        """Receptor sampling interval, s: ``output.receptor_dt`` or else ``t_end / 200``."""
        dt = self.output.receptor_dt
        return float(self.t_end) / 200.0 if dt is None else float(dt)

    @property
    def source(self) -> Optional[str]:
        """The scenario file this scene came from (for messages), if any."""
        return self._source

    # ---- identity --------------------------------------------------------------------
    def params(self) -> dict[str, Any]:
        """The canonical parameter dict: every value that affects a run, defaults
        resolved, field formulas in a normalised spelling, floats as floats; no
        descriptive fields (title, description, references, compare)."""
        p = self.model_dump(mode="json", exclude=set(_DESCRIPTIVE))
        p["output"]["t_end"] = self.t_end
        p["output"]["grid_dx"] = self.grid_dx
        p["bed"]["dx_b"] = self.dx_b
        for k in ("elevation", "manning_n"):
            p["bed"][k] = _canon(getattr(self.bed, k))
        for w, region in zip(p["water"], self.water):
            for k in ("depth", "surface", "velocity", "velocity_y"):
                w[k] = _canon(getattr(region, k))
        for tr, tracer in zip(p["tracer"].values(), self.tracer.values()):
            for r, region in zip(tr["initial"], tracer.initial):
                r["value"] = _canon(region.value)
        if not self.walls:
            # a scene without segment walls keeps the parameters (and run key) it had
            # before they existed
            p.pop("walls", None)
        spill_params(self, p)
        if self.ndim == 1:
            # the keys of 2D scenes only: a 1D scene's parameters (and run key) stay as
            # they were before the plane existed
            for k in ("y", "south", "north"):
                p["domain"].pop(k, None)
            for region in [*p["water"], *(r for tr in p["tracer"].values() for r in tr["initial"])]:
                region.pop("y", None)
                if region.get("velocity_y") == 0.0:
                    region.pop("velocity_y")
        return _normalise(p)

    def canonical_json(self) -> str:
        return json.dumps(self.params(), sort_keys=True, separators=(",", ":"),
                          ensure_ascii=False, allow_nan=False)

    def key(self) -> str:
        """Run key: first 16 hex digits of sha256(canonical JSON + package version)."""
        import pipeline

        text = self.canonical_json() + "\n" + str(pipeline.__version__)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]

    # ---- schema, for the loader and overrides ----------------------------------------
    @classmethod
    def allowed_keys(cls, parent: tuple) -> Optional[list[str]]:
        """The keys allowed under the key path ``parent`` (None where not known)."""
        p = parent
        if p == ():
            return [f for f in cls.model_fields if f not in ("scenario",)]
        if len(p) == 1 and p[0] in SECTIONS:
            return list(SECTIONS[p[0]].model_fields)
        if len(p) == 2 and p[0] in _LISTS and isinstance(p[1], int):
            return list(_LISTS[p[0]].model_fields)
        if len(p) == 3 and p[0] == "release" and p[2] == "rate":
            return list(TimeTable.model_fields)
        if len(p) == 2 and p[0] == "tracer":
            return list(Tracer.model_fields)
        if len(p) == 4 and p[0] == "tracer" and p[2] == "initial":
            return list(TracerRegion.model_fields)
        if len(p) >= 3 and p[0] == "boundary" and (p[-1] in _BOUNDARY_SERIES
                                                    or p[-2] == "tracer"):
            return list(TimeTable.model_fields)
        if p and p[-1] in _SERIES_KEYS:
            return list(Table.model_fields)
        return None

    @classmethod
    def settable_paths(cls, raw: Mapping[str, Any]) -> set[tuple]:
        """Key paths a case table may set though it does not hold them (defaults)."""
        out: set[tuple] = {(f,) for f in cls.model_fields if f not in ("name", "scenario")}
        for sec, model in SECTIONS.items():
            out.update((sec, f) for f in model.model_fields)
        water = raw.get("water")
        if isinstance(water, list):
            out.update(("water", i, "velocity") for i, w in enumerate(water)
                       if isinstance(w, dict))
        for key in ("release", "receptor"):             # [[case.release]][i].mass, ...
            items = raw.get(key) if isinstance(raw.get(key), list) else []
            out.update((key, i, f) for i, r in enumerate(items) if isinstance(r, dict)
                       for f in _LISTS[key].model_fields)
        tracers = raw.get("tracer")
        if isinstance(tracers, dict):
            for name, tr in tracers.items():
                if isinstance(tr, dict):
                    out.update(("tracer", name, f) for f in Tracer.model_fields)
        return out

    @classmethod
    def validated(cls, raw: dict, prefix: str, source: Optional[str], own: Any = None,
                  defaults: Any = None, overridden: Iterable[tuple] = ()) -> "Scene":
        """Validate a raw case table; raise :class:`ScenarioError` with one line per
        problem, each starting with ``prefix`` (see :func:`messages.error_lines`)."""
        try:
            scene = cls.model_validate(raw)
        except ValidationError as exc:
            raise_lines(error_lines(exc, prefix, cls.allowed_keys, own, defaults, overridden),
                        source)
        scene._source = source
        return scene

    def with_overrides(self, overrides: _ov.Overrides) -> "Scene":
        """A re-validated copy with ``overrides`` (dict or ``["KEY=VALUE", ...]``) applied;
        raises :class:`ScenarioError`."""
        source = self._source
        prefix = f"{source or '<scene>'}: case '{self.name}': "
        base = _ov.plain(self.model_dump(exclude_none=True))
        try:
            raw, _ = _ov.apply(base, overrides, type(self).settable_paths)
        except _ov.OverrideError as exc:
            raise_lines([f"{prefix}{exc}"], source)
        return type(self).validated(raw, prefix, source)

"""Exact solutions as registered objects: parameters, profiles, metrics and report sections.

A scene names its judge in ``[case.compare]`` (``exact = "<name>"``) and may give the
solution's parameters there (``h_left = 1.0``, ...). Each registered
:class:`ExactSolution`

* declares its parameters as a pydantic model (:attr:`ExactSolution.Params`), whose
  fields left out of ``[case.compare]`` are taken from the scene where that is
  unambiguous (:meth:`ExactSolution.from_scene`), else :class:`ParameterError` names the
  key to give;
* gives its profiles ``(h, u, C)`` at ``(x, t)`` (:meth:`ExactSolution.profiles`);
* adds its metrics to a run's record (:meth:`ExactSolution.metrics`);
* says what the report shows for it (:attr:`ExactSolution.report`, a :class:`ReportSpec`).

``get(name)`` returns the registered solution, ``names()`` lists them, ``infer(scene)``
picks one from the initial state when a scene names none.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Mapping, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, PrivateAttr, ValidationError

__all__ = ["ExactSolution", "Parameters", "ParameterError", "ReportSpec", "Table",
           "register", "get", "names", "infer", "REGISTRY", "shared_getters"]


class ParameterError(ValueError):
    """A parameter of an exact solution that is neither given nor taken from the scene."""

    def __init__(self, key: str, message: str, solution: str = ""):
        self.key = key
        where = f" (exact = {solution!r})" if solution else ""
        super().__init__(f"[case.compare] {key}{where}: {message}")


class Parameters(BaseModel):
    """Base of the parameter models: unknown keys are errors; ``None`` = from the scene."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    _scene: Any = PrivateAttr(default=None)

    @property
    def scene(self):
        """The scene the parameters were resolved against (None when built directly)."""
        return self._scene


@dataclass(frozen=True)
class Table:
    """A table of a case page: a heading, the record columns it shows and a note."""

    title: str
    columns: tuple
    note: str = ""


@dataclass(frozen=True)
class ReportSpec:
    """What the report shows for one exact solution.

    ``tables``: extra tables of the case page; ``notes``: column notes (key -> text);
    ``overlays``: record keys drawn as dotted verticals on the profile figures
    (``(key, colour)``), on every axis (``overlay_all``) or the depth axis only;
    ``zoom(params, t, record)`` -> x limits of the profile figures (None: whole channel);
    ``peers``: which entry kind of the peers' data applies (``"sweep"``: error against dx
    and wall time on the sweep pages; ``"case"``: beside the peers on the case page);
    ``sweep_quantities(applies_c)`` / ``sweep_sets(applies_c)``: the convergence
    quantities of a sweep page and the error figure's lines (label -> quantity);
    ``summary(record)``: the SUMMARY.md line of a record (after ``t`` and ``dx``);
    ``sweep_columns``: record columns the sweep page's table adds; ``self_convergence``:
    grid variables whose differences between successive resolutions the sweep page of a
    2D sweep tabulates (:func:`pipeline.compare.fields2d.successive_differences`).
    """

    tables: tuple = ()
    notes: Mapping[str, str] = field(default_factory=dict)
    overlays: tuple = ()
    overlay_all: bool = True
    zoom: Optional[Callable] = None
    peers: Optional[str] = None
    sweep_quantities: Callable = lambda applies: (["l1_h", "l2_h", "linf_h", "l1_u"]
                                                  + (["l1_c"] if applies else [])
                                                  + ["l1_h_domain_mean"])
    sweep_sets: Callable = lambda applies: ({"L1 h": "l1_h", "L1 u": "l1_u"}
                                            | ({"L1 C": "l1_c"} if applies else {}))
    summary: Optional[Callable] = None
    caption: str = ""
    sweep_columns: tuple = ()
    self_convergence: tuple = ()


class ExactSolution:
    """One exact solution. Subclasses set ``name``, ``title``, ``Params`` and ``report``
    and implement :meth:`from_scene`, :meth:`profiles` and :meth:`metrics`."""

    name: ClassVar[str] = ""
    title: ClassVar[str] = ""
    #: the scene dimensions it judges (1: a line, 2: the plane)
    dims: ClassVar[tuple] = (1,)
    #: inferred only where no other solution detects the scene (a judge of invariants)
    fallback: ClassVar[bool] = False
    Params: ClassVar[type[Parameters]] = Parameters
    report: ClassVar[ReportSpec] = ReportSpec()

    # ---- parameters
    def validate_given(self, given: Mapping[str, Any]) -> dict:
        """Check the keys and types of the parameters given in ``[case.compare]``
        (without a scene); returns them as validated. Raises ``ValueError`` naming the
        key."""
        try:
            p = self.Params.model_validate(dict(given))
        except ValidationError as exc:
            err = exc.errors()[0]
            key = ".".join(str(v) for v in err["loc"]) or "?"
            msg = ("not a parameter of this exact solution; parameters: "
                   + ", ".join(self.Params.model_fields)) if err["type"] == "extra_forbidden" \
                else err["msg"]
            raise ParameterError(key, msg, self.name) from None
        return p.model_dump(exclude_unset=True)

    def from_scene(self, scene) -> dict[str, Callable[[], Any]]:
        """Parameter name -> function of no argument giving its value from ``scene``
        (raising :class:`ParameterError` where the scene does not fix it)."""
        return {}

    def resolve(self, scene, given: Mapping[str, Any] | None = None) -> Parameters:
        """The parameters: ``given`` (``[case.compare]``), the rest from ``scene``."""
        vals = self.validate_given(given or {})
        fields = self.Params.model_fields
        for key, get_value in self.from_scene(scene).items():
            if key in fields and vals.get(key) is None:
                vals[key] = get_value()
        missing = [k for k, f in self.Params.model_fields.items()
                   if f.is_required() and vals.get(k) is None]
        if missing:
            raise ParameterError(missing[0], "not given and not taken from the scene",
                                 self.name)
        try:
            p = self.Params.model_validate(vals)
        except ValidationError as exc:      # a value the scene gave breaks a constraint
            err = exc.errors()[0]
            key = ".".join(str(v) for v in err["loc"]) or "?"
            raise ParameterError(key, f"{err['msg']} (got {err.get('input')!r}, "
                                 f"{'given' if key in (given or {}) else 'from the scene'})",
                                 self.name) from None
        p._scene = scene
        return p

    def detect(self, scene) -> bool:
        """Whether this solution is the one a scene without ``exact`` evidently asks for."""
        return False

    # ---- what it gives
    def profiles(self, p: Parameters, x, t: float, tracer: Optional[str] = None):
        """``(h, u, C)`` at ``x`` and time ``t`` (``C`` None without a tracer)."""
        raise NotImplementedError(f"{self.name}: no profiles")

    def centreline(self, p: Parameters, run, x, t: float, tracer: Optional[str] = None):
        """``(h, u, C)`` along the centre line of a 2D run at ``x`` (the figures' exact
        line): :meth:`profiles` unless the solution needs the run (its initial state)."""
        return self.profiles(p, x, t, tracer)

    def metrics(self, rec: dict, run, i: int, t: float, p: Parameters) -> None:
        """Add this solution's fields to ``rec`` for output ``i`` (time ``t``) of ``run``."""

    def describe(self) -> str:
        return self.title or self.name


REGISTRY: dict[str, ExactSolution] = {}


def register(cls):
    """Class decorator: register one instance of an :class:`ExactSolution` subclass."""
    REGISTRY[cls.name] = cls()
    return cls


#: the modules that register the shipped solutions, in the order ``infer`` tries them (the
#: special cases before the general: the top hat before any tracer profile, normal flow
#: before any steady flow), whatever order they were imported in
MODULES = ("judge_advection", "judge_dambreak", "judge_steady", "judge_sloshing", "judge_plane",
           "judge_normal", "judge_backwater", "judge_disk", "judge_invariants",
           "judge_stoker2d", "judge_reference", "judge_riemann", "judge_thacker_curved",
           "judge_oblique", "judge_profile", "judge_tide", "judge_spill")


def _load() -> None:
    """Import the modules that register the shipped solutions (idempotent)."""
    from importlib import import_module

    for m in MODULES:
        import_module(f"{__package__}.{m}")


def _in_order() -> list:
    """(name, solution) in the order of :data:`MODULES` (then of registration), any other
    registered solution after them."""
    rank = {m: k for k, m in enumerate(MODULES)}
    items = list(REGISTRY.items())
    return sorted(items, key=lambda kv: (rank.get(type(kv[1]).__module__.rsplit(".", 1)[-1],
                                                  len(MODULES)), items.index(kv)))


def names() -> tuple:
    """The registered names, in the order of :data:`MODULES` (whatever the import order)."""
    _load()
    return tuple(k for k, _ in _in_order())


def get(name: str) -> ExactSolution:
    """The registered solution ``name`` (``ValueError`` listing the names otherwise)."""
    _load()
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown exact solution {name!r}; registered: {_listing()}") from None


def _listing() -> str:
    """The registered names, those for a line first, then those for the plane."""
    line = sorted(k for k, v in REGISTRY.items() if 1 in v.dims)
    plane = sorted(k for k, v in REGISTRY.items() if 2 in v.dims)
    return ", ".join(line) + (f"; in the plane: {', '.join(plane)}" if plane else "")


def infer(scene) -> Optional[str]:
    """The first registered solution that :meth:`~ExactSolution.detect` s the scene and
    whose parameters it then resolves (a detection that cannot be judged is passed over),
    None where none does. Each solution's ``detect`` asks for the scene's own evident
    signature (a dam at rest, still water, a uniform stream with a tracer, ...); a
    ``fallback`` solution (``invariants``) is tried only after all the others."""
    _load()
    dims = getattr(scene, "ndim", 1)
    for fallback in (False, True):
        for name, sol in _in_order():
            if dims not in sol.dims or sol.fallback != fallback:
                continue
            try:
                if sol.detect(scene):
                    sol.resolve(scene)
                    return name
            except (ValueError, KeyError, TypeError, ZeroDivisionError):
                continue
    return None


def shared_getters(compute: Callable[[], Mapping[str, Any]], keys) -> dict[str, Callable[[], Any]]:
    """``{key: getter}`` for :meth:`ExactSolution.from_scene` where several parameters come
    from one reading of the scene: ``compute()`` (a mapping) runs once, at the first getter
    called, and only if one is (a parameter given in ``[case.compare]`` never calls it)."""
    cache = {}

    def getter(k):
        def get():
            if "p" not in cache:
                cache["p"] = compute()
            return cache["p"][k]
        return get

    return {k: getter(k) for k in keys}


def sample_uniform(values: np.ndarray, key: str, solution: str, what: str) -> float:
    """The one value of a field that must be uniform (else :class:`ParameterError`)."""
    v = np.asarray(values, float)
    if v.size == 0 or not np.all(np.isfinite(v)) or np.ptp(v) > 1e-12 * max(1.0, abs(v[0])):
        raise ParameterError(key, f"the scene's {what} is not uniform; give {key}", solution)
    return float(v[0])


def uniform_flow_getters(scene, solution: str) -> dict[str, Callable[[], float]]:
    """``{"u": ..., "depth": ...}``: getters of a 1D scene's uniform initial velocity and
    depth (each a :class:`ParameterError` naming the key where not uniform)."""
    from ..scenario import initial_water

    a, b = (float(v) for v in scene.domain.x)
    xs = np.linspace(a, b, 257)
    return {"u": lambda: sample_uniform(initial_water(scene, xs)[1], "u", solution,
                                        "initial velocity"),
            "depth": lambda: sample_uniform(initial_water(scene, xs)[0], "depth", solution,
                                            "initial depth")}

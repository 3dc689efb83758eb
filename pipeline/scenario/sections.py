"""The parts of a scene (pydantic v2, frozen, unknown keys forbidden) and their value types.

* :class:`Domain`       ``x`` (x_min, x_max), ``left``, ``right`` (boundary kinds), ``width``
  (1D: the channel width, m, that turns released kg into kg m-3)
* :class:`Bed`          ``elevation``, ``manning_n`` (field series), ``dx_b`` (m or None)
* :class:`WaterRegion`  ``x``, ``depth`` | ``surface``, ``velocity``
* :class:`Tracer`       ``Du``, ``background``, ``initial`` (tuple of :class:`TracerRegion`:
  ``x``, ``value``), ``decay`` (1/s), ``limit`` (kg m-3, for exceedance)
* :class:`Physics`      ``g``, ``rho_w``
* :class:`Numerics`     ``dx``, ``cfl``, ``dt_initial``, ``h_factor``, ``h_max_factor``,
  ``newton_tol``, ``artificial_viscosity``, ``max_steps``, ``relax_time``, ``diffusion``, ``split``,
  ``merge``, ``well_balanced``
* :class:`Output`       ``times``, ``grid_dx``, ``t_end``, ``interpolation``, ``receptor_dt``
* :class:`OpenBoundary` what an open section imposes (time series); :class:`Boundaries`

Field values are :data:`~pipeline.scenario.series.FieldSpec` (number, formula in x,
table), boundary values :data:`~pipeline.scenario.series.TimeSpec` (the same in t), held
as written; :class:`~pipeline.scenario.series.SeriesX` / ``SeriesT`` evaluate them.
Optional values left out are ``None``.
Each part checks itself; what needs the whole scene is checked by
:class:`~pipeline.scenario.model.Scene`.
"""
from __future__ import annotations

import keyword
from typing import Annotated, Any, Literal, Optional

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict, model_validator

from .errors import SceneIssues
from .series import FieldSpec, Finite, TimeSpec

__all__ = [
    "BoundaryKind",
    "BOUNDARY_KINDS",
    "RESERVED_NAMES",
    "SECTIONS",
    "CaseName",
    "Domain",
    "Bed",
    "WaterRegion",
    "TracerRegion",
    "Tracer",
    "Physics",
    "Numerics",
    "Output",
    "OpenBoundary",
    "Boundaries",
    "region_mask",
    "inside",
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Positive = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]

#: Boundary kinds: a wall (mirror particles) or an open section (buffer particles whose
#: state comes from the Riemann invariants, MODEL.md section 7).
BoundaryKind = Literal["wall", "inflow", "outflow"]
BOUNDARY_KINDS: tuple[str, ...] = ("wall", "inflow", "outflow")

#: Names a tracer may not take (output variables and coordinates).
RESERVED_NAMES = frozenset({"h", "u", "v", "b", "eta", "x", "y", "time", "manning_n"})


# --------------------------------------------------------------------------- regions

def _tolerance(a: float, b: float) -> float:
    return 1e-12 * max(1.0, abs(a), abs(b))


def region_mask(x_range: Any, x: Any) -> np.ndarray:
    """Boolean mask of ``x_range[0] <= x <= x_range[1]`` (inclusive, with a round-off margin)."""
    a, b = float(x_range[0]), float(x_range[1])
    tol = _tolerance(a, b)
    xa = np.asarray(x, dtype=np.float64)
    return (xa >= a - tol) & (xa <= b + tol)


def inside(r: tuple[float, float], d: tuple[float, float]) -> bool:
    """Whether the interval ``r`` lies inside ``d`` (same round-off margin as :func:`region_mask`)."""
    tol = _tolerance(*d)
    return r[0] >= d[0] - tol and r[1] <= d[1] + tol


def _check_range(v: tuple[float, float]) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise ValueError("expected [x_min, x_max] with x_min < x_max")
    return v


XRange = Annotated[tuple[Finite, Finite], AfterValidator(_check_range)]


def _check_merge_ratio(v: float) -> float:
    if 0.0 < v < 2.0:
        raise ValueError("expected 0 (never merge) or a mass ratio >= 2 (a particle merges "
                         "only into one at least this many times heavier)")
    return v


MergeRatio = Annotated[NonNegative, AfterValidator(_check_merge_ratio)]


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


# --------------------------------------------------------------------------- boundaries

class OpenBoundary(_Model):
    """What an open section imposes (MODEL.md section 7). Velocities and discharges are
    along +x. Inflow, subcritical: ``velocity`` or ``discharge`` (depth from the outgoing
    Riemann invariant); inflow, supercritical: ``depth`` too. Outflow, subcritical:
    ``depth`` (velocity from the invariant); outflow, supercritical: nothing. A choice the
    local regime cannot accept is reported once per run as a warning (see README)."""

    velocity: Optional[TimeSpec] = None
    discharge: Optional[TimeSpec] = None
    depth: Optional[TimeSpec] = None
    tracer: dict[str, TimeSpec] = {}
    buffer_layers: Annotated[int, Strict(), Field(ge=2, le=50)] = 4


class Boundaries(_Model):
    left: Optional[OpenBoundary] = None
    right: Optional[OpenBoundary] = None


# --------------------------------------------------------------------------- sections

class Domain(_Model):
    """The channel [x_min, x_max] (1D) or the box [x_min, x_max] x [y_min, y_max] (2D, when
    ``y`` is given). ``left``/``right`` are the sides at x_min/x_max (wall or open
    section), ``south``/``north`` the sides at y_min/y_max of a 2D box (walls)."""

    x: XRange
    y: Optional[XRange] = None
    left: BoundaryKind = "wall"
    right: BoundaryKind = "wall"
    south: Literal["wall"] = "wall"
    north: Literal["wall"] = "wall"
    #: 1D only: the channel width (m) that turns released kg into kg m-3 (a release of M kg
    #: adds M / width to the solute per metre of width); None: 1 m
    width: Optional[Positive] = None

    @property
    def ndim(self) -> int:
        return 1 if self.y is None else 2

    @property
    def channel_width(self) -> float:
        """The width of a 1D channel, m (``width``, default 1)."""
        return 1.0 if self.width is None else float(self.width)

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
    """Water over ``x`` (and ``y`` in 2D; the whole width when left out): ``depth`` or
    ``surface``, and the velocity (``velocity`` along x, ``velocity_y`` along y)."""

    x: XRange
    y: Optional[XRange] = None
    depth: Optional[FieldSpec] = None
    surface: Optional[FieldSpec] = None
    velocity: FieldSpec = 0.0
    velocity_y: FieldSpec = 0.0

    @model_validator(mode="after")
    def _one_of(self) -> "WaterRegion":
        if (self.depth is None) == (self.surface is None):
            raise ValueError(
                "give exactly one of depth (m) or surface (free-surface level eta, m)"
            )
        return self


class TracerRegion(_Model):
    x: XRange
    y: Optional[XRange] = None
    value: FieldSpec


class Tracer(_Model):
    Du: NonNegative = 0.0
    background: NonNegative = 0.0
    initial: tuple[TracerRegion, ...] = ()
    #: first-order decay rate, 1/s (dC/dt = -decay C)
    decay: NonNegative = 0.0
    #: threshold concentration for exceedance, kg m-3 (None: no limit)
    limit: Optional[Positive] = None


class Physics(_Model):
    g: Positive = 9.81
    rho_w: Positive = 1000.0


class Numerics(_Model):
    dx: Positive
    cfl: Annotated[float, Strict(), Field(gt=0, le=1, allow_inf_nan=False)] = 0.25
    dt_initial: Optional[Positive] = None
    h_factor: Positive = 1.3
    h_max_factor: Annotated[float, Strict(), Field(ge=1, allow_inf_nan=False)] = 25.0
    #: the smoothing length is held at or above h_min_factor h0: a particle of a thin film
    #: overrun by deep water (h = h0 rho0 / rho in 1D) would shrink its support below its
    #: neighbours' spacing and the time step with it (MODEL.md section 8, the mirror of the cap)
    h_min_factor: Annotated[float, Strict(), Field(gt=0, le=1, allow_inf_nan=False)] = 0.2
    newton_tol: Positive = 1e-6
    artificial_viscosity: Annotated[bool, Strict()] = True
    #: the pair dissipation when ``artificial_viscosity`` is true: the paper's viscosity or
    #: the Riemann-solver one of ``sph.riemann`` (limited midpoint states, issue 10)
    dissipation: Literal["artificial_viscosity", "riemann"] = "artificial_viscosity"
    max_steps: Annotated[int, Strict(), Field(gt=0)] = 10_000_000
    relax_time: NonNegative = 0.0
    diffusion: Literal["explicit", "rkl2", "chebyshev", "implicit"] = "explicit"
    #: in a plane, split a fluid particle into seven once its spacing sqrt(m / rho) exceeds
    #: ``split`` times the initial dx (Vacondio et al. 2012); 0: never. Ignored on a line.
    split: NonNegative = 1.5
    #: merge a fluid particle into a neighbour at least ``merge`` times heavier once the
    #: heavier ones hold more than half of its depth sum (thin water overrun by a bore;
    #: ``sph.merge``); 0: never
    merge: MergeRatio = 100.0
    #: the bed term: the paper's bed gradient at the particle ("point"), the bed in the
    #: pressure's pair sum, a difference of the free surface between neighbours ("surface",
    #: well-balanced over any bed), or that sum renormalised by its pair moment so a linear
    #: surface is exact too ("corrected", the default; ``sph.bed``)
    well_balanced: Literal["point", "surface", "corrected"] = "corrected"


GridMethod = Literal["shepard", "sharp", "summation", "blend"]


class Output(_Model):
    times: tuple[NonNegative, ...] = ()
    grid_dx: Optional[Positive] = None
    t_end: Optional[Positive] = None
    #: per-variable grid interpolation (variable -> method); defaults: h "blend", others
    #: "shepard". "sharp": each grid point takes the value of the particle whose Lagrangian
    #: cell (the nearest particle in 1D) holds it, which keeps fronts as sharp as the particles.
    interpolation: dict[str, GridMethod] = {}
    #: sampling interval of the receptor time series, s (None: t_end / 200)
    receptor_dt: Optional[Positive] = None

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
        if self.receptor_dt is not None and (self.t_end is not None or t) \
                and self.receptor_dt > (self.t_end if self.t_end is not None else max(t)):
            issues.append((("receptor_dt",), self.receptor_dt,
                           "must not be longer than the run (t_end)"))
        if issues:
            raise SceneIssues(issues)
        return self


#: The plain sections of a case table, by key.
SECTIONS: dict[str, type[BaseModel]] = {
    "domain": Domain,
    "bed": Bed,
    "physics": Physics,
    "numerics": Numerics,
    "output": Output,
}

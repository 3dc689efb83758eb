"""The parts of a scene (pydantic v2, frozen, unknown keys forbidden) and their value types.

* :class:`Domain`       ``x`` (x_min, x_max), ``left``, ``right`` (boundary kinds)
* :class:`Bed`          ``elevation``, ``manning_n`` (field series), ``dx_b`` (m or None)
* :class:`WaterRegion`  ``x``, ``depth`` | ``surface``, ``velocity``
* :class:`Tracer`       ``Du``, ``background``, ``initial`` (tuple of :class:`TracerRegion`:
  ``x``, ``value``)
* :class:`Physics`      ``g``, ``rho_w``
* :class:`Numerics`     ``dx``, ``cfl``, ``dt_initial``, ``h_factor``, ``h_max_factor``,
  ``newton_tol``, ``artificial_viscosity``, ``max_steps``, ``relax_time``, ``diffusion``, ``split``
* :class:`Output`       ``times``, ``grid_dx``, ``t_end``, ``interpolation``
* :class:`OpenBoundary` what an open section imposes (time series); :class:`Boundaries`
* :class:`Wall`         a wall inside a 2D box: ``polygon`` (closed, ``fluid`` outside: an
  island, or inside: a basin) or ``line`` (an open polyline: a bank, ``dry`` side)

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
    "Wall",
    "segment_problems",
    "segments_cross",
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

    @property
    def ndim(self) -> int:
        return 1 if self.y is None else 2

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
    diffusion: Literal["explicit", "rkl2", "chebyshev", "implicit"] = "explicit"
    #: in a plane, split a fluid particle into seven once its spacing sqrt(m / rho) exceeds
    #: ``split`` times the initial dx (Vacondio et al. 2012); 0: never. Ignored on a line.
    split: NonNegative = 1.5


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


# --------------------------------------------------------------------------- walls

def _orient(a, b, c) -> float:
    """Twice the signed area of the triangle a, b, c (> 0: counter-clockwise)."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def segments_cross(a, b, c, d, tol: float) -> bool:
    """Whether the closed segments ab and cd have a point in common (touching counts);
    ``tol`` is the round-off margin of the orientation tests (an area)."""
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    if abs(o1) <= tol and abs(o2) <= tol:                     # collinear: overlapping?
        u = np.subtract(b, a)
        s = [float(np.dot(np.subtract(q, a), u)) / float(np.dot(u, u)) for q in (c, d)]
        return max(s) >= -1e-12 and min(s) <= 1.0 + 1e-12
    return (o1 * o2 <= tol * max(abs(o1), abs(o2))) and (o3 * o4 <= tol * max(abs(o3), abs(o4)))


def segment_problems(pts, closed: bool) -> list[str]:
    """What is wrong with a polyline (``closed``: a polygon): zero-length segments,
    segments that cross, touch or fold back on each other. Plain numpy, O(n^2)."""
    p = np.asarray(pts, float)
    k = len(p)
    ends = [(i, (i + 1) % k) for i in range(k if closed else k - 1)]
    scale = max(1.0, float(np.abs(p).max()))
    tol = 1e-12 * scale * scale
    out = []
    for i, j in ends:
        if np.hypot(*(p[j] - p[i])) <= 1e-12 * scale:
            out.append(f"zero-length segment: vertices {i} and {j} coincide at "
                       f"[{float(p[i][0])!r}, {float(p[i][1])!r}]"
                       + (" (a polygon closes itself: do not repeat the first vertex)"
                          if closed and j == 0 else ""))
    if out:
        return out
    m = len(ends)
    for s in range(m):
        for t in range(s + 1, m):
            (a, b), (c, d) = ends[s], ends[t]
            shared = {a, b} & {c, d}
            if shared and len(shared) == 1 and m > 1:
                # neighbours share a vertex: they must not fold back onto each other
                v = shared.pop()
                u1 = p[b if a == v else a] - p[v]
                u2 = p[d if c == v else c] - p[v]
                if abs(float(u1[0] * u2[1] - u1[1] * u2[0])) <= 1e-12 * np.hypot(*u1) * np.hypot(*u2) \
                        and float(np.dot(u1, u2)) > 0.0:
                    out.append(f"segments {s} and {t} fold back onto each other at vertex {v}")
                continue
            if shared:                      # a polygon of two segments (cannot happen: >= 3)
                continue
            if segments_cross(p[a], p[b], p[c], p[d], tol):
                out.append(f"not a simple {'polygon' if closed else 'line'}: segment {s} "
                           f"(vertices {a}-{b}) and segment {t} (vertices {c}-{d}) intersect")
    return out


Point = tuple[Finite, Finite]


class Wall(_Model):
    """A wall inside a 2D box, by mirror images across its straight segments: either
    ``polygon`` (closed: the last vertex joins the first, at least 3 vertices) with the
    water ``fluid = "outside"`` (an island, an obstacle; the default) or ``"inside"`` (a
    basin), or ``line``, an open polyline (at least 2 vertices: a bank, a channel side)
    with water on one side only, ``dry = "left"`` or ``"right"`` the other (looking from
    its first vertex to its last). Vertices are ``[x, y]`` in m; no zero-length segment,
    not self-intersecting. A barrier with water on both sides is a polygon at least as
    wide as the kernel support (4 h): the pair terms see through a thinner one."""

    polygon: Optional[tuple[Point, ...]] = None
    line: Optional[tuple[Point, ...]] = None
    fluid: Optional[Literal["outside", "inside"]] = None
    dry: Optional[Literal["left", "right"]] = None

    @model_validator(mode="after")
    def _check(self) -> "Wall":
        if (self.polygon is None) == (self.line is None):
            raise ValueError("give exactly one of polygon = [[x, y], ...] (closed) or "
                             "line = [[x, y], ...] (open)")
        if self.line is not None and self.fluid is not None:
            raise SceneIssues([(("fluid",), self.fluid, "fluid (outside or inside) is for a "
                                "polygon; a line says its dry side: dry = \"left\" or "
                                "\"right\"")])
        if self.line is not None and self.dry is None:
            raise SceneIssues([(("line",), [list(q) for q in self.line],
                                "a line is a bank with water on one side: give dry = \"left\" "
                                "or \"right\" (looking from its first vertex to its last)")])
        if self.polygon is not None and self.dry is not None:
            raise SceneIssues([(("dry",), self.dry, "dry (left or right) is for a line; a "
                                "polygon says where its water is: fluid = \"outside\" or "
                                "\"inside\"")])
        key, pts = ("polygon", self.polygon) if self.polygon is not None else ("line", self.line)
        need = 3 if key == "polygon" else 2
        if len(pts) < need:
            raise SceneIssues([((key,), [list(q) for q in pts],
                                f"a {key} needs at least {need} vertices [x, y]")])
        problems = segment_problems(pts, key == "polygon")
        if problems:
            raise SceneIssues([((key,), [list(q) for q in pts], msg) for msg in problems])
        return self

    @property
    def closed(self) -> bool:
        return self.polygon is not None

    @property
    def vertices(self) -> np.ndarray:
        """The vertices, (k, 2) in m."""
        return np.asarray(self.polygon if self.polygon is not None else self.line, float)

    @property
    def fluid_side(self) -> str:
        """Where the water is: "outside" or "inside" of a polygon ("" for a line)."""
        return (self.fluid or "outside") if self.closed else ""

    def segments(self) -> np.ndarray:
        """Its segments, (m, 4): x_a, y_a, x_b, y_b (a polygon closed)."""
        v = self.vertices
        w = np.roll(v, -1, axis=0) if self.closed else v[1:]
        v = v if self.closed else v[:-1]
        return np.hstack([v, w])


#: The plain sections of a case table, by key.
SECTIONS: dict[str, type[BaseModel]] = {
    "domain": Domain,
    "bed": Bed,
    "physics": Physics,
    "numerics": Numerics,
    "output": Output,
}

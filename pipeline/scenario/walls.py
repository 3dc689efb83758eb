"""Walls inside a 2D box (``[[case.walls]]``): :class:`Wall`, a polygon (an island with
the water outside, a basin with it inside) or a line (a bank with a dry side), and the
checks of their geometry in plain numpy: at least 3 (2) vertices, no zero-length segment,
not self-intersecting (:func:`segment_problems`), inside the domain and no two crossing
(:func:`wall_issues`, asked by the scene). The solver's side is
:mod:`pipeline.simulation.walls`.
"""
from __future__ import annotations

from typing import Any, Literal, Optional

import numpy as np
from pydantic import model_validator

from .errors import SceneIssues
from .sections import _Model, inside
from .series import Finite

__all__ = ["Wall", "segment_problems", "segments_cross", "wall_issues"]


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


def _proper_cross(s, t, tol: float) -> bool:
    """Whether segments s and t (x_a, y_a, x_b, y_b) cross or overlap, more than touch at
    an end of one of them (a T-junction or a shared vertex)."""
    a, b, c, d = s[:2], s[2:], t[:2], t[2:]
    if not segments_cross(a, b, c, d, tol):
        return False

    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    o = [orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)]
    if all(abs(v) <= tol for v in o):           # collinear: overlap longer than a point?
        ux, uy = b[0] - a[0], b[1] - a[1]
        uu = ux * ux + uy * uy
        sc = sorted(((q[0] - a[0]) * ux + (q[1] - a[1]) * uy) / uu for q in (c, d))
        return min(1.0, sc[1]) - max(0.0, sc[0]) > 1e-12
    return all(abs(v) > tol for v in o)         # an end on the other segment: touching


def wall_issues(walls, domain) -> list[tuple[tuple, Any, str]]:
    """What the whole scene says against its walls (``[[case.walls]]``): they are for a
    2D box, lie inside it, and no two cross (they may touch)."""
    issues: list[tuple[tuple, Any, str]] = []
    if not walls:
        return issues
    if domain.y is None:
        return [(("walls",), ..., "walls along segments ([[case.walls]]) are for a 2D "
                 "scene: give domain.y = [y_min, y_max] (a 1D channel has walls at its "
                 "ends: domain.left / domain.right = \"wall\")")]
    (x0, x1), (y0, y1) = domain.x, domain.y
    for k, w in enumerate(walls):
        key = "polygon" if w.closed else "line"
        v = w.vertices
        out = [i for i, (x, y) in enumerate(v)
               if not (inside((x, x), (x0, x1)) and inside((y, y), (y0, y1)))]
        if out:
            issues.append((("walls", k, key), [list(map(float, q)) for q in v],
                           f"vertices {out} lie outside the domain [{x0!r}, {x1!r}] x "
                           f"[{y0!r}, {y1!r}]"))
    scale = max(1.0, abs(x0), abs(x1), abs(y0), abs(y1))
    tol = 1e-12 * scale * scale
    segs = [w.segments() for w in walls]
    for a in range(len(segs)):
        for b in range(a + 1, len(segs)):
            hit = next(((i, j) for i, s in enumerate(segs[a]) for j, t in enumerate(segs[b])
                        if _proper_cross(s, t, tol)), None)
            if hit is not None:
                w = walls[b]
                issues.append((("walls", b, "polygon" if w.closed else "line"),
                               [list(map(float, q)) for q in w.vertices],
                               f"segment {hit[1]} crosses segment {hit[0]} of walls[{a}] "
                               f"(walls may touch, not cross)"))
    return issues

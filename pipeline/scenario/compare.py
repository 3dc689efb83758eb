"""The ``[case.compare]`` table: how the report judges a run (not part of the run key: it
changes no result).

``exact`` names a registered exact solution (:mod:`pipeline.exact.registry`); the other
keys are that solution's parameters (for example ``h_left``, ``h_right``, ``x0`` of
``"stoker"``), checked here against the solution's parameter model. Parameters left out
are taken from the scene when the run is judged.
"""
from __future__ import annotations

from typing import Annotated, Any, Optional

from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from ..exact.registry import names as _names

EXACT_SOLUTIONS = _names()

NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]


class Compare(BaseModel):
    """How the report judges a run (not part of the run key: it changes no result)."""

    model_config = ConfigDict(extra="allow", frozen=True)

    exact: Optional[str] = None
    reach_margin: Optional[NonNegative] = None

    @field_validator("exact")
    @classmethod
    def _registered(cls, v):
        if v is not None and v not in EXACT_SOLUTIONS:
            raise ValueError(f"unknown exact solution {v!r}; registered: "
                             f"{', '.join(EXACT_SOLUTIONS)}")
        return v

    @model_validator(mode="after")
    def _parameters(self) -> "Compare":
        extra = dict(self.model_extra or {})
        if extra and self.exact is None:
            raise ValueError(f"{', '.join(extra)}: parameters need an exact solution "
                             "(exact = ...)")
        if self.exact is not None:
            from ..exact.registry import get

            get(self.exact).validate_given(self.given())
        return self

    def given(self) -> dict[str, Any]:
        """The exact solution's parameters given in the table (``reach_margin`` included
        where the solution has it)."""
        out = dict(self.model_extra or {})
        if self.reach_margin is not None:
            out["reach_margin"] = self.reach_margin
        return out

    def solution(self):
        """The registered :class:`~pipeline.exact.registry.ExactSolution`, or None."""
        from ..exact.registry import get

        return None if self.exact is None else get(self.exact)

    def parameters(self, scene):
        """The solution's parameters resolved against ``scene`` (None without ``exact``)."""
        sol = self.solution()
        return None if sol is None else sol.resolve(scene, self.given())


def compare_issues(scene) -> list:
    """What is wrong with a scene's ``[case.compare]`` against the scene itself: an exact
    solution that does not judge the scene's dimension (a line's on a plane scene, or the
    other way), named with the solutions that would (the scene's cross-checks)."""
    name = scene.compare.exact
    if name is None:
        return []
    from ..exact.registry import REGISTRY, get

    dims = get(name).dims
    ndim = 2 if scene.domain.y is not None else 1
    if ndim in dims:
        return []
    other = sorted(k for k, v in REGISTRY.items() if ndim in v.dims)
    what = "a line (1D)" if dims == (1,) else "the plane (2D)"
    return [(("compare", "exact"), name, f"judges scenes on {what}; this scene is "
             f"{ndim}D: {', '.join(other)} judge {ndim}D scenes")]

"""The ``[case.compare]`` table: how the report judges a run (not part of the run key: it
changes no result)."""
from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, Strict

EXACT_SOLUTIONS = ("ritter", "stoker", "lake_at_rest", "tophat", "unit_step", "bump")

NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]


class Compare(BaseModel):
    """How the report judges a run (not part of the run key: it changes no result)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    exact: Optional[Literal[EXACT_SOLUTIONS]] = None
    reach_margin: NonNegative = 20.0

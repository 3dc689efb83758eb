"""The sweep model: :class:`Sweep`, a named family of runs of a scenario file."""
from __future__ import annotations

import itertools
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from .errors import SceneIssues
from .sections import CaseName, _Model

__all__ = ["Sweep"]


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
        keys = list(self.values)
        lists = [self.values[k] for k in keys]
        combos = zip(*lists) if self.mode == "zip" else itertools.product(*lists)
        return [dict(zip(keys, c)) for c in combos]

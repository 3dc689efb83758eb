"""Analytic reference solutions (dam breaks) used by ``compare`` and the tests."""
from .dambreak import (
    G,
    ritter,
    ritter_front,
    ritter_wetted_region,
    stoker,
    stoker_contact,
    stoker_state,
    stoker_tracer,
)

__all__ = [
    "G",
    "ritter",
    "ritter_front",
    "ritter_wetted_region",
    "stoker",
    "stoker_contact",
    "stoker_state",
    "stoker_tracer",
]

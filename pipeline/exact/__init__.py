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
from .advection import half_line_slug, ogata_banks, peclet, tophat, unit_step
from .bump import (
    CHANNEL_LENGTH,
    bump_bed,
    critical_depth,
    goutal_maurel,
    goutal_maurel_jump,
    pulsed_tracer,
    travel_time,
)

__all__ += [
    "half_line_slug",
    "ogata_banks",
    "peclet",
    "tophat",
    "unit_step",
    "CHANNEL_LENGTH",
    "bump_bed",
    "critical_depth",
    "goutal_maurel",
    "goutal_maurel_jump",
    "pulsed_tracer",
    "travel_time",
]

"""CF-1.11 netCDF output: variable metadata and atomic writers (no physics).

* :mod:`pipeline.output.variables` -- every output variable's CF attributes,
  declared once (:data:`VARIABLES`, :func:`attrs_for`, :func:`tracer_attrs`).
* :mod:`pipeline.output.writer` -- :func:`write_particles` (DSG trajectory
  file, dims ``(trajectory, time)``) and :func:`write_grid` (dims
  ``(time, x)`` or ``(time, y, x)``).
* :mod:`pipeline.output.streaming` -- writers that append while a run goes:
  ``ParticleWriter`` (``(trajectory, time)`` for a fixed particle set, an indexed
  ragged array where particles enter and leave through open sections) and
  ``GridWriter``.
* :mod:`pipeline.output.reader` -- :func:`read_particles`, one reader for both
  particle layouts (an in-memory ``(trajectory, time)`` view), and
  :func:`particle_records` (one output time at a time).
* :mod:`pipeline.output.checks` -- :func:`cf_findings`, compliance-checker
  run in-process (needs the ``test`` extra).
"""
from pipeline.output.reader import particle_layout, particle_records, read_particles
from pipeline.output.variables import VARIABLES, attrs_for, is_tracer, tracer_attrs
from pipeline.output.writer import (
    FILL_VALUE,
    global_attrs,
    netcdf_attr_value,
    write_grid,
    write_particles,
)

__all__ = [
    "VARIABLES",
    "attrs_for",
    "is_tracer",
    "tracer_attrs",
    "FILL_VALUE",
    "global_attrs",
    "netcdf_attr_value",
    "write_grid",
    "write_particles",
    "particle_layout",
    "particle_records",
    "read_particles",
]

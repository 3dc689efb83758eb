"""CF metadata of every output variable, declared once.

The writers in :mod:`pipeline.output.writer` copy their attributes from here
and never spell a unit or a standard name themselves. Each entry maps a
variable name to its netCDF attributes (all strings):

* ``long_name`` always;
* ``standard_name`` only where the CF standard-name table has a fitting one;
* ``units`` in UDUNITS syntax, except where the quantity's unit cannot be
  written in UDUNITS (``manning_n``: s m-1/3 would be read as (s/m)/3), in which
  case ``units`` is omitted and ``comment`` says what it is.

Any name that is not in :data:`VARIABLES` is a tracer (``C``, ``salt``, ...)
and gets :func:`tracer_attrs`. Callers may override single attributes for a
given file (for instance particle ``mass`` is kg m-1 in a 1D channel and kg in
2D) through the writers' ``field_attrs`` argument; the registry itself is never
modified.
"""
from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

__all__ = [
    "VARIABLES",
    "TIME_UNITS",
    "TIME_CALENDAR",
    "attrs_for",
    "tracer_attrs",
    "is_tracer",
]

#: Reference of model time: model time t (seconds) is written as
#: ``t seconds since 2000-01-01``; the date is arbitrary but fixed.
TIME_UNITS = "seconds since 2000-01-01 00:00:00"
TIME_CALENDAR = "proleptic_gregorian"

_VARIABLES: dict[str, dict[str, str]] = {
    # --- coordinates -------------------------------------------------------
    "time": {
        "standard_name": "time",
        "long_name": "model time",
        "units": TIME_UNITS,
        "calendar": TIME_CALENDAR,
        "axis": "T",
        "units_metadata": "leap_seconds: none",
    },
    "x": {
        "standard_name": "projection_x_coordinate",
        "long_name": "x coordinate (along the channel in 1D)",
        "units": "m",
        "axis": "X",
    },
    "y": {
        "standard_name": "projection_y_coordinate",
        "long_name": "y coordinate",
        "units": "m",
        "axis": "Y",
    },
    "trajectory": {
        "cf_role": "trajectory_id",
        "long_name": "SPH particle identifier",
    },
    # --- indexed ragged particle files (particles enter and leave) ----------
    "trajectory_index": {
        "long_name": "row of trajectory_id (the particle) of each observation",
        "instance_dimension": "trajectory",
    },
    "output_time": {
        "standard_name": "time",
        "long_name": "output times of the run (also those at which no particle was present)",
        "units": TIME_UNITS,
        "calendar": TIME_CALENDAR,
        "units_metadata": "leap_seconds: none",
    },
    # --- hydrodynamics -----------------------------------------------------
    "h": {
        "standard_name": "sea_floor_depth_below_sea_surface",
        "long_name": "water depth",
        "units": "m",
    },
    "u": {
        "standard_name": "sea_water_x_velocity",
        "long_name": "depth-averaged x velocity",
        "units": "m s-1",
    },
    "v": {
        "standard_name": "sea_water_y_velocity",
        "long_name": "depth-averaged y velocity",
        "units": "m s-1",
    },
    "b": {
        "long_name": "bed elevation above model datum",
        "units": "m",
    },
    "eta": {
        "standard_name": "water_surface_height_above_reference_datum",
        "long_name": "free-surface elevation (h + b)",
        "units": "m",
    },
    "manning_n": {
        "long_name": "Manning roughness coefficient",
        "comment": (
            "Manning's n in s m-1/3 (SI); the units attribute is omitted "
            "because UDUNITS cannot express a fractional power of a unit."
        ),
    },
    # --- SPH particle properties ------------------------------------------
    "mass": {
        "long_name": "SPH particle mass",
        "units": "kg m-1",
        "comment": (
            "In a 1D channel a particle's mass is per metre of channel width "
            "(kg m-1); 2D files override the units to kg."
        ),
    },
    "rho": {
        "long_name": "SPH particle density (water density times depth)",
        "units": "kg m-2",
        "comment": (
            "Shallow-water SPH density rho = rho_w h: mass per unit plan area "
            "(kg m-2) in 2D and per unit length and width in 1D."
        ),
    },
    "sml": {
        "long_name": "SPH smoothing length",
        "units": "m",
    },
}

#: Read-only view of the registry: ``VARIABLES[name]`` -> attribute dict.
#: Use :func:`attrs_for` to get a copy you may modify.
VARIABLES: Mapping[str, Mapping[str, str]] = MappingProxyType(
    {k: MappingProxyType(v) for k, v in _VARIABLES.items()}
)


def is_tracer(name: str) -> bool:
    """True if ``name`` is not a declared variable, i.e. it names a tracer."""
    return name not in _VARIABLES


def tracer_attrs(name: str) -> dict[str, str]:
    """CF attributes of the depth-averaged concentration of tracer ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"tracer name must be a non-empty string, got {name!r}")
    return {
        "long_name": f"depth-averaged concentration of tracer {name}",
        "units": "kg m-3",
    }


def attrs_for(name: str) -> dict[str, str]:
    """A fresh copy of the attributes of ``name``.

    Names declared in :data:`VARIABLES` get their registry entry; every other
    name is treated as a tracer and gets :func:`tracer_attrs`.
    """
    if name in _VARIABLES:
        return dict(_VARIABLES[name])
    return tracer_attrs(name)

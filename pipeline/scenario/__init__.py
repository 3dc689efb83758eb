"""Scenarios are data: declarative TOML files under ``scenarios/`` name the scenes.

``load_scenario(path)`` reads a whole file (every case and sweep validated);
``load_scene(path, case, overrides)`` reads one case with ``--set`` style overrides;
``expand_sweep(file, name)`` lists a sweep's runs. Bad input raises one
:class:`ScenarioError` naming the file, the case, the key path, the value and what was
expected. See ``docs/scenarios.md`` for the file format.
"""
from .fields import (
    FormulaError,
    bed_elevation,
    evaluate,
    initial_tracer,
    initial_water,
    manning_n,
    region_mask,
)
from .load import (
    ScenarioFile,
    apply_overrides,
    expand_sweep,
    load_scenario,
    load_scene,
    parse_overrides,
    resolve_key,
)
from .model import (
    BOUNDARY_KINDS,
    Bed,
    Domain,
    Numerics,
    Output,
    Physics,
    ScenarioError,
    Scene,
    Sweep,
    Table,
    Tracer,
    TracerRegion,
    WaterRegion,
)

__all__ = [
    "ScenarioError",
    "Scene",
    "ScenarioFile",
    "Sweep",
    "Domain",
    "Bed",
    "WaterRegion",
    "Tracer",
    "TracerRegion",
    "Physics",
    "Numerics",
    "Output",
    "Table",
    "BOUNDARY_KINDS",
    "load_scenario",
    "load_scene",
    "expand_sweep",
    "parse_overrides",
    "apply_overrides",
    "resolve_key",
    "evaluate",
    "region_mask",
    "initial_water",
    "initial_tracer",
    "bed_elevation",
    "manning_n",
    "FormulaError",
]

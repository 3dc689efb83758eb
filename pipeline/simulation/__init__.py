"""Step loop, time step, boundaries and diagnostics of an SPH shallow-water run."""
from .errors import SimulationError
from .model import Model, build_model
from .run import RunResult, Simulation, run_scene

__all__ = ["Model", "RunResult", "Simulation", "SimulationError", "build_model", "run_scene"]

"""Step loop, time step, boundaries and diagnostics of an SPH shallow-water run."""
from .errors import SimulationError
from .model import Model, build_model
from .run import RunResult, Simulation, run_scene
from .warmup import compile_kernels

__all__ = ["compile_kernels", "Model", "RunResult", "Simulation", "SimulationError", "build_model", "run_scene"]

"""Step loop, time step, boundaries, callbacks on schedules and diagnostics of an SPH
shallow-water run (no output formats: writers are attached by ``pipeline.runner``)."""
from .errors import SimulationError
from .model import Model, build_model
from .run import Callback, Simulation
from .schedules import IterationInterval, SpecifiedTimes, TimeInterval
from .warmup import compile_kernels

__all__ = ["Callback", "compile_kernels", "IterationInterval", "Model", "Simulation",
           "SimulationError", "SpecifiedTimes", "TimeInterval", "build_model"]

"""Step loop, time step, boundaries, callbacks on schedules and diagnostics of an SPH
shallow-water run (no output formats: writers are attached by ``pipeline.runner``)."""
from .errors import SimulationError
from .model import Model, build_model
from .run import Callback, Simulation
from .schedules import IterationInterval, SpecifiedTimes, TimeInterval

__all__ = ["Callback", "IterationInterval", "Model", "Simulation",
           "SimulationError", "SpecifiedTimes", "TimeInterval", "build_model"]

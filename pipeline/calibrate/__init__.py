"""Calibration of the tracer diffusivity against station observations."""
from .fit import (
    CalibrationResult,
    calibrate,
    forward_exact,
    forward_solver,
    load_observations,
    misfit,
    observation_matrix,
    plot_misfit,
)

__all__ = [
    "CalibrationResult",
    "calibrate",
    "forward_exact",
    "forward_solver",
    "load_observations",
    "misfit",
    "observation_matrix",
    "plot_misfit",
]

"""Error norms of finished runs against the exact solutions, and convergence orders.

``run_metrics(run_dir)`` -> ``{t: flat record}``; ``metrics_table(run_dirs)`` -> one
DataFrame row per (run, time); ``fit_order``, ``convergence_table`` for resolution
studies. See :mod:`pipeline.compare.metrics` for the record fields.
"""
from .metrics import (
    FRONT_THRESHOLD,
    MIDDLE_BAND,
    convergence_table,
    dambreak_parameters,
    exact_profiles,
    fit_order,
    load_run,
    metrics_table,
    norms,
    observed_orders,
    run_metrics,
    self_convergence,
)

__all__ = [
    "FRONT_THRESHOLD",
    "MIDDLE_BAND",
    "convergence_table",
    "self_convergence",
    "dambreak_parameters",
    "exact_profiles",
    "fit_order",
    "load_run",
    "metrics_table",
    "norms",
    "observed_orders",
    "run_metrics",
]

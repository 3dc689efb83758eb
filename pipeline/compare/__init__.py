"""Finished runs judged by their scene's exact solution, and convergence orders.

``run_metrics(run_dir)`` -> ``{t: flat record}``; ``metrics_table(run_dirs)`` -> one
DataFrame row per (run, time); ``fit_order``, ``convergence_table`` for resolution
studies. Modules: :mod:`.runs` (reading a run), :mod:`.norms`, :mod:`.record` (the
fields of every record), :mod:`.judge` (the exact solution of a run and its metrics, from
:mod:`pipeline.exact.registry`), :mod:`.orders`, :mod:`.sensitivity`.
"""
from ..exact.judge_dambreak import FRONT_THRESHOLD, MIDDLE_BAND, dambreak_parameters
from .judge import judge_settings, metrics_table, run_metrics
from .norms import norms
from .orders import convergence_table, fit_order, observed_orders, self_convergence
from .runs import Run, load_run

__all__ = [
    "FRONT_THRESHOLD",
    "MIDDLE_BAND",
    "Run",
    "convergence_table",
    "self_convergence",
    "dambreak_parameters",
    "fit_order",
    "judge_settings",
    "load_run",
    "metrics_table",
    "norms",
    "observed_orders",
    "run_metrics",
]

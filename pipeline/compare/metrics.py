"""Former home of the run metrics, kept as the import path of the names it held: reading
runs (:mod:`.runs`), norms (:mod:`.norms`), judging (:mod:`.judge`; the per-solution
metrics live in the exact-solution registry, :mod:`pipeline.exact.registry`) and
convergence orders (:mod:`.orders`)."""
from ..exact.judge_dambreak import FRONT_THRESHOLD, MIDDLE_BAND, dambreak_parameters
from .judge import metrics_table, run_metrics
from .norms import crossing, norms
from .orders import convergence_table, fit_order, observed_orders, self_convergence
from .runs import Run, load_run

__all__ = ["FRONT_THRESHOLD", "MIDDLE_BAND", "Run", "load_run", "run_metrics", "metrics_table",
           "fit_order", "observed_orders", "convergence_table", "self_convergence",
           "dambreak_parameters", "norms", "crossing"]

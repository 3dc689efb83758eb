"""Parameter sweeps through dask.distributed, and their combined output.

``run_sweep(scenario_path, sweep=None, *, cases=None, overrides=None, out_dir="data/runs",
scheduler=None, n_workers=None, threads_per_worker=1, progress=None)`` runs a
``[[sweep]]`` of a scenario file (or its cases), skipping runs already complete on
disk, and returns the run table (one row per run: ``scenario case sweep key status
error wall_s run_dir`` and one column per swept key), also written to
``<out_dir>/<scenario>.<sweep or 'cases'>.runs.csv``.

``combine_runs(table, variable=None, which="grid")`` opens the finished runs' files and
combines them with the swept keys as dimensions.

Schedulers: a LocalCluster of single-threaded processes by default; an existing
scheduler with ``scheduler="tcp://..."`` or ``DASK_SCHEDULER_ADDRESS``; a batch cluster
with ``scheduler="slurm"`` (optional extra ``pipeline[jobqueue]``) or by hand::

    from dask_jobqueue import SLURMCluster
    from distributed import Client
    cluster = SLURMCluster(cores=8, processes=8, memory="16GB", walltime="02:00:00",
                           job_script_prologue=["export NUMBA_NUM_THREADS=1"])
    cluster.scale(jobs=4)
    run_sweep("scenarios/case5_dambreak.toml", "dx", scheduler=Client(cluster))

See :mod:`pipeline.sweep.dask_sweep` for the details.
"""
from .combine import combine_runs, swept_keys
from .dask_sweep import (
    TABLE_COLUMNS,
    RunSpec,
    SweepSetupError,
    plan_runs,
    run_sweep,
    runs_csv_path,
)

__all__ = ["run_sweep", "combine_runs", "plan_runs", "runs_csv_path", "swept_keys",
           "RunSpec", "SweepSetupError", "TABLE_COLUMNS"]

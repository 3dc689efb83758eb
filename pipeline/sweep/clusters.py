"""Where a sweep's runs go: a LocalCluster of one-thread worker processes (default), an
existing scheduler (an address, ``DASK_SCHEDULER_ADDRESS`` or dask's config), a batch
cluster through dask-jobqueue (``"slurm"``), or a Client or cluster object given."""
from __future__ import annotations

import contextlib
import logging
import os
from typing import Any, Optional


class SweepSetupError(RuntimeError):
    """The runs could not be sent anywhere: no dask-jobqueue, no scheduler at the
    address, a bad ``scheduler`` argument."""


def _env_int(name: str) -> Optional[int]:
    v = os.environ.get(name)
    return int(v) if v not in (None, "") else None


def _slurm_cluster(n_workers: Optional[int], threads: int):
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError as exc:
        raise SweepSetupError("scheduler='slurm' needs dask-jobqueue: "
                              "pip install 'pipeline[jobqueue]'") from exc
    import dask

    kwargs: dict[str, Any] = {}
    for key, env in (("cores", "SPH_SLURM_CORES"), ("memory", "SPH_SLURM_MEMORY"),
                     ("walltime", "SPH_SLURM_WALLTIME"), ("queue", "SPH_SLURM_QUEUE"),
                     ("account", "SPH_SLURM_ACCOUNT")):
        if os.environ.get(env):
            kwargs[key] = int(os.environ[env]) if key == "cores" else os.environ[env]
    cores = kwargs.get("cores") or dask.config.get("jobqueue.slurm.cores", None)
    if cores:
        kwargs["processes"] = max(1, int(cores) // max(1, threads))  # one run per process
    prologue = list(dask.config.get("jobqueue.slurm.job-script-prologue", None) or [])
    kwargs["job_script_prologue"] = prologue + [f"export NUMBA_NUM_THREADS={threads}"]
    cluster = SLURMCluster(**kwargs)
    cluster.scale(jobs=n_workers or _env_int("SPH_SLURM_JOBS") or 1)
    return cluster


@contextlib.contextmanager
def _client(scheduler, n_workers, threads, n_todo):
    """Yield ``(client, local)``: ``local`` when it is a LocalCluster started here."""
    import dask
    from distributed import Client

    if scheduler is None:
        scheduler = (os.environ.get("DASK_SCHEDULER_ADDRESS")
                     or dask.config.get("scheduler-address", None) or None)
    if isinstance(scheduler, Client):
        yield scheduler, False
        return
    if scheduler is not None and not isinstance(scheduler, str):
        if hasattr(scheduler, "scheduler_address"):       # a Cluster object
            with Client(scheduler) as client:
                yield client, False
            return
        raise SweepSetupError(f"scheduler must be None, an address, 'slurm', a Client or a "
                        f"cluster; got {scheduler!r}")
    if isinstance(scheduler, str) and scheduler.strip().lower() == "slurm":
        cluster = _slurm_cluster(n_workers, threads)
        try:
            with Client(cluster) as client:
                yield client, False
        finally:
            cluster.close()
        return
    if isinstance(scheduler, str) and scheduler.strip():
        try:
            client = Client(scheduler.strip())
        except OSError as exc:
            raise SweepSetupError(f"cannot reach the dask scheduler at "
                                  f"{scheduler.strip()}: {exc}") from exc
        with client:
            yield client, False
        return

    from distributed import LocalCluster

    cpus = os.cpu_count() or 1
    n = n_workers or max(1, min(n_todo, max(1, cpus // max(1, threads))))
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True,
        env={"NUMBA_NUM_THREADS": str(threads)},
        dashboard_address=":0",   # a free port (the HTTP server starts anyway)
        silence_logs=logging.ERROR,
    )
    try:
        with Client(cluster) as client:
            yield client, True
    finally:
        cluster.close()


def _dashboard_available() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True



"""Run one scene end to end: solve, write its files, return their paths and summary.

Used by the command line and by every worker of a sweep.
"""
from .output.run_files import read_summary, run_dir, write_result
from .simulation import SimulationError, run_scene


def run_to_files(scene, out_dir, progress=None, skip_existing=True):
    """Solve ``scene`` and write ``OUT/<key>/{particles,grid}.nc`` and ``run.json``.

    Returns a dict: ``skipped`` (bool) and the paths ``particles``, ``grid``, ``summary``.

    An existing completed run is not redone (``skip_existing``). A run that goes unstable
    writes what it had recorded (``*.partial.nc``), records the error in ``run.json`` and
    re-raises the SimulationError.
    """
    if skip_existing:
        done = read_summary(out_dir, scene)
        if done is not None and done.get("status") == "completed":
            d = run_dir(out_dir, scene)
            return {"skipped": True, "summary": d / "run.json",
                    **{k: d / v for k, v in done.get("files", {}).items()}}
    try:
        result = run_scene(scene, progress=progress)
    except SimulationError as err:
        if err.partial is not None:
            write_result(err.partial, out_dir, error=str(err))
        raise
    paths = write_result(result, out_dir)
    return {"skipped": False, **paths}

"""A run's files: ``OUT/<key>/particles.nc``, ``OUT/<key>/grid.nc`` (streamed while the run
goes, ``streaming``) and ``OUT/<key>/run.json``, where ``key = scene.key()`` hashes the
validated parameters and the package version. ``run.json`` is written last (atomically): a
run directory without it is unfinished. A failed or interrupted run keeps what it had
written as ``particles.partial.nc``/``grid.partial.nc``.
"""
import hashlib
import json
import os
import pathlib

TERMS_ATTR = "terms"


def run_dir(out_dir, scene):
    return pathlib.Path(out_dir) / scene.key()


def run_attrs(scene):
    """Global attributes of a run's files (``status`` and ``terms`` are added on close)."""
    return {
        "title": f"{scene.title or scene.scenario}: case {scene.name}",
        "references": scene.references or None,
        "scenario": scene.scenario,
        "case": scene.name,
        "run_key": scene.key(),
        "parameters": scene.canonical_json(),
        "comment": "h on the grid: Shepard-normalised where the kernel support is full, the SPH "
                   "depth summation where it is truncated (fronts); u, b and tracers are "
                   "Shepard-normalised; dry grid points are missing.",
    }


def write_summary(sim, out_dir, files, error=None):
    """``run.json`` of a finished (or failed) Simulation: parameters, terms, times,
    diagnostics, the status and the names of its files; returns its path."""
    scene = sim.scene
    d = run_dir(out_dir, scene)
    d.mkdir(parents=True, exist_ok=True)
    summary = {
        "key": scene.key(), "scenario": scene.scenario, "case": scene.name,
        "status": sim.status, "error": error,
        "parameters": json.loads(scene.canonical_json()), "terms": list(sim.terms),
        "compare": scene.compare.model_dump(mode="json"),
        "times": [float(t) for t in sim.times], "diagnostics": sim.diagnostics,
        "files": {k: pathlib.Path(v).name for k, v in files.items() if v is not None},
    }
    # sizes and checksums, so a later "already complete" is checked against the files
    summary["file_checks"] = {name: file_check(d / name) for name in summary["files"].values()
                              if (d / name).is_file()}
    tmp = d / "run.json.part"
    tmp.write_text(json.dumps(summary, indent=1, default=float))
    os.replace(tmp, d / "run.json")
    return d / "run.json"


def file_check(path):
    """{"bytes": size, "sha256": hex digest} of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return {"bytes": os.path.getsize(path), "sha256": h.hexdigest()}


def incomplete_reason(out_dir, scene, summary, checksum=True):
    """Why a run recorded as completed in ``summary`` is not complete on disk (a file
    missing, of another size or, with ``checksum``, content than ``run.json`` recorded),
    or None."""
    d = run_dir(out_dir, scene)
    checks = summary.get("file_checks") or {}
    for name in (summary.get("files") or {}).values():
        f = d / name
        if not f.is_file():
            return f"{f} is missing"
        want = checks.get(name)
        if want is None:
            continue                    # written before run.json recorded checks
        if os.path.getsize(f) != want.get("bytes"):
            return f"{f} has {os.path.getsize(f)} bytes, run.json recorded {want.get('bytes')}"
        if checksum and file_check(f)["sha256"] != want.get("sha256"):
            return f"{f} differs from what run.json recorded (sha256)"
    return None


def completed_summary(out_dir, scene, checksum=True):
    """The ``run.json`` of a run that completed and whose files are as it recorded them,
    else None (not run, failed, or files missing, truncated or, with ``checksum``,
    changed)."""
    try:
        summary = read_summary(out_dir, scene)
    except (OSError, ValueError):
        return None
    if not summary or summary.get("status") != "completed":
        return None
    return None if incomplete_reason(out_dir, scene, summary, checksum) else summary


class RunningElsewhere(RuntimeError):
    """Another live process holds the run directory's lock (the same run key)."""


class RunLock:
    """``OUT/<key>/run.lock`` while a process writes the run: created exclusively with its
    pid; a lock whose process is gone is taken over. Two runs of one key at once would
    write the same files."""

    def __init__(self, out_dir, scene):
        self.path = run_dir(out_dir, scene) / "run.lock"

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pid = _lock_pid(self.path)
                if pid is not None and pid != os.getpid() and _alive(pid):
                    raise RunningElsewhere(
                        f"{self.path.parent}: running elsewhere (process {pid} holds "
                        f"{self.path.name}); wait for it or remove the lock if it is stale"
                    ) from None
                self.path.unlink(missing_ok=True)       # stale: its process is gone
                continue
            with os.fdopen(fd, "w") as f:
                f.write(str(os.getpid()))
            return self
        raise RunningElsewhere(f"{self.path}: could not take the lock")

    def __exit__(self, *exc):
        self.path.unlink(missing_ok=True)
        return False


def _lock_pid(path):
    try:
        return int(pathlib.Path(path).read_text().strip())
    except (OSError, ValueError):
        return None


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_summary(out_dir, scene):
    """The ``run.json`` of a finished run, or None."""
    f = run_dir(out_dir, scene) / "run.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())

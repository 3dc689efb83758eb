"""Helpers of the benchmarks that compare this tree with a git commit: export the commit's
tree, and run two benchmark processes at once, one pinned to each of two CPUs.

Run one after the other, two trees are timed at different minutes, and on a shared machine
the speed of a core drifts by 30 % within minutes (measured 2026-12-25: the same tree's 5b
figure from 7.6e6 to 1.0e7 within one run of ``bench_dambreak.py``). Run at once, one per
CPU and then with the CPUs swapped, both see the same minutes (and each the other's load on
the shared caches and memory, so both figures are lower than alone, but their ratio holds)."""
import os
import subprocess
import tempfile


def export(ref, root, into):
    """The tree of commit ``ref`` of the repository at ``root`` in directory ``into``."""
    archive = subprocess.run(["git", "-C", root, "archive", ref], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", into], input=archive.stdout, check=True)


def trees_to_run(root, against):
    """[(label, directory)]: this tree at ``root`` and, given ``against``, that commit
    exported to a temporary directory; and that directory (a ``TemporaryDirectory`` to
    clean up, None without)."""
    trees = [("this tree", root)]
    if not against:
        return trees, None
    tmp = tempfile.TemporaryDirectory()
    export(against, root, tmp.name)
    trees.append((against, tmp.name))
    return trees, tmp


def paired_cpus():
    """Two CPUs this process may run on; SystemExit when it has fewer."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        raise SystemExit("--paired needs two CPUs; this process may use "
                         f"{len(cpus)}")
    return cpus[:2]


def run_paired(jobs, cpus):
    """Run the jobs ``[(argv, env, cwd), (argv, env, cwd)]`` at once, job k pinned to
    ``cpus[k]``; their standard outputs, in order."""
    procs = [subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda c=cpu: os.sched_setaffinity(0, {c}))
             for (argv, env, cwd), cpu in zip(jobs, cpus)]
    outs = [p.communicate() for p in procs]
    for p, (_, err) in zip(procs, outs):
        if p.returncode:
            raise RuntimeError(f"benchmark process failed ({p.returncode}):\n{err}")
    return [out for out, _ in outs]

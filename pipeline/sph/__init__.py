"""Numba kernels of the SPH shallow-water + solute model (arrays in, arrays out; no I/O).

One physical term per module, each written once for a line and a plane over the helpers of
``geometry`` (numba specialises them by the layout of the position array): ``kernels``
(cubic spline), ``neighbours`` (cell-linked list), ``density`` (summation with variable h
by Newton-Raphson), ``momentum`` (variational pressure force and artificial viscosity),
``bed`` (bed slope), ``integrate`` (leap-frog kicks and drift, Manning friction, time step),
``transport`` (solute diffusion). ``state`` declares the particle fields (units, CF
attributes) and the named tuples the kernels take. What differs per dimension lives in its
own package: ``line`` (mirror points, point sections, the bed line, the grid scatter on x).

Numba caches a compiled function under the stamp of its own source file only, so a kernel
that inlines a helper of another module (every kernel inlines ``geometry``) would load a
stale build after an edit of that module alone (seen: a segmentation fault in the density
sums). :func:`_drop_stale_caches` keeps a hash of the package's sources and removes its
numba caches when it changes, before any kernel is compiled or loaded, and those of the
kernels elsewhere that inline its helpers (``simulation.checks``).
"""
import hashlib
import pathlib

_STAMP = "sources.sha256"


#: packages outside this one whose compiled kernels inline its helpers (``simulation.checks``
#: inlines ``geometry.finite`` and ``geometry.speed``): their caches go with these
_INLINERS = ("simulation",)


def _drop_stale_caches(root=pathlib.Path(__file__).resolve().parent,
                       also=tuple(pathlib.Path(__file__).resolve().parent.parent / d
                                  for d in _INLINERS)):
    """Remove the ``*.nbi``/``*.nbc`` files under ``root`` and the directories ``also`` when
    the hash of ``root``'s ``*.py`` files differs from the one recorded with them; record
    the new one. A read-only install is left as it is."""
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    digest = h.hexdigest()
    stamp = root / "__pycache__" / _STAMP
    try:
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        for d in (root, *also):
            for pattern in ("*.nbi", "*.nbc"):
                for f in pathlib.Path(d).rglob(pattern):
                    f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{_STAMP}.{digest[:8]}.part")
        tmp.write_text(digest + "\n")
        tmp.replace(stamp)
        return True
    except OSError:
        return False


_drop_stale_caches()

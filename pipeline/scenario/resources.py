"""What a scene asks of the machine: the particle count of its lattice and an estimate of
the memory it needs, checked when the scene is validated (a ``dx`` that cannot fit is an
error on ``numerics.dx``, not a crash at run time)."""
from __future__ import annotations

import os
from typing import Optional

#: storage of one particle (state, scratch, wall ghosts, cells), measured on case 5b and
#: case 6: about 1.1 and 1.6 KB at the start; with room to grow
BYTES_PER_PARTICLE = {1: 1536, 2: 2048}
#: and per thread of numba's pool: the pair-force loop's private parts (acceleration,
#: density rate and the bed term's surface sums and pair moments, ``sph.state`` ``acc_t``,
#: ``drho_t``, ``bed_t``, ``mom_t``: 6 floats on a line, 8 in a plane), with the same room
#: to grow
BYTES_PER_PARTICLE_THREAD = {1: 96, 2: 128}


def pool_threads() -> int:
    """numba's thread pool size as numba will read it (``NUMBA_NUM_THREADS``, else the CPU
    count), without importing numba."""
    try:
        return max(1, int(os.environ["NUMBA_NUM_THREADS"]))
    except (KeyError, ValueError):
        return os.cpu_count() or 1


def physical_memory() -> Optional[int]:
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_issue(domain, dx) -> Optional[str]:
    """Why a lattice of spacing dx over the domain cannot fit in this machine's memory
    (the particle count and an estimate of its storage), or None."""
    n = float(domain.length) / float(dx)
    dim = 1
    if domain.y is not None:
        n *= float(domain.y[1] - domain.y[0]) / float(dx)
        dim = 2
    need = n * (BYTES_PER_PARTICLE[dim] + pool_threads() * BYTES_PER_PARTICLE_THREAD[dim])
    have = physical_memory()
    if have is None or need <= have:
        return None
    return (f"{n:,.0f} particles on the lattice need about {need / 2**30:,.1f} GiB, more than "
            f"this machine's {have / 2**30:,.1f} GiB of memory: choose a larger dx")

"""The particle state, declared once: every field with its units and CF attributes, apart
from the scratch arrays of a step.

``STATE`` lists what a particle *is* (position, velocity, mass, density, smoothing
length, bed, roughness, ...); ``SCRATCH`` what a step computes on the way (rates,
per-particle pair factors, fields gathered in cell order, ghost sources). Both are
structure-of-arrays: one array per field over the capacity, vectors as ``(capacity,)``
on a line and ``(capacity, 2)`` in a plane. The kernels take them as the named tuples
``ParticleState`` and ``Scratch`` (numba passes and caches a named tuple as one
argument). Writers copy ``FIELDS[name].attrs`` and never spell a unit themselves.

Particle kinds (``kind``): ``FLUID``; ``INACTIVE`` (mass 0, compacted away later);
a buffer particle of open section ``k`` has kind ``k >= 1``.
Wall ghosts sit after the active particles and have no kind of their own.
"""
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np

FLUID = 0
INACTIVE = -1


@dataclass(frozen=True)
class Field:
    """One per-particle field: name, units (UDUNITS), long name, optional CF standard
    name, dtype, whether it is a vector (one component per dimension) and whether it is
    one row per tracer or one row per thread (a parallel pair loop's private accumulators)."""

    name: str
    units: str
    long_name: str
    standard_name: str = ""
    dtype: type = np.float64
    vector: bool = False
    per_tracer: bool = False
    per_thread: bool = False
    #: a fixed number of components per particle whatever the dimension (0: none)
    components: int = 0
    initial: float = 0.0
    attrs: dict = field(default_factory=dict, compare=False)

    def cf_attrs(self):
        a = {"long_name": self.long_name}
        if self.standard_name:
            a["standard_name"] = self.standard_name
        if self.units:
            a["units"] = self.units
        a.update(self.attrs)
        return a


STATE = (
    Field("kind", "", "particle kind (0 fluid, -1 inactive, k >= 1 buffer of open section k)",
          dtype=np.int8),
    Field("ids", "", "particle id (-1 for a buffer particle that has not entered)",
          dtype=np.int64, initial=-1),
    Field("x", "m", "particle position", vector=True),
    Field("v", "m s-1", "depth-averaged velocity (components u, v)", vector=True),
    Field("m", "kg m-1", "particle mass (per metre of width on a line)"),
    Field("rho", "kg m-2", "SPH density, rho_w times the water depth"),
    Field("h", "m", "smoothing length"),
    Field("beta", "1", "grad-h correction factor", initial=1.0),
    Field("h0", "m", "reference smoothing length"),
    Field("rho0", "kg m-2", "reference density (h = h0 (rho0 / rho)^(1/d_m))"),
    Field("h_cap", "m", "cap on the smoothing length (drying fronts)"),
    Field("h_floor", "m", "floor on the smoothing length (thin water overrun by deep water)"),
    Field("reach", "m", "distance within which a wall mirrors the particle"),
    Field("capped", "", "smoothing length held at its cap or floor this step", dtype=np.bool_),
    Field("b", "m", "bed elevation at the particle"),
    Field("grad_b", "1", "bed gradient at the particle", vector=True),
    Field("nman", "s m-1/3", "Manning roughness at the particle"),
    Field("conc", "1", "tracer concentration", per_tracer=True),
)

SCRATCH = (
    Field("acc", "m s-2", "acceleration", vector=True),
    Field("drho", "kg m-2 s-1", "rate of change of density (Newton starting guess)"),
    Field("dt_i", "s", "each particle's stable time step (integrate.stable_dt)"),
    Field("dcdt", "s-1", "rate of change of concentration", per_tracer=True),
    Field("src", "", "particle a wall ghost mirrors", dtype=np.int64),
    Field("gsign", "1", "signs mapping the mirrored velocity to a ghost's", vector=True),
    Field("xs", "m", "position in cell order", vector=True),
    Field("ms", "kg m-1", "mass in cell order"),
    Field("vs", "m s-1", "velocity in cell order", vector=True),
    Field("rhos", "kg m-2", "density in cell order"),
    Field("ihs", "m-1", "1 / h in cell order"),
    Field("pcs", "m4 kg-1 s-2", "pressure factor in cell order"),
    Field("css", "m s-1", "wave speed in cell order"),
    Field("fluid_s", "", "fluid particle (not a ghost, buffer or inactive), in cell order",
          dtype=np.bool_),
    Field("acc_t", "m s-2", "each block's share of the pair accelerations, in cell order",
          vector=True, per_thread=True),
    Field("drho_t", "kg m-2 s-1", "each block's share of the pair density rates, in cell order",
          per_thread=True),
    Field("etas", "m", "free surface b + d in cell order (ghosts take their source's bed)"),
    Field("vols", "kg m-2", "volume times rho_w, m rho_w / rho, in cell order (per metre of "
          "width on a line)"),
    Field("bed_t", "m s-2", "each block's share of the surface sums A_i of the pair form of "
          "the bed, in cell order", vector=True, per_thread=True),
    Field("mom_t", "1", "each block's share of the pair moments M_i of the corrected bed "
          "form (components xx, xy, yy; one on a line), in cell order", components=3,
          per_thread=True),
    Field("slopes", "s-1", "symmetric velocity gradient of the Riemann states, in cell order "
          "(riemann.SLOPE_COMPONENTS components)", components=3),
)

FIELDS = {f.name: f for f in STATE + SCRATCH}

ParticleState = namedtuple("ParticleState", [f.name for f in STATE])
Scratch = namedtuple("Scratch", [f.name for f in SCRATCH])


def threads():
    """Rows of a per-thread field: numba's thread pool size (``NUMBA_NUM_THREADS``), the
    most threads a parallel loop can run on."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def _allocate(fields, capacity, ndim, ntracer):
    out = []
    for f in fields:
        shape = (capacity,)
        if f.vector and ndim > 1:
            shape = (capacity, ndim)
        if f.components:
            shape = (capacity, f.components)
        if f.per_tracer:
            shape = (ntracer, capacity)
        if f.per_thread:
            shape = (threads(),) + shape
        out.append(np.full(shape, f.initial, f.dtype))
    return out


def allocate_state(capacity, ndim, ntracer):
    """A ``ParticleState`` of zeros (``beta`` 1, ``ids`` -1) for ``capacity`` particles."""
    return ParticleState(*_allocate(STATE, capacity, ndim, ntracer))


def allocate_scratch(capacity, ndim, ntracer):
    """A ``Scratch`` for ``capacity`` particles."""
    return Scratch(*_allocate(SCRATCH, capacity, ndim, ntracer))


def resize(bundle, capacity, fields):
    """The same arrays with a new capacity (values kept up to the smaller of the two;
    new slots take each field's initial value)."""
    out = []
    for f, a in zip(fields, bundle):
        ax = 1 if f.per_tracer or f.per_thread else 0
        shape = list(a.shape)
        old = shape[ax]
        shape[ax] = capacity
        new = np.full(shape, f.initial, f.dtype)
        k = min(old, capacity)
        if ax == 0:
            new[:k] = a[:k]
        else:
            new[:, :k] = a[:, :k]
        out.append(new)
    return type(bundle)(*out)


def take(bundle, fields, keep):
    """Move the particles ``keep`` (indices, ascending) to the front, in place."""
    k = keep.size
    for f, a in zip(fields, bundle):
        if f.per_thread:
            continue                     # private accumulators of one pass: nothing to keep
        if f.per_tracer:
            a[:, :k] = a[:, keep]
        else:
            a[:k] = a[keep]

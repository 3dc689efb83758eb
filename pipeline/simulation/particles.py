"""The particles of a run: the declared state and scratch arrays of ``sph.state``, with
their capacity, grown and compacted in place."""
from ..sph.state import SCRATCH, STATE, allocate_scratch, allocate_state, resize, take


class Particles:
    """The particles of a run: the declared state (``sph.state.STATE``) and the scratch
    arrays of a step (``sph.state.SCRATCH``), each field readable as an attribute
    (``p.x``, ``p.rho``, ...). Active particles are ``0..n-1`` (kinds in ``sph.state``);
    wall ghosts follow in ``n..n+ng-1``."""

    def __init__(self, n, capacity, ndim, ntracer):
        self.n = n
        self.ng = 0
        self._bind(allocate_state(capacity, ndim, ntracer), allocate_scratch(capacity, ndim, ntracer))

    def _bind(self, state, scratch):
        self.state = state
        self.scratch = scratch
        self.__dict__.update(state._asdict())
        self.__dict__.update(scratch._asdict())

    @property
    def capacity(self):
        return self.state.x.shape[0]

    def resize(self, capacity):
        self._bind(resize(self.state, capacity, STATE), resize(self.scratch, capacity, SCRATCH))

    def take(self, keep):
        take(self.state, STATE, keep)
        take(self.scratch, SCRATCH, keep)
        self.n = keep.size

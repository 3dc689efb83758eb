"""Errors a run raises when it goes unstable."""


class SimulationError(RuntimeError):
    """A run that went unstable: says where (step, time, particle) and why."""

    def __init__(self, cause, step, time, particle=None, partial=None):
        where = f"step {step}, t = {time:.6g} s"
        if particle is not None:
            where += f", particle {particle}"
        super().__init__(f"simulation stopped at {where}: {cause}")
        self.cause = cause
        self.step = step
        self.time = time
        self.particle = particle
        self.partial = partial  # the Simulation that failed (its writers keep what they wrote)

    def __reduce__(self):
        # picklable across processes (dask workers); the partial result stays behind
        return (SimulationError, (self.cause, self.step, self.time, self.particle))

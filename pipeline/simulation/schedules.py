"""When a callback or an output writer acts (after Oceananigans' schedules).

A schedule is asked after every step whether it fires (``fires(sim)``); schedules in
model time also name the times the step loop must land on exactly (``stops(t_end)``), so
an output at t = 2 s is the state at 2 s, not at the step nearest it. Every schedule also
fires at the initial state (t = 0, step 0) and the last one (t_end) unless told otherwise.
"""
import math


class Schedule:
    """Base: fires at the start and at the end; subclasses add when in between."""

    at_start = True
    at_end = True

    def stops(self, t_end):
        """Model times the step loop lands on exactly (none for step-count schedules)."""
        return ()

    def fires(self, sim):
        return False


class SpecifiedTimes(Schedule):
    """At listed model times (s)."""

    def __init__(self, times):
        self.times = tuple(sorted({float(t) for t in times}))

    def stops(self, t_end):
        return tuple(t for t in self.times if 0.0 < t <= t_end)

    def fires(self, sim):
        return any(abs(sim.time - t) <= 1e-12 * max(1.0, t) for t in self.times)


class TimeInterval(Schedule):
    """Every ``interval`` seconds of model time."""

    def __init__(self, interval):
        if not interval > 0.0:
            raise ValueError(f"TimeInterval needs a positive interval, got {interval!r}")
        self.interval = float(interval)

    def stops(self, t_end):
        k = int(math.floor(t_end / self.interval + 1e-9))
        return tuple(i * self.interval for i in range(1, k + 1))

    def fires(self, sim):
        q = sim.time / self.interval
        return abs(q - round(q)) <= 1e-9 * max(1.0, q) and round(q) > 0


class IterationInterval(Schedule):
    """Every ``n`` steps."""

    per_step = True

    def __init__(self, n):
        if int(n) < 1:
            raise ValueError(f"IterationInterval needs n >= 1, got {n!r}")
        self.n = int(n)

    def fires(self, sim):
        return sim.step > 0 and sim.step % self.n == 0

"""Coalescing of light particles overrun by much heavier water (``sph.merge``): after each
step, at the positions of the step's cell list, every fluid particle whose depth sum is
held for more than half by particles ``numerics.merge`` times heavier is merged into the
heaviest-weighing of them (water, momentum and solute kept). The counterpart of splitting:
where a film of thin water is overrun by a bore, its particles join the bore instead of
being thrown off it.

The run records how many particles were merged (``diagnostics["merged_particles"]``, and
``merged_by_output``) and lists the term ``particle_merging`` once any was. A scene whose
particles cannot differ in mass by the ratio (one initial mass span below it, no open
section) has no merging at all (no cost, no term).
"""
import numpy as np

from ..sph.merge import merge_candidates, merge_overrun
from ..sph.plane.split import LAMBDA_V


class Merging:
    """Merges the overrun fluid particles of a model (``sph.merge``)."""

    def __init__(self, ratio):
        self.ratio = float(ratio)
        self.out = np.zeros(256, np.int64)
        self.count = 0

    def __call__(self, model):
        """Merge what is overrun at the positions of the last cell list (call after the
        step's update, before anything moves or compacts); returns the number merged."""
        p = model.p
        k = merge_candidates(p.n, p.kind, p.m, self.ratio, self.out)
        if k == 0:
            return 0
        if k > self.out.size:
            self.out = np.zeros(2 * k, np.int64)
            k = merge_candidates(p.n, p.kind, p.m, self.ratio, self.out)
        merged = merge_overrun(p.n, p.state, model.cells, self.ratio, self.out, k)
        if merged:
            self.count += merged
            model.n_inactive += merged
            model.compact_if_needed()
        return merged


def scene_merging(model, splitting):
    """The merging of a scene's model, or None (``numerics.merge = 0``, or masses that
    cannot differ by the ratio: the initial span, times a split daughter's share where the
    scene splits, below it, and no open section)."""
    ratio = float(getattr(model.scene.numerics, "merge", 0.0) or 0.0)
    if ratio <= 0.0:
        return None
    p = model.p
    m = p.m[: p.n][model.fluid()]
    span = float(m.max() / m.min()) if m.size and m.min() > 0 else 1.0
    if splitting is not None:
        span /= LAMBDA_V
    if not model.open and span < ratio:
        return None
    return Merging(ratio)

"""Diagnostics of a run, recorded by a callback at the output times: solute mass and
water volume, the range of each concentration, capped smoothing lengths, particles split
so far (in a plane), particle count, the open-boundary balance and its residual, and the
wall time spent so far.

    residual = M(t) - M(0) - (inflow - outflow) - diffusive exchange   (round-off when kept)
"""
import time as _time

import numpy as np


class Diagnostics:
    """Appends one value per call to each list of ``sim.diagnostics``."""

    def __init__(self):
        self._mass0 = None

    def __call__(self, sim):
        m = sim.model
        p = m.p
        n = p.n
        f = m.fluid()
        d = sim.diagnostics
        mass = m.solute_mass()
        if self._mass0 is None:
            self._mass0 = mass.copy()
        d.setdefault("solute_mass", []).append(mass.tolist())
        d.setdefault("water_volume", []).append(m.water_volume())
        d.setdefault("c_min", []).append([float(p.conc[k, :n][f].min()) for k in range(len(m.tracer_names))])
        d.setdefault("c_max", []).append([float(p.conc[k, :n][f].max()) for k in range(len(m.tracer_names))])
        held = p.capped[:n][f]
        low = p.h[:n][f] < p.h0[:n][f]
        d.setdefault("h_capped", []).append(int((held & ~low).sum()))
        d.setdefault("h_floored", []).append(int((held & low).sum()))
        if getattr(sim, "splitting", None) is not None:       # parents split so far
            d.setdefault("split_by_output", []).append(int(sim.splitting.count))
        d.setdefault("n_fluid", []).append(int(f.sum()))
        d.setdefault("wall_s_at_output", []).append(_time.perf_counter() - sim.wall0)
        if m.open:
            bal = m.open.balance()
            d.setdefault("boundary_balance", []).append(bal)
            net = sum(np.array(b["solute_in"]) - np.array(b["solute_out"]) for b in bal.values())
            resid = mass - self._mass0 - net - m.open.diffusive_exchange
            d.setdefault("solute_balance_residual", []).append(resid.tolist())

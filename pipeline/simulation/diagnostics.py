"""Diagnostics of a run, recorded by a callback at the output times: solute mass and
water volume, the range of each concentration, capped smoothing lengths, particles split
so far (in a plane), particle count, the open-boundary balance and its residual, and the
wall time spent so far (and how much of it went into writing files).

    residual = M(t) - M(0) - (inflow - outflow) - diffusive exchange
               - released + decayed                                (round-off when kept)

with releases and decay (:mod:`.releases`): ``solute_released`` and
``solute_decayed`` (kg, cumulative, per tracer) and ``solute_width`` (m); M(0) is the
solute before any release, and the residual is in the units of ``solute_mass`` (kg per
metre of width in 1D: the kg terms enter divided by the width).
"""
import time as _time

import numpy as np

from .releases import spill_of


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
        first = self._mass0 is None
        if first:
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
        if getattr(sim, "merging", None) is not None:         # particles merged so far
            d.setdefault("merged_by_output", []).append(int(sim.merging.count))
        d.setdefault("n_fluid", []).append(int(f.sum()))
        d.setdefault("wall_s_at_output", []).append(_time.perf_counter() - sim.wall0)
        d.setdefault("steps_at_output", []).append(int(sim.step))
        # of which in writing files (the writers of earlier outputs, checkpoints): the
        # difference is the solve time, what the finite-volume peers' wall_s measures
        d.setdefault("files_wall_s_at_output", []).append(float(getattr(sim, "files_wall", 0.0)))
        spill = spill_of(sim)
        if spill is not None:
            if first:                               # the solute before any release
                self._mass0 = mass - spill.released + spill.decayed
            d["solute_width"] = spill.width
            d.setdefault("solute_released", []).append((spill.released * spill.width).tolist())
            d.setdefault("solute_decayed", []).append((spill.decayed * spill.width).tolist())
        if m.open or spill is not None:
            net = 0.0
            if m.open:
                bal = m.open.balance()
                d.setdefault("boundary_balance", []).append(bal)
                net = sum(np.array(b["solute_in"]) - np.array(b["solute_out"])
                          for b in bal.values()) + m.open.diffusive_exchange
            if spill is not None:
                net = net + spill.released - spill.decayed
            resid = mass - self._mass0 - net
            d.setdefault("solute_balance_residual", []).append(resid.tolist())

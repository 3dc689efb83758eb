"""A tide into a closed basin (``tidal_basin``, a line or a channel in the plane), in linear
theory: still water of depth H over a flat frictionless bed between a wall and an open
section whose depth is imposed as H + F(t) (F(0) = 0, small against H). The linear
shallow-water equations give eta_tt = c^2 eta_xx, c = sqrt(g H); with s the distance from
the wall, the wall reflecting (+1: u = 0) and the section reflecting (-1: eta imposed),
d'Alembert's solution started from rest is

    eta(s, t) = A(t - s / c) + A(t + s / c),    A(tau) = sum_k (-1)^k F(tau - (2k + 1) L / c)

(F = 0 before t = 0; L the basin's length). It is exact for the linear equations: a
run differs from it by the wave's nonlinearity, about the level's amplitude over H.

Parameters from the scene: H (the uniform still depth), F (the section's depth series less
H), L and the wall's end. Record fields: amplitude (the largest exact |eta| over the
basin at that time), eta_err (the largest |eta_grid - eta| over the grid, m), eta_err_rel
(over the largest exact |eta| up to then), eta_wall, eta_wall_exact (m), nonlinearity (the
largest exact |eta| so far over H: the size of the error linear theory leaves), u_err (the
largest |u_grid - u|, m/s).
"""
from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from .detect import facts, spans_channel
from .judge_plane import _num, _pos
from .registry import ExactSolution, Parameters, ParameterError, ReportSpec, Table, register

__all__ = ["TidalBasin", "tidal_level"]


def tidal_level(s, t, F, L, c, g=9.81):
    """(eta, u_s) at distances ``s`` from the wall and time ``t`` (module docstring; u_s the
    velocity away from the wall, (g / c) (A(t - s / c) - A(t + s / c))); ``F`` a vectorised
    function of time, 0 before t = 0."""
    s = np.asarray(s, float)

    def A(tau):
        out = np.zeros_like(tau)
        k = 0
        while True:
            lag = tau - (2 * k + 1) * L / c
            if not np.any(lag > 0.0):
                return out
            out += (-1) ** k * np.where(lag > 0.0, F(np.maximum(lag, 0.0)), 0.0)
            k += 1

    ahead, back = A(t - s / c), A(t + s / c)
    return ahead + back, (g / c) * (ahead - back)


class TideParams(Parameters):
    depth: Optional[float] = _pos()
    x_wall: Optional[float] = _num()
    x_open: Optional[float] = _num()
    side: Optional[Literal["left", "right"]] = None
    g: Optional[float] = _pos()
    #: up to this time the error is scaled by the largest level so far (s; 0: from t = 0)
    t_from: float = Field(default=0.0, ge=0, allow_inf_nan=False)


@register
class TidalBasin(ExactSolution):
    """A tide imposed at an open section of a flat closed basin, in linear theory."""

    name = "tidal_basin"
    title = "tide into a closed basin (linear d'Alembert)"
    dims = (1, 2)
    Params = TideParams
    report = ReportSpec(
        tables=(Table("Against the linear tide (d'Alembert with the wall and the section)",
                      ("t", "dx", "amplitude", "eta_wall", "eta_wall_exact", "eta_err",
                       "eta_err_rel", "nonlinearity")),),
        summary=lambda r, f: (f"level at the wall {f(r.get('eta_wall'), '.4g')} m (linear "
                              f"{f(r.get('eta_wall_exact'), '.4g')} m); largest error "
                              f"{f(r.get('eta_err'))} m = {f(r.get('eta_err_rel'))} of the "
                              f"largest level (nonlinearity {f(r.get('nonlinearity'))})"),
        sweep_quantities=lambda applies: ["eta_err_rel", "eta_err", "u_err"],
        sweep_sets=lambda applies: {"largest level error / largest level": "eta_err_rel"})

    def from_scene(self, scene):
        def side():
            ends = (scene.domain.left, scene.domain.right)
            if sorted(ends) != ["outflow", "wall"]:
                raise ParameterError("side", "not a basin with a wall at one end and an open "
                                     "section (outflow, its depth imposed) at the other", self.name)
            return "right" if ends[1] == "outflow" else "left"

        def depth():
            f = facts(scene)
            if not (f.at_rest and f.uniform):
                raise ParameterError("depth", "the water does not start still and uniform; "
                                     "give depth", self.name)
            from ..scenario import initial_water

            return float(initial_water(scene, np.array([float(scene.domain.x[0])]),
                                       None if scene.ndim == 1 else
                                       np.array([float(scene.domain.y[0])]))[0][0])

        a, b = (float(v) for v in scene.domain.x)
        return {"side": side, "depth": depth,
                "x_wall": lambda: a if side() == "right" else b,
                "x_open": lambda: b if side() == "right" else a,
                "g": lambda: float(scene.physics.g)}

    def detect(self, scene):
        """Still uniform water over a flat frictionless bed, a wall at one end and an
        outflow with a time-varying depth at the other."""
        f = facts(scene)
        if not (f.at_rest and f.uniform and f.flat and f.frictionless and not f.walls_inside
                and not f.releases and spans_channel(scene)):
            return False
        ends = (scene.domain.left, scene.domain.right)
        if sorted(ends) != ["outflow", "wall"]:
            return False
        bnd = getattr(scene.boundary, "right" if ends[1] == "outflow" else "left")
        return bnd is not None and bnd.depth is not None and not isinstance(bnd.depth, (int, float))

    def _forcing(self, p):
        from ..scenario import SeriesT

        spec = getattr(p.scene.boundary, p.side).depth
        if spec is None:
            raise ParameterError("side", "the open section imposes no depth", self.name)
        series = SeriesT.of(spec)
        H = p.depth

        def F(t):
            t = np.asarray(t, float)
            return np.asarray(series.at(t), float) * np.ones_like(t) - H
        return F

    def resolve(self, scene, given=None):
        p = super().resolve(scene, given)
        F0 = float(self._forcing(p)(np.array([0.0]))[0])
        if abs(F0) > 1e-9 * p.depth:
            raise ParameterError("depth", f"the imposed depth at t = 0 differs from the still "
                                 f"water's by {F0:g} m (the solution starts from rest)", self.name)
        return p

    def level(self, p, x, t):
        """(eta, u along +x) at x and t."""
        L = abs(p.x_open - p.x_wall)
        c = math.sqrt(p.g * p.depth)
        eta, us = tidal_level(np.abs(np.asarray(x, float) - p.x_wall), t, self._forcing(p), L,
                              c, p.g)
        return eta, (us if p.x_open > p.x_wall else -us)

    def profiles(self, p, x, t, tracer=None):
        eta, u = self.level(p, np.asarray(x, float), t)
        return p.depth + eta, u, None

    def metrics(self, rec, run, i, t, p):
        xg = np.asarray(run.grid["x"], float)
        eta, u = self.level(p, xg, t)
        hg = np.asarray(run.grid["h"][i], float)
        ug = np.asarray(run.grid["u"][i], float)
        err = np.abs(hg - p.depth - (eta if hg.ndim == 1 else eta[None, :]))
        rec["u_err"] = float(np.nanmax(np.abs(ug - (u if ug.ndim == 1 else u[None, :]))))
        # the largest exact level over the basin so far (sampled at 64 times)
        ts = np.linspace(p.t_from, t, 64)
        top = max(float(np.max(np.abs(self.level(p, xg, tt)[0]))) for tt in ts)
        wall = int(np.argmin(np.abs(xg - p.x_wall)))
        h_wall = hg[wall] if hg.ndim == 1 else float(np.nanmean(hg[:, wall]))
        rec.update(amplitude=float(np.max(np.abs(eta))), eta_err=float(np.nanmax(err)),
                   eta_err_rel=float(np.nanmax(err) / top) if top > 0 else math.nan,
                   eta_wall=float(h_wall - p.depth), eta_wall_exact=float(eta[wall]),
                   nonlinearity=top / p.depth)

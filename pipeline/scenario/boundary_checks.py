"""Checks of a scene's open-boundary tables (``[case.boundary.left]``, ``.right``): what each
kind of section may impose, inflow directions, imposed depths above zero over the run,
tracers entering."""
from __future__ import annotations

from typing import Any

import numpy as np

from .series import SeriesT

__all__ = ["boundary_issues"]


def _over_run(scene, spec):
    """(t, values) of a time series sampled over [0, t_end] (None without output times)."""
    if spec is None or not (scene.output.times or scene.output.t_end):
        return None
    t = np.linspace(0.0, float(scene.t_end), 2001)
    return t, np.asarray(SeriesT.of(spec).at(t), float) * np.ones_like(t)


def boundary_issues(scene, side: str) -> list[tuple[tuple, Any, str]]:
    """What is wrong with the open boundary table of one side of ``scene``."""
    issues: list[tuple[tuple, Any, str]] = []
    kind = getattr(scene.domain, side)
    ob = getattr(scene.boundary, side)
    loc = ("boundary", side)
    if kind == "wall":
        if ob is not None:
            issues.append((loc, "...", f"domain.{side} is a wall: an open-boundary table "
                           f"[case.boundary.{side}] needs domain.{side} = \"inflow\" or "
                           f"\"outflow\""))
        return issues
    if ob is None:
        return [(loc, None, f"domain.{side} = {kind!r} needs a [case.boundary.{side}] "
                 "table saying what it imposes")]
    if kind == "inflow":
        if ob.velocity is None and ob.discharge is None:
            issues.append((loc, "...", "an inflow imposes velocity or discharge (and depth "
                           "too where it is supercritical)"))
        if ob.velocity is not None and ob.discharge is not None:
            issues.append((loc + ("discharge",), ob.discharge,
                           "give velocity or discharge, not both"))
        inward = 1.0 if side == "left" else -1.0      # into the domain, along +x or -x
        for key in ("velocity", "discharge"):
            spec = getattr(ob, key)
            sampled = _over_run(scene, spec)
            if sampled is None:
                continue
            t, vals = sampled[0], inward * sampled[1]
            if (vals < 0.0).any():
                k = int(np.argmin(vals))
                issues.append((loc + (key,), spec, f"an inflow at the {side} end flows "
                               f"{'+x' if side == 'left' else '-x'} (into the domain): "
                               f"{key} is {inward * vals[k]:g} at t = {t[k]:g} s"))
        missing = [k for k in scene.tracer if k not in ob.tracer]
        if missing:
            issues.append((loc + ("tracer",), dict(ob.tracer),
                           f"an inflow needs the concentration of every tracer entering "
                           f"(missing: {', '.join(missing)})"))
    else:
        if ob.velocity is not None or ob.discharge is not None:
            issues.append((loc, "...", "an outflow imposes its depth (subcritical) or "
                           "nothing (supercritical), never a velocity or discharge"))
        if ob.tracer:
            issues.append((loc + ("tracer",), dict(ob.tracer),
                           "an outflow takes the concentration of the water leaving"))
    sampled = _over_run(scene, ob.depth)
    if sampled is not None and not (sampled[1] > 0.0).all():
        t, vals = sampled
        k = int(np.argmin(vals))
        issues.append((loc + ("depth",), ob.depth, f"an imposed depth must stay above 0 m over "
                       f"the run: it is {vals[k]:g} m at t = {t[k]:g} s"))
    unknown = [k for k in ob.tracer if k not in scene.tracer]
    if unknown:
        issues.append((loc + ("tracer",), dict(ob.tracer),
                       f"unknown tracer(s) {', '.join(unknown)}"))
    return issues

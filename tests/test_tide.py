"""A tide through an outflow section: the flow there turns inwards every half period, and the
section takes water in as well as out (``OpenBoundaries._refill`` keeps its buffer's rows full
without piling particles up at slack water). A flat frictionless basin 2 km long and 2 m
deep, closed by a wall at x = 0, with the depth at x = 2 km imposed as 2 + 0.1 sin(2 pi t /
3600) m: the linear (d'Alembert) solution with the wall reflecting (+1) and the section
reflecting (-1) gives the level at the wall

    eta(0, t) = 2 sum_k (-1)^k F(t - (2k + 1) L / c),    F(t) = 0.1 sin(2 pi t / 3600) (t > 0),

c = sqrt(g H). Before the buffer was refilled, the section stopped taking water in after the
first ebb and the level at the wall stayed near -0.06 m while the tide rose (an error of
more than the whole amplitude). Bounds, relative to the largest exact level (0.2 m at the
wall on 2 m of water, so the wave's own nonlinearity is some per cent): the RMS error over
the samples 10 % (measured 6.0 %; 7.5 % since the pressure is divided by the lattice sum as
the depth is, which moved the particles' crossings of the section), and the largest 25 %:
the tidal prism is carried by whole particles, and one particle's water (dx H = 10 m^2)
entering or leaving the section travels to the wall as a pulse, not spread over the basin
(measured at 10 s sampling: 0.044 m for about 120 s, 22 % of the level; whether a sample
meets one is chance: the largest error was 14.9 % at these samples and 18.3 % at 100 s
ones before that change, 21.6 % and 21.0 % after)."""
import json
import math

import numpy as np
import pytest

from pipeline.compare import load_run
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

H, L, A, T, G = 2.0, 2000.0, 0.1, 3600.0, 9.81


def _wall_level(t):
    c = math.sqrt(G * H)
    s, k = 0.0, 0
    while t - (2 * k + 1) * L / c > 0.0:
        s += (-1) ** k * A * math.sin(2.0 * math.pi / T * (t - (2 * k + 1) * L / c))
        k += 1
    return 2.0 * s


def _scene(tmp_path, wall, times):
    """The basin with its wall on the ``wall`` side and the tide at the other end."""
    tide = "right" if wall == "left" else "left"
    (tmp_path / "tide.toml").write_text(f'''title = "tide"
description = "a tide into a closed basin through an outflow section"
[[case]]
name = "tide"
domain = {{x = [0.0, {L}], {wall} = "wall", {tide} = "outflow"}}
water = [{{x = [0.0, {L}], depth = {H}}}]
boundary.{tide} = {{depth = "{H} + {A} * sin(2 * 3.141592653589793 * t / {T})"}}
numerics.dx = 5.0
output.times = {times}
''')
    return load_scene(str(tmp_path / "tide.toml"), "tide")


def test_tide_in_and_out_of_a_closed_basin(tmp_path):
    scene = _scene(tmp_path, "left", [300.0 * k for k in range(1, 25)])
    paths = run_to_files(scene, str(tmp_path), progress=False)
    run = load_run(paths["summary"].parent)
    exact = np.array([_wall_level(t) for t in run.times])
    sph = np.array([float(run.grid["h"][i][0]) - H for i in range(len(run.times))])
    level = np.max(np.abs(exact))
    assert np.sqrt(np.mean((sph - exact) ** 2)) <= 0.1 * level, np.c_[run.times, sph, exact]
    assert np.max(np.abs(sph - exact)) <= 0.25 * level, np.c_[run.times, sph, exact]
    diag = json.loads(paths["summary"].read_text())["diagnostics"]
    vol = np.array(diag["water_volume"])
    net = np.array([b["right"]["water_in"] - b["right"]["water_out"]
                    for b in diag["boundary_balance"]])
    assert np.allclose(vol - vol[0], net, rtol=0, atol=1e-9 * vol[0])
    # the basin filled and emptied twice: its volume swung both ways
    assert (vol - vol[0]).max() > 100.0 and (vol - vol[0]).min() < -100.0


def test_tide_judged_by_its_registered_solution(tmp_path):
    """``exact = "tidal_basin"`` (inferred: still water, a wall and a tidal outflow) gives the
    same wall level as the formula above, and the run's largest error over the whole basin
    within the same bound."""
    from pipeline.compare import run_metrics
    from pipeline.exact.registry import infer

    scene = _scene(tmp_path, "right", [900.0 * k for k in range(1, 9)])   # the wall on the right
    assert infer(scene) == "tidal_basin"
    paths = run_to_files(scene, str(tmp_path), progress=False)
    recs = run_metrics(paths["summary"].parent, scene)
    for t, r in recs.items():
        assert r["exact"] == "tidal_basin"
        assert r["eta_wall_exact"] == pytest.approx(_wall_level(t), abs=1e-12)
        assert r["eta_err_rel"] <= 0.2, (t, r["eta_err_rel"])

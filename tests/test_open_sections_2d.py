"""Open sections across a 2D channel with free-slip side walls (issue 8): inflow and outflow
deliver the imposed steady uniform state for few and many rows across, sub- and
supercritical, and the per-section water accounting says what crossed.

The buffer particles of a section are mirrored across the side walls as the fluid is
(``sph.plane.walls``, ``sph.plane.segments``). Before, they were not: the fluid particles
in the corners where the section meets a wall missed those neighbours, and a subcritical
inflow imposing 1 m/s at 1 m delivered 4.9 % less (4 rows; 2.1 % with 8), a supercritical
one was off by 9e-3. On a line the same scenes keep the state to round-off.

The uniform state on the lattice (fluid, buffer particles and their images all at lattice
points) is a discrete equilibrium: kept to round-off (measured 1e-14 in 2D, 4 and 8 rows,
as in 1D); 1e-10 leaves room for the rounding of a few hundred steps and is 8 orders below
the failure. A supercritical inflow replacing a different inner state reaches the imposed
one within a transit: measured 1.5e-5 over the last 10 s of 30 (2.7e-6 on a line, the
lattice behind the front not yet regular); bound 1e-4.
"""
import math

import numpy as np
import pytest

from pipeline.scenario import Scene
from pipeline.simulation import Simulation

G = 9.81
L = 40.0


def channel(width, inflow, outflow, u_init, d0=1.0, t_end=30.0):
    return {"name": "open2d", "domain": {"x": [0.0, L], "y": [0.0, width], "left": "inflow",
                                         "right": "outflow"},
            "water": [{"x": [0.0, L], "depth": d0, "velocity": u_init}],
            "numerics": {"dx": 1.0}, "output": {"times": [t_end]},
            "boundary": {"left": inflow, "right": outflow}}


def run(scene_dict, judge_from):
    """Run to the end; the largest relative deviations of depth, velocity along and |v|
    across, over all fluid particles and every step from ``judge_from`` on."""
    sim = Simulation(Scene.model_validate(scene_dict), progress=False)
    m = sim.model
    worst = np.zeros(3)
    d0 = scene_dict["water"][0]["depth"]
    v0 = m.water_volume()
    u_imp = None

    def watch(dt, advance=sim.advance):
        advance(dt)
        if sim.time >= judge_from:
            p = m.p
            n = p.n
            f = p.kind[:n] == 0
            h = p.rho[:n][f] / m.rho_w
            u = p.v[:n, 0][f]
            worst[:] = np.maximum(worst, [np.abs(h / d0 - 1.0).max(),
                                          np.abs(u / u_imp - 1.0).max(),
                                          np.abs(p.v[:n, 1][f]).max() / u_imp])

    inflow = scene_dict["boundary"]["left"]
    u_imp = inflow.get("velocity", inflow.get("discharge", 0.0) / d0)
    sim.advance = watch
    sim.run()
    return sim, worst, v0


@pytest.fixture(params=["box", "segments"])
def walls(request, monkeypatch):
    """The side walls as the box's (``BoxWalls``) or as segments (``SegmentWalls``, what a
    scene with ``[[case.walls]]`` uses)."""
    if request.param == "segments":
        from pipeline.simulation import model, walls as w
        monkeypatch.setattr(model, "scene_walls", w.SegmentWalls)
    return request.param


@pytest.mark.parametrize("width", [4.0, 8.0])
@pytest.mark.parametrize("imposed", ["velocity", "discharge"])
def test_subcritical_inflow_delivers_the_imposed_discharge(width, imposed, walls):
    """Inflow u = 1 m/s (or q = 1 m2/s) at 1 m, outflow depth 1 m, starting from that
    state: 30 s (0.75 transits) later the whole channel is still at it, every row alike;
    the sections passed q W t (to one particle per row) and the volume is its balance."""
    u, d0 = 1.0, 1.0
    inflow = {"velocity": u} if imposed == "velocity" else {"discharge": u * d0}
    sim, worst, v0 = run(channel(width, inflow, {"depth": d0}, u), 0.0)
    assert type(sim.model.walls).__name__ == {"box": "BoxWalls", "segments": "SegmentWalls"}[walls]
    assert worst.max() < 1e-10, worst
    bal = sim.model.open.balance()
    rows = width / 1.0
    particle = d0 * 1.0 ** 2
    t = sim.time
    assert abs(bal["left"]["water_in"] - u * d0 * width * t) <= rows * particle
    assert abs(bal["right"]["water_out"] - u * d0 * width * t) <= rows * particle
    assert sim.model.water_volume() - v0 == pytest.approx(
        bal["left"]["water_in"] - bal["right"]["water_out"], abs=1e-9 * v0)


@pytest.mark.parametrize("width", [4.0, 8.0])
def test_supercritical_inflow_reaches_the_imposed_state(width):
    """Inflow Froude 2 (depth 1 m and u = 2 sqrt(g) imposed), outflow free, starting at
    0.8 of that velocity: the imposed state is carried through in one transit (40 m at
    6.3 m/s: 6.4 s) and holds over the last 10 s of 30."""
    d0 = 1.0
    u = 2.0 * math.sqrt(G * d0)
    sim, worst, _ = run(channel(width, {"velocity": u, "depth": d0}, {}, 0.8 * u), 20.0)
    assert worst.max() < 1e-4, worst
    assert not sim.model.open.balance()["left"]["warnings"]

"""Walls along straight segments and closed polygons in the plane (``[[case.walls]]``):
islands, basins, banks.

Judged by exact answers and invariants: a basin given as a polygon inside a larger box
answers as the box's own walls do (round-off); a polygon on the box sides answers as the
box flags do; a closed basin keeps every particle inside for 10,000 steps with volume
exact; in a dam break around an island no particle is ever inside the island; uniform
flow along an oblique basin is reflected by its end wall (the momentum along it
reverses, as the linear solution says it does exactly at t = L / c); still water around
an island aligned with the particle lattice stays still to round-off, like the same lake
without it; malformed walls tables give one clear message each.
"""
import numpy as np
import pytest

from pipeline.runner import run_scene
from pipeline.scenario import ScenarioError, Scene, load_scene
from pipeline.simulation import Simulation
from pipeline.simulation.walls import SegmentWalls, _inside_polygon, fluid_mask

ISLAND = [[2.0, 0.7], [2.6, 0.7], [2.6, 1.3], [2.0, 1.3]]


def _scene(**over):
    spec = {"name": "w", "domain": {"x": [0.0, 2.0], "y": [0.0, 1.0]},
            "water": [{"x": [0.0, 2.0], "surface": "0.5 + 0.2 * (x - 1.0)"}],
            "tracer": {"C": {"initial": [{"x": [0.0, 1.0], "value": 1.0}]}},
            "numerics": {"dx": 0.1}, "output": {"times": [1.0], "grid_dx": 0.05}}
    spec.update(over)
    return Scene.model_validate(spec)


def _basin_in_a_larger_box(**over):
    """The box [0, 2] x [0, 1] as a polygon (water inside) in the domain [-0.4, 2.4] x
    [-0.4, 1.4], whose own sides the water never reaches (the lattice lines of dx = 0.1
    and 0.2 m hold the polygon's sides, as the box's hold its own)."""
    return _scene(domain={"x": [-0.4, 2.4], "y": [-0.4, 1.4]},
                  water=[{"x": [0.0, 2.0], "y": [0.0, 1.0], "surface": "0.5 + 0.2 * (x - 1.0)"}],
                  walls=[{"polygon": [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
                          "fluid": "inside"}], **over)


def _step_together(sims, steps):
    for _ in range(steps):
        dt = sims[0].model.stable_dt(sims[0].cfl)
        for s in sims:
            s.advance(dt)


def _advance(sim, steps, every):
    """Step ``sim`` at its own CFL step; yield its model every ``every`` steps."""
    m = sim.model
    dt = m.stable_dt(sim.cfl)
    for step in range(1, steps + 1):
        sim.advance(dt)
        dt = m.stable_dt(sim.cfl)
        if step % every == 0:
            yield m


def test_basin_polygon_answers_as_the_box_walls():
    """The same sloshing water, walled by the box's sides or by a polygon along them inside
    a larger box: the polygon's images (disk-shaped corner reach instead of the box's
    square one; the extra box images lie beyond every kernel support) give the same
    particles to round-off (measured at h = 1.2 dx: 7e-13 m, 4e-12 m/s after 300 steps)."""
    box, basin = Simulation(_scene(), progress=False), Simulation(_basin_in_a_larger_box(),
                                                                  progress=False)
    assert isinstance(basin.model.walls, SegmentWalls)
    for s in (box, basin):
        s.model.update()
    _step_together((box, basin), 300)
    n = box.model.p.n
    assert basin.model.p.n == n
    np.testing.assert_allclose(basin.model.p.x[:n], box.model.p.x[:n], rtol=0, atol=1e-10)
    np.testing.assert_allclose(basin.model.p.v[:n], box.model.p.v[:n], rtol=0, atol=1e-9)
    np.testing.assert_allclose(basin.model.p.rho[:n], box.model.p.rho[:n], rtol=1e-10)


def test_polygon_on_the_box_sides_answers_as_the_box_flags():
    """A polygon along the box sides (the same segments as the flags, merged with them):
    the segment kernel against the box kernel, particle for particle."""
    a = Simulation(_scene(), progress=False)
    b = Simulation(_scene(walls=[{"polygon": [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
                                  "fluid": "inside"}]), progress=False)
    assert len(b.model.walls.seg) == 4 and len(b.model.walls.corners) == 4
    for s in (a, b):
        s.model.update()
    _step_together((a, b), 200)
    n = a.model.p.n
    np.testing.assert_allclose(b.model.p.x[:n], a.model.p.x[:n], rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.model.p.v[:n], a.model.p.v[:n], rtol=0, atol=1e-9)


def test_closed_basin_keeps_every_particle_for_10000_steps():
    """Sloshing in the basin polygon (dx = 0.2 m): the particle count never changes, no
    particle ever leaves the basin, volume and solute mass exact."""
    sim = Simulation(_basin_in_a_larger_box(numerics={"dx": 0.2}), progress=False)
    m = sim.model
    m.update()
    n0, v0, c0 = m.n_fluid(), m.water_volume(), m.solute_mass()
    for m in _advance(sim, 10_000, every=500):
        x = m.p.x[: m.p.n]
        assert m.n_fluid() == n0
        assert ((x >= [0.0, 0.0]) & (x <= [2.0, 1.0])).all()
        assert np.isfinite(m.p.v[: m.p.n]).all()
    assert sim.time > 5.0
    assert m.water_volume() == pytest.approx(v0, rel=1e-13)
    np.testing.assert_allclose(m.solute_mass(), c0, rtol=1e-13)


def test_basin_keeps_solute_mass_with_diffusion():
    """Du > 0 in the basin polygon: at its straight sides and right-angle (concave) corners
    each particle's images are those of the box, so the pair terms of a particle and a
    ghost cancel those of the ghost's particle and the particle's ghost, and the wall is a
    zero-flux boundary: solute mass kept to round-off. (At an island's convex corners the
    two sides split the solid and that pairing is not exact: measured -3e-4 of the mass in
    1 s for a 0.4 m island in this box at Du = 0.01 m2/s; see ``sph.plane.segments``.)"""
    tracer = {"C": {"Du": 0.01, "initial": [{"x": [0.0, 1.0], "value": 1.0}]}}
    r = run_scene(_basin_in_a_larger_box(tracer=tracer), progress=False)
    mass = np.array(r.diagnostics["solute_mass"])[:, 0]
    assert np.abs(mass / mass[0] - 1.0).max() < 1e-13
    assert mass[0] > 0 and "tracer_diffusion:C" in r.terms


@pytest.fixture(scope="module")
def island_dam_break():
    """A dam break (0.5 m deep over x <= 1.5 m, 0.3 m beyond) hitting a square island: the
    bore (about 2.2 m/s) reaches the island at 0.25 s. (A wet bed: no drying front, whose
    thinning particles would be split, so the particles are those of the start.)"""
    scene = _scene(domain={"x": [0.0, 4.0], "y": [0.0, 2.0]},
                   water=[{"x": [0.0, 1.5], "depth": 0.5}, {"x": [1.5, 4.0], "depth": 0.3}],
                   walls=[{"polygon": ISLAND}],
                   tracer={}, numerics={"dx": 0.05},
                   output={"times": [0.25, 0.5, 0.75, 1.0, 1.5, 2.0], "grid_dx": 0.05})
    return scene, run_scene(scene, progress=False)


def test_no_particle_ever_inside_the_island(island_dam_break):
    scene, r = island_dam_break
    x, y = r.particle_array("x"), r.particle_array("y")
    n0 = np.isfinite(x[:, 0]).sum()
    for k in range(x.shape[1]):
        assert np.isfinite(x[:, k]).sum() == n0
        assert not _inside_polygon(np.array(ISLAND), x[:, k], y[:, k]).any(), k
        assert 0.0 <= np.nanmin(x[:, k]) and np.nanmax(x[:, k]) <= 4.0
        assert 0.0 <= np.nanmin(y[:, k]) and np.nanmax(y[:, k]) <= 2.0
    vol = np.array(r.diagnostics["water_volume"])
    assert np.abs(vol / vol[0] - 1.0).max() < 1e-13
    # by 1 s the bore has passed the island: water above the downstream depth beyond it
    h = r.particle_array("h")
    assert (h[:, 4][x[:, 4] > 2.6] > 0.35).any() and not (h[:, 0][x[:, 0] > 2.6] > 0.35).any()


def test_island_dam_break_stays_symmetric(island_dam_break):
    """The scene is symmetric about y = 1 m and so are the images (the island and the box
    are; images on an island corner's bisector are shared, not given to one side): each
    particle and the one that started at its mirror position stay mirrored to round-off
    grown by the flow (measured: 2e-11 m at 1.5 s, 6e-10 m at 2 s)."""
    scene, r = island_dam_break
    x, y = r.particle_array("x"), r.particle_array("y")
    start = {(round(a, 9), round(b, 9)): k for k, (a, b) in enumerate(zip(x[:, 0], y[:, 0]))}
    partner = np.array([start[(round(a, 9), round(2.0 - b, 9))]
                        for a, b in zip(x[:, 0], y[:, 0])])
    for k, t in enumerate(r.times):
        assert np.abs(x[:, k] - x[partner, k]).max() < 1e-8, t
        assert np.abs(y[:, k] - (2.0 - y[partner, k])).max() < 1e-8, t


def _rotated_basin(angle, length=2.0, width=0.6, depth=0.2, speed=0.1, dx=0.05):
    """A rectangular basin (length x width) at ``angle`` to the x axis, the water inside
    moving at ``speed`` along it."""
    e = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-e[1], e[0]])
    o = np.array([0.5, 0.2])
    poly = [o, o + length * e, o + length * e + width * n, o + width * n]
    return _scene(domain={"x": [0.0, 3.0], "y": [0.0, 2.0]},
                  water=[{"x": [0.0, 3.0], "depth": depth, "velocity": speed * e[0],
                          "velocity_y": speed * e[1]}],
                  walls=[{"polygon": [[float(a), float(b)] for a, b in poly],
                          "fluid": "inside"}],
                  tracer={}, numerics={"dx": dx},
                  output={"times": [length / np.sqrt(9.81 * depth)]}), e, n, np.array(poly)


def test_oblique_end_wall_reverses_the_momentum_along_the_basin():
    """Uniform flow U along a closed basin at 30 degrees: the linear solution (u odd about
    each end wall, 2L-periodic) gives u = -U everywhere at t = L / c, so the momentum along
    the basin reverses exactly; the nonlinear waves (U / c = 0.07) and the artificial
    viscosity keep 88 % of it (measured -0.88). The momentum across it, which only the
    side walls could change, stays at 2.6 % of the initial momentum (lattice not aligned
    with the walls), and no particle leaves the basin."""
    scene, e, n, poly = _rotated_basin(np.pi / 6)
    sim = Simulation(scene, progress=False)
    m = sim.model
    assert not _inside_polygon(poly, m.p.x[: m.p.n, 0], m.p.x[: m.p.n, 1]).all() is False
    mom0 = m.p.m[: m.p.n] @ m.p.v[: m.p.n]
    sim.run()
    p = m.p
    mom = p.m[: p.n] @ p.v[: p.n]
    assert mom0 @ e > 0
    assert (mom @ e) / (mom0 @ e) < -0.7
    assert abs(mom @ n) < 0.05 * abs(mom0 @ e)
    assert _inside_polygon(poly, p.x[: p.n, 0], p.x[: p.n, 1]).all()


def test_no_particle_gets_behind_an_oblique_bank():
    """Sloshing water in the box with a bank cutting its north-west corner at 26 degrees
    (a line, dry on its left): no water starts behind it and none gets there over 2 s
    (the images alone hold it: no reflection by the safety net, measured); volume exact."""
    bank = [[0.0, 0.63], [0.77, 1.0]]
    scene = _scene(walls=[{"line": bank, "dry": "left"}], tracer={},
                   output={"times": [0.5, 1.0, 1.5, 2.0]})
    r = run_scene(scene, progress=False)
    x, y = r.particle_array("x"), r.particle_array("y")
    behind = (x < 0.77) & (y > 0.63 + (0.37 / 0.77) * x)
    assert np.isfinite(x[:, 0]).all() and not behind.any()
    vol = np.array(r.diagnostics["water_volume"])
    assert np.abs(vol / vol[0] - 1.0).max() < 1e-13


def _lake(walls):
    return _scene(domain={"x": [0.0, 2.0], "y": [0.0, 1.0]},
                  water=[{"x": [0.0, 2.0], "depth": 0.5}], walls=walls, tracer={},
                  output={"times": [1.0]})


def test_still_lake_around_an_island_stays_still():
    """Still water around a square island whose sides lie on lattice lines: each
    particle's images are lattice points, each counted once (the corner images split along
    the bisectors), so every particle sees a full lattice and the forces cancel as in the
    same lake without the island, to round-off: max |v| < 1e-12 m/s for both over 1 s
    (200 steps); depth 0.5 m to 1e-12."""
    speeds = []
    for walls in ([], [{"polygon": [[0.8, 0.3], [1.2, 0.3], [1.2, 0.7], [0.8, 0.7]]}]):
        r = run_scene(_lake(walls), progress=False)
        speeds.append(np.nanmax(np.hypot(r.particle_array("u"), r.particle_array("v"))))
        np.testing.assert_allclose(r.particle_array("h")[:, -1][np.isfinite(
            r.particle_array("h")[:, -1])], 0.5, rtol=1e-12)
    assert speeds[0] < 1e-12 and speeds[1] < 1e-12, speeds


def test_fluid_mask_and_ghost_bound():
    """No water starts inside an island or behind a bank (the line's dry side); the
    segments are the box sides split where the bank's ends touch them, the island's and
    the bank's; no particle has more images than ``ghosts_per_particle``."""
    scene = _lake([{"polygon": [[0.8, 0.3], [1.2, 0.3], [1.2, 0.7], [0.8, 0.7]]},
                   {"line": [[0.0, 0.88], [0.5, 1.0]], "dry": "left"}])
    x, y = np.meshgrid(np.linspace(0.05, 1.95, 20), np.linspace(0.05, 0.95, 10))
    island = (x > 0.8) & (x < 1.2) & (y > 0.3) & (y < 0.7)
    behind = (x < 0.5) & (y > 0.88 + 0.24 * x)
    np.testing.assert_array_equal(fluid_mask(scene, x, y), ~island & ~behind)
    w = SegmentWalls(scene)
    assert len(w.seg) == 4 + 2 + 4 + 1
    sim = Simulation(scene, progress=False)
    m = sim.model
    px, py = m.p.x[: m.p.n, 0], m.p.x[: m.p.n, 1]
    assert m.p.n == (~island & ~behind).sum()
    assert not (((px > 0.8) & (px < 1.2) & (py > 0.3) & (py < 0.7))
                | ((px < 0.5) & (py > 0.88 + 0.24 * px))).any()
    m.update()
    counts = np.bincount(m.p.src[m.p.n: m.p.n + m.p.ng])
    assert 0 < counts.max() <= w.ghosts_per_particle


# --------------------------------------------------------------------------- bad input

SCENE = """\
[[case]]
name = "a"
[case.domain]
x = [0.0, 4.0]
y = [0.0, 2.0]
[[case.water]]
x = [0.0, 1.0]
depth = 0.5
[case.numerics]
dx = 0.1
[case.output]
times = [1.0]
[[case.walls]]
WALL
"""

BAD_WALLS = [
    ("polygon = [[1.0, 1.0], [2.0, 1.0]]", "walls[0].polygon", "at least 3 vertices"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.0], [1.5, 1.5]]", "walls[0].polygon",
     "zero-length segment"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5], [1.0, 1.0]]", "walls[0].polygon",
     "do not repeat the first vertex"),
    ("polygon = [[1.0, 0.5], [2.0, 1.5], [2.0, 0.5], [1.0, 1.5]]", "walls[0].polygon",
     "intersect"),
    ("line = [[1.0, 0.5], [2.0, 0.5], [1.5, 0.5]]\ndry = \"left\"", "walls[0].line",
     "fold back"),
    ("line = [[1.0, 0.5], [5.0, 0.5]]\ndry = \"left\"", "walls[0].line", "outside the domain"),
    ("line = [[1.0, 0.5], [2.0, 0.5]]", "walls[0].line", "give dry"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5]]\ndry = \"left\"", "walls[0].dry",
     "for a line"),
    ("line = [[1.0, 0.5], [2.0, 0.5]]\npolygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5]]",
     "walls[0]", "exactly one of polygon"),
    ("line = [[1.0, 0.5], [2.0, 0.5]]\nfluid = \"inside\"", "walls[0].fluid", "for a polygon"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5]]\nfluid = \"left\"", "walls[0].fluid",
     "outside"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5]]\n[[case.walls]]\n"
     "line = [[1.5, 0.5], [1.5, 1.9]]\ndry = \"left\"", "walls[1].line", "crosses segment"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [2.0, 1.5]]\nsides = 3", "walls[0].sides",
     "Extra inputs"),
    ("polygon = [[1.0, 1.0], [2.0, 1.0], [\"a\", 1.5]]", "walls[0].polygon[2][0]",
     "valid number"),
]


@pytest.mark.parametrize("wall,path,expected", BAD_WALLS)
def test_malformed_walls_give_one_clear_line(tmp_path, wall, path, expected):
    p = tmp_path / "walls.toml"
    p.write_text(SCENE.replace("WALL", wall))
    with pytest.raises(ScenarioError) as info:
        load_scene(p)
    msg = str(info.value)
    assert len(info.value.lines) == 1, msg
    assert "walls.toml" in msg and "case 'a'" in msg and path in msg and expected in msg, msg


def test_walls_in_a_1d_scene_are_refused(tmp_path):
    p = tmp_path / "w1d.toml"
    p.write_text(SCENE.replace("y = [0.0, 2.0]\n", "").replace(
        "WALL", "line = [[1.0, 0.5], [2.0, 0.5]]\ndry = \"left\""))
    with pytest.raises(ScenarioError) as info:
        load_scene(p)
    msg = str(info.value)
    assert len(info.value.lines) == 1 and "w1d.toml" in msg and "walls" in msg \
        and "2D scene" in msg, msg


def test_scenes_without_walls_keep_their_keys():
    """``walls`` enters the parameters only when given: every run key stays as it was."""
    scene = _scene()
    assert "walls" not in scene.params()
    assert "walls" in _basin_in_a_larger_box().params()


def test_walls_off_the_lattice_lines_are_noted(tmp_path):
    """A wall segment off the particle lattice's lines gets a note in run.json's initial
    warnings (its particles start too deep; relax_time suggested for still water); walls on
    the lines (the island of island_2d.toml) get none."""
    from pipeline.simulation.model import build_model

    (tmp_path / "rot.toml").write_text('''title = "t"
description = "still water in a rectangle turned 30 degrees"
[[case]]
name = "c"
domain = {x = [0.0, 10.0], y = [0.0, 10.0]}
walls = [{polygon = [[3.0, 1.0], [8.196, 4.0], [6.196, 7.464], [1.0, 4.464]], fluid = "inside"}]
water = [{x = [0.0, 10.0], depth = 0.5}]
numerics.dx = 0.1
output.times = [1.0]
''')
    notes = [w for w in build_model(load_scene(str(tmp_path / "rot.toml"), "c")).warnings
             if w.startswith("walls:")]
    assert len(notes) == 1 and "relax_time" in notes[0]
    island = build_model(load_scene("scenarios/island_2d.toml", "square"))
    assert not [w for w in island.warnings if w.startswith("walls:")]

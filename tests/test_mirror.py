"""Dam breaks run in either direction (``pipeline.exact.mirror``): a scene with its deep side
on the right is the mirror image of one with it on the left. The solver is symmetric under
x -> 2 x0 - x, u -> -u (to round-off: the same particles, visited in the other order), and
the judges must say so: the same errors, the positions reflected, the scene's own sides."""
import math
import pathlib

import numpy as np
import pytest

from pipeline.compare import run_metrics
from pipeline.exact import registry
from pipeline.exact.registry import ParameterError
from pipeline.runner import run_to_files
from pipeline.scenario import ScenarioError, load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]

SCENES = """
title = "mirrored dam breaks"
description = "either direction"
[defaults.domain]
left = "wall"
right = "wall"
[defaults.numerics]
dx = 0.5
cfl = 0.25
h_max_factor = 25.0

[[case]]
name = "stoker_right"
domain.x = [0.0, 200.0]
water = [{x = [0.0, 100.0], depth = 2.0}, {x = [100.0, 200.0], depth = 0.5}]
tracer.C.initial = [{x = [0.0, 100.0], value = 1.0}, {x = [100.0, 200.0], value = 0.25}]
output.times = [6.0]
output.grid_dx = 0.25
compare.exact = "stoker"

[[case]]
name = "stoker_left"
domain.x = [0.0, 200.0]
water = [{x = [0.0, 100.0], depth = 0.5}, {x = [100.0, 200.0], depth = 2.0}]
tracer.C.initial = [{x = [0.0, 100.0], value = 0.25}, {x = [100.0, 200.0], value = 1.0}]
output.times = [6.0]
output.grid_dx = 0.25
compare.exact = "stoker"

[[case]]
name = "ritter_right"
domain.x = [0.0, 60.0]
water = [{x = [0.0, 20.0], depth = 0.4}]
output.times = [3.0]
output.grid_dx = 0.1
compare.exact = "ritter"

[[case]]
name = "ritter_left"
domain.x = [0.0, 60.0]
water = [{x = [40.0, 60.0], depth = 0.4}]
output.times = [3.0]
output.grid_dx = 0.1
compare.exact = "ritter"
"""

SAME = ("l1_h", "l2_h", "linf_h", "l1_u", "l1_h_domain_mean")
STOKER_POS = ("shock_exact", "shock_x", "contact_exact", "contact_x")
RITTER_POS = ("front_exact", "front_particle", "front_grid")


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    d = tmp_path_factory.mktemp("mirror")
    path = d / "mirror.toml"
    path.write_text(SCENES)
    out = {}
    for name in ("stoker_right", "stoker_left", "ritter_right", "ritter_left"):
        scene = load_scene(str(path), name)
        paths = run_to_files(scene, str(d / name), progress=False)
        (rec,) = run_metrics(paths["summary"].parent, scene).values()
        out[name] = rec
    return out


@pytest.mark.parametrize("kind, pos, errs, x0", [
    ("stoker", STOKER_POS, ("shock_err", "contact_err", "h_m_rel_err", "l1_c"), 100.0),
    ("ritter", RITTER_POS, ("front_err_particle", "front_err_grid"), None),
])
def test_mirrored_dam_break_is_judged_alike(records, kind, pos, errs, x0):
    r, m = records[f"{kind}_right"], records[f"{kind}_left"]
    assert r["direction"] == 1 and m["direction"] == -1
    x0 = x0 if x0 is not None else r["x0"]
    if kind == "ritter":     # the columns' dams: 20 m and 40 m, the mirror about x = 30 m
        assert (r["x0"], m["x0"]) == (20.0, 40.0)
        centre = 30.0
    else:
        centre = x0
    for k in SAME + errs:
        # the same run seen in the mirror: the same numbers to round-off
        assert m[k] == pytest.approx(r[k], rel=1e-9, abs=1e-12), k
    for k in pos:
        assert m[k] == pytest.approx(2.0 * centre - r[k], abs=1e-9), k
    # the solution's own check: the exact positions lie on the side the water runs to
    lead = "front_exact" if kind == "ritter" else "shock_exact"
    assert r[lead] > r["x0"] and m[lead] < m["x0"]


def test_mirrored_stoker_keeps_the_scenes_sides(records):
    r, m = records["stoker_right"], records["stoker_left"]
    assert (r["h_left"], r["h_right"]) == (2.0, 0.5)
    assert (m["h_left"], m["h_right"]) == (0.5, 2.0)
    assert (m["C_left"], m["C_right"]) == (0.25, 1.0)
    assert m["reach_lo"] == pytest.approx(200.0 - r["reach_hi"]) and m["reach_lo"] < m["reach_hi"]
    # and the judge is right in both: the middle state and the shock within a spacing
    for rec in (r, m):
        assert abs(rec["h_m_rel_err"]) < 1e-3 and abs(rec["shock_err_dx"]) < 1.0


def test_mirrored_profiles():
    """The exact profiles of the mirror: h(x) = h'(2 x0 - x), u(x) = -u'(2 x0 - x)."""
    sol = registry.get("stoker")
    p = sol.Params(x0=10.0, h_left=1.0, h_right=0.3, C_left={"C": 1.0}, C_right={"C": 0.0},
                   g=9.81)
    q = sol.Params(x0=10.0, h_left=0.3, h_right=1.0, C_left={"C": 0.0}, C_right={"C": 1.0},
                   g=9.81)
    x = np.linspace(0.0, 20.0, 401)
    h, u, c = sol.profiles(p, x, 2.0, tracer="C")
    hm, um, cm = sol.profiles(q, 20.0 - x, 2.0, tracer="C")
    np.testing.assert_allclose(hm, h, rtol=0, atol=1e-14)
    np.testing.assert_allclose(um, -u, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(cm, c)


def test_ritter_needs_one_dry_side():
    sol = registry.get("ritter")
    with pytest.raises(ParameterError, match="dry bed on the other"):
        sol.resolve(None, {"x0": 1.0, "h_left": 1.0, "h_right": 0.5, "g": 9.81,
                           "C_left": {}, "C_right": {}})


PLANE = """
title = "mirrored 2D dam breaks"
description = "either direction"
[defaults.domain]
x = [0.0, 3.0]
y = [0.0, 0.5]
[defaults.numerics]
dx = 0.05
h_max_factor = 25.0
[defaults.output]
times = [0.2]
grid_dx = 0.025
[defaults.compare]
exact = "ritter_2d"

[[case]]
name = "right"
water = [{x = [0.0, 1.0], depth = 0.4}]
tracer.C.initial = [{x = [0.0, 1.0], value = 1.0}]

[[case]]
name = "left"
water = [{x = [2.0, 3.0], depth = 0.4}]
tracer.C.initial = [{x = [2.0, 3.0], value = 1.0}]
"""


def test_mirrored_column_in_the_plane(tmp_path):
    """A 2D column against the right wall runs towards -x: the dam is its left end, the
    centre line is judged in the mirror, alike to round-off."""
    path = tmp_path / "plane.toml"
    path.write_text(PLANE)
    rec = {}
    for name in ("right", "left"):
        scene = load_scene(str(path), name)
        paths = run_to_files(scene, str(tmp_path / name), progress=False)
        (rec[name],) = run_metrics(paths["summary"].parent, scene).values()
    r, m = rec["right"], rec["left"]
    assert (r["x0"], m["x0"], r["direction"], m["direction"]) == (1.0, 2.0, 1, -1)
    assert m["t_valid"] == pytest.approx(r["t_valid"]) and r["exact_valid"] and m["exact_valid"]
    for k in ("l1_h", "l1_u", "l1_h_domain_mean", "front_err_particle", "front_err_grid"):
        assert m[k] == pytest.approx(r[k], rel=1e-9, abs=1e-12), k
    for k in ("front_exact", "front_particle", "front_grid"):
        assert m[k] == pytest.approx(3.0 - r[k], abs=1e-9), k
    assert r["l1_h"] < 0.05          # and Ritter's: 2.8 % at dx = 0.05 m, t = 0.2 s


WET_PLANE = """
title = "2D wet-bed dam breaks"
description = "Stoker along the centre line"
[defaults.domain]
x = [0.0, 6.0]
y = [0.0, 0.5]
[defaults.numerics]
dx = 0.05
[defaults.output]
times = [0.6]
grid_dx = 0.025
[defaults.compare]
exact = "stoker_2d"

[[case]]
name = "right"
water = [{x = [0.0, 3.0], depth = 0.5}, {x = [3.0, 6.0], depth = 0.1}]
tracer.C.initial = [{x = [0.0, 3.0], value = 1.0}]

[[case]]
name = "left"
water = [{x = [0.0, 3.0], depth = 0.1}, {x = [3.0, 6.0], depth = 0.5}]
tracer.C.initial = [{x = [3.0, 6.0], value = 1.0}]
"""


def test_stoker_along_a_channels_centre_line(tmp_path):
    """``stoker_2d``: the line's Stoker judge on the centre line of a 2D channel, either
    direction, until the first reflection (t_valid: the rarefaction head at the back wall,
    3 m / c_L = 1.355 s). The run is scale invariant (error a function of c t / dx): halving
    dx brings the depth error down (measured L1 h 0.0280 -> 0.0237 at dx 0.05 -> 0.025 m,
    middle depth -4.4 % -> -4.2 %, the compressed shallow particles reading low; -0.76 % at
    0.0125 m; the 1D twin at 0.025 m: -0.05 %)."""
    path = tmp_path / "wet.toml"
    path.write_text(WET_PLANE)
    rec = {}
    for name, dx in (("right", 0.05), ("left", 0.05), ("right", 0.025)):
        scene = load_scene(str(path), name, [f"numerics.dx={dx}", f"output.grid_dx={dx / 2}"])
        paths = run_to_files(scene, str(tmp_path / f"{name}{dx}"), progress=False)
        (rec[name, dx],) = run_metrics(paths["summary"].parent, scene).values()
    r, m, f = rec["right", 0.05], rec["left", 0.05], rec["right", 0.025]
    assert (r["direction"], m["direction"]) == (1, -1)
    assert r["t_valid"] == pytest.approx(3.0 / math.sqrt(9.81 * 0.5)) and r["exact_valid"]
    for k in ("l1_h", "l1_u", "h_m_rel_err", "shock_err", "contact_err", "linf_v_centre"):
        assert m[k] == pytest.approx(r[k], rel=1e-9, abs=1e-12), k
    assert m["shock_x"] == pytest.approx(6.0 - r["shock_x"], abs=1e-9)
    assert r["linf_v_centre"] < 1e-9                    # the side walls: symmetry planes
    assert f["l1_h"] < r["l1_h"] < 0.05
    assert abs(f["h_m_rel_err"]) < 0.05 and abs(f["shock_err_dx"]) < 1.5


def test_disk_carried_towards_minus_x(tmp_path):
    """Paper case 3 and its mirror image (the bed rising along x, inflow on the right): the
    normal flow and the disk's leading edge judged alike, the edge the smallest x."""
    base = (ROOT / "scenarios" / "case3_disk.toml").read_text()
    mirror = base.replace('left = "inflow"\nright = "outflow"', 'left = "outflow"\nright = "inflow"')
    mirror = mirror.replace('"1.0 - 0.001 * x"', '"0.001 * x"').replace("2.929", "-2.929")
    mirror = mirror.replace("[defaults.boundary.left]", "[defaults.boundary.TMP]")
    mirror = mirror.replace("[defaults.boundary.right]", "[defaults.boundary.left]")
    mirror = mirror.replace("[defaults.boundary.TMP]", "[defaults.boundary.right]")
    mirror = mirror.replace("x = [200.0, 300.0]", "x = [700.0, 800.0]").replace(
        "(x - 250.0)", "(x - 750.0)").replace("x0 = 250.0", "x0 = 750.0")
    assert mirror.count("x0 = 750.0") == 2 and mirror.count("velocity = -2.929") == 2
    rec = {}
    for name, text in (("plus", base), ("minus", mirror)):
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        scene = load_scene(str(path), "du0", ["numerics.dx=20.0", "output.grid_dx=10.0",
                                              "output.times=[50.0]"])
        paths = run_to_files(scene, str(tmp_path / name), progress=False)
        (rec[name],) = run_metrics(paths["summary"].parent, scene).values()
    r, m = rec["plus"], rec["minus"]
    assert (r["direction"], m["direction"]) == (1, -1)
    assert m["u_normal"] == pytest.approx(-r["u_normal"]) and m["slope"] == pytest.approx(-1e-3)
    for k in ("h_dev_grid", "u_dev_grid", "le_err_grid", "le_err_particles", "l1_c"):
        assert m[k] == pytest.approx(r[k], rel=1e-6, abs=1e-9), k
    for k in ("leading_edge_exact", "leading_edge_grid", "leading_edge_particles"):
        assert m[k] == pytest.approx(1000.0 - r[k], abs=1e-6), k
    assert r["uniform"] and m["uniform"] and abs(m["le_err_grid"]) < 20.0   # within dx


def test_a_solution_of_the_other_dimension_is_refused_on_reading(tmp_path):
    """``exact = "stoker"`` on a 2D scene is named when the file is read, with the solutions
    that judge a plane (not first when the run is judged)."""
    path = tmp_path / "wet.toml"
    path.write_text(WET_PLANE.replace('exact = "stoker_2d"', 'exact = "stoker"'))
    with pytest.raises(ScenarioError, match=r"compare.exact = \"stoker\".*judges scenes on a "
                       r"line \(1D\); this scene is 2D: .*stoker_2d"):
        load_scene(str(path), "right")


def test_unit_step_from_either_end_and_anywhere(tmp_path):
    """Paper case 2 (Du = 2) as shipped, mirrored (inflow at the right, u < 0) and shifted
    to [5, 25] km: the same errors (the half line starts at the inflow end ``x_in``, not at
    x = 0, and runs downstream either way)."""
    base = (ROOT / "scenarios" / "case2_unit_step.toml").read_text()
    m = base.replace('left = "inflow"\nright = "outflow"', 'left = "outflow"\nright = "inflow"')
    m = m.replace("[defaults.boundary.left]", "[defaults.boundary.TMP]").replace(
        "[defaults.boundary.right]", "[defaults.boundary.left]").replace(
        "[defaults.boundary.TMP]", "[defaults.boundary.right]")
    m = m.replace("velocity = 0.5", "velocity = -0.5").replace("x = [0.0, 1000.0]",
                                                               "x = [19000.0, 20000.0]")
    s = base.replace("x = [0.0, 20000.0]", "x = [5000.0, 25000.0]").replace(
        "x = [0.0, 1000.0]", "x = [5000.0, 6000.0]")
    rec = {}
    for name, text in (("base", base), ("mirror", m), ("shifted", s)):
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        scene = load_scene(str(path), "du2")
        paths = run_to_files(scene, str(tmp_path / name), progress=False)
        (rec[name],) = run_metrics(paths["summary"].parent, scene).values()
    for k in ("l1_c", "l1_c_particles", "linf_c"):
        assert rec["mirror"][k] == pytest.approx(rec["base"][k], rel=1e-6), k
        assert rec["shifted"][k] == pytest.approx(rec["base"][k], rel=1e-6), k
    assert rec["base"]["l1_c"] < 0.01                # 0.0050 (dx = 200 m, Du = 2)

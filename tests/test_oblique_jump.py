"""The oblique hydraulic jump (``exact = "oblique_jump"``): the exact jump satisfies the
hydraulic-jump relations across its line and reproduces the published test (Alcrudo and
Garcia-Navarro 1993: F1 = 2.74, theta = 8.95 deg, beta = 30 deg, h2 = 1.5 m, u2 = 7.956
m/s); its parameters come from the scene's wall and inflow, in either direction; SPH runs
of scenarios/oblique_jump.toml are judged by it and converge.

Bounds of the runs: the steady state is exact, so the depth behind the jump must approach
h2 and the jump's line the exact one under refinement. At dx = 0.5 m (t = 8 s, 2.7
crossings of the wall): h2 within 1 %, the angle within 0.5 deg, the jump's mid-depth line
within 1 dx of the exact one; L1 of depth falls from dx = 1 to 0.5 m at an order of at
least 0.5 (a captured shock converges at first order at best).
"""
import math

import numpy as np
import pytest

from pipeline.compare import run_metrics
from pipeline.exact.judge_oblique import (max_deflection, oblique_jump, oblique_jump_angle,
                                          oblique_parameters)
from pipeline.exact.registry import ParameterError, get
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

G = 9.81
SCENE = "scenarios/oblique_jump.toml"


def test_published_test_and_jump_relations():
    h1, u1, th = 1.0, 8.57, math.radians(8.95)
    F1 = u1 / math.sqrt(G * h1)
    beta = oblique_jump_angle(F1, th)
    assert math.degrees(beta) == pytest.approx(30.0, abs=0.05)
    # behind and ahead of the jump, just either side of its line at xi = 10 m
    xi = 10.0
    e = xi * math.tan(beta)
    (hb, ha), (ub, ua), (vb, va) = oblique_jump(xi, [e - 1e-9, e + 1e-9], h1, u1, th)
    assert hb == pytest.approx(1.5, abs=1e-3)
    # the published 7.956 m/s was worked from the rounded 30 deg and 1.5 m: within 0.1 %
    assert math.hypot(ub, vb) == pytest.approx(7.956, rel=1e-3)
    assert math.degrees(math.atan2(vb, ub)) == pytest.approx(8.95, abs=1e-12)  # along the wall
    n = np.array([math.sin(beta), -math.cos(beta)])        # the jump's normal, downstream
    t = np.array([math.cos(beta), math.sin(beta)])
    qa, qb = np.array([ua, va]), np.array([ub, vb])
    assert qa @ t == pytest.approx(qb @ t, rel=1e-12)                   # tangential kept
    assert ha * (qa @ n) == pytest.approx(hb * (qb @ n), rel=1e-12)     # mass
    mom = lambda h, q: h * (q @ n) ** 2 + 0.5 * G * h * h             # noqa: E731
    assert mom(ha, qa) == pytest.approx(mom(hb, qb), rel=1e-12)        # normal momentum
    # the weak root tends to the Mach angle as the wall straightens
    assert oblique_jump_angle(F1, 1e-6) == pytest.approx(math.asin(1.0 / F1), abs=1e-4)
    th_max, _ = max_deflection(F1)
    with pytest.raises(ValueError, match="largest deflection"):
        oblique_jump_angle(F1, th_max + 1e-3)
    with pytest.raises(ValueError, match="supercritical"):
        oblique_jump_angle(0.9, th)


def _mirrored(tmp_path):
    """The shipped scene turned by 180 degrees about the box's centre: the stream runs to
    -x and the wall turns into it from the north."""
    text = open(SCENE).read()
    text = text.replace('left = "inflow"\nright = "outflow"', 'left = "outflow"\nright = "inflow"')
    text = text.replace("[[5.0, 0.0], [30.0, 0.0], [30.0, 3.93725019385]]",
                        "[[25.0, 20.0], [0.0, 20.0], [0.0, 16.06274980615]]")
    text = text.replace("velocity = 8.57\n\n[defaults.boundary.left]",
                        "velocity = -8.57\n\n[defaults.boundary.left]")
    text = text.replace("[defaults.boundary.left]\nvelocity = 8.57\ndepth = 1.0\n\n"
                        "[defaults.boundary.right]\n",
                        "[defaults.boundary.right]\nvelocity = -8.57\ndepth = 1.0\n\n"
                        "[defaults.boundary.left]\n")
    p = tmp_path / "mirrored.toml"
    p.write_text(text)
    return p


def test_parameters_from_the_scene_either_way(tmp_path):
    got = oblique_parameters(load_scene(SCENE, "jump"))
    assert got["theta_deg"] == pytest.approx(8.95, abs=1e-9)
    assert (got["x_v"], got["y_v"], got["x_end"]) == (5.0, 0.0, 30.0)
    assert (got["direction"], got["side"], got["h1"], got["u1"]) == (1, 1, 1.0, 8.57)
    back = oblique_parameters(load_scene(str(_mirrored(tmp_path)), "jump"))
    assert back["theta_deg"] == pytest.approx(8.95, abs=1e-9)
    assert (back["x_v"], back["y_v"], back["x_end"]) == (25.0, 20.0, 0.0)
    assert (back["direction"], back["side"], back["h1"], back["u1"]) == (-1, -1, 1.0, 8.57)


def test_scenes_it_cannot_judge_are_refused(tmp_path):
    sol = get("oblique_jump")
    scene = load_scene(SCENE, "jump")
    with pytest.raises(ParameterError, match="largest deflection"):
        sol.resolve(scene, {"theta_deg": 35.0})
    with pytest.raises(ParameterError, match="inclined wall segments"):
        sol.resolve(load_scene("scenarios/island_2d.toml", "square"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    base = tmp_path_factory.mktemp("oblique")
    for dx in (1.0, 0.5):
        scene = load_scene(SCENE, "jump", [f"numerics.dx={dx}"])
        paths = run_to_files(scene, str(base), progress=False)
        out[dx] = run_metrics(paths["summary"].parent, scene)
    return out


def test_sph_runs_judged_against_the_exact_jump(runs):
    r = runs[0.5][8.0]
    assert r["beta_deg"] == pytest.approx(30.02, abs=0.01)
    assert abs(r["h2_err"]) <= 0.01, r["h2_err"]
    assert abs(r["beta_err_deg"]) <= 0.5, r["beta_err_deg"]
    assert abs(r["jump_offset_dx"]) <= 1.0, r["jump_offset_dx"]
    order = math.log(runs[1.0][8.0]["l1_h"] / r["l1_h"]) / math.log(2.0)
    assert order >= 0.5, (order, runs[1.0][8.0]["l1_h"], r["l1_h"])
    # the jump forms at the vertex and sweeps out: the error falls as the flow settles
    assert runs[0.5][2.0]["l1_h"] > r["l1_h"]


def test_mirrored_run_judged_alike(tmp_path, runs):
    scene = load_scene(str(_mirrored(tmp_path)), "jump", ["numerics.dx=1.0"])
    paths = run_to_files(scene, str(tmp_path), progress=False)
    got = run_metrics(paths["summary"].parent, scene)[8.0]
    want = runs[1.0][8.0]
    for k in ("l1_h", "l1_u", "h2_err", "beta_err_deg", "jump_offset_dx"):
        assert got[k] == pytest.approx(want[k], rel=1e-6, abs=1e-9), k

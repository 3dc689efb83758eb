"""The exact Riemann problem of the shallow-water equations, any two states (``riemann``):
its cases at rest are Ritter's and Stoker's; its shocks satisfy Rankine-Hugoniot and its
fans carry the Riemann invariants; parting streams leave a dry middle when 2 (c_L + c_R) <=
u_R - u_L. And SPH runs of moving states judged by it converge at first order (the shocks'
smear): colliding streams (two shocks), parting ones (two rarefactions, and with a dry
middle), a dam break onto a stream."""
import math

import numpy as np
import pytest

from pipeline.compare import run_metrics
from pipeline.exact.dambreak import ritter, stoker
from pipeline.exact.riemann_swe import riemann_profiles, riemann_star
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

G = 9.81
X = np.linspace(-100.0, 100.0, 4001)


def test_at_rest_it_is_stoker_and_ritter():
    h, u = riemann_profiles(X, 5.0, riemann_star(2.0, 0.0, 0.5, 0.0), 0.0)
    he, ue = stoker(X, 5.0, 2.0, 0.5)
    assert np.abs(h - he).max() < 1e-13 and np.abs(u - ue).max() < 1e-13
    h, u = riemann_profiles(X, 5.0, riemann_star(0.0, 0.0, 2.0, 0.0), 0.0)
    he, ue = ritter(-X, 5.0, 2.0)                       # the mirror of Ritter
    assert np.abs(h - he).max() < 1e-13 and np.abs(u + ue).max() < 1e-13


@pytest.mark.parametrize("hl, ul, hr, ur", [(1.0, 2.0, 1.0, -2.0), (2.0, 0.5, 0.5, 1.0),
                                            (0.3, -1.0, 1.5, -3.0)])
def test_shocks_keep_mass_and_momentum(hl, ul, hr, ur):
    s = riemann_star(hl, ul, hr, ur)
    for side, (hk, uk), sp in (("left", (hl, ul), s.left_speeds), ("right", (hr, ur), s.right_speeds)):
        if getattr(s, side) != "shock":
            continue
        w = sp[0]
        hs, us = s.h_star, s.u_star
        assert w * (hs - hk) == pytest.approx(hs * us - hk * uk, rel=1e-10)
        assert w * (hs * us - hk * uk) == pytest.approx(
            hs * us * us + 0.5 * G * hs * hs - hk * uk * uk - 0.5 * G * hk * hk, rel=1e-10)


def test_fans_carry_the_invariants_and_a_dry_middle_opens():
    s = riemann_star(1.0, -2.0, 1.0, 2.0)
    assert (s.left, s.right) == ("rarefaction", "rarefaction")
    h, u = riemann_profiles(X, 4.0, s, 0.0)
    fan = (X / 4.0 > s.left_speeds[0]) & (X / 4.0 < s.left_speeds[1])
    inv = u[fan] + 2.0 * np.sqrt(G * h[fan])
    assert np.abs(inv - (-2.0 + 2.0 * math.sqrt(G))).max() < 1e-12
    d = riemann_star(0.1, -3.0, 0.1, 3.0)                 # 2 (c_L + c_R) = 3.96 < 6
    assert d.h_star is None
    h, _ = riemann_profiles(X, 4.0, d, 0.0)
    mid = np.abs(X) < 4.0 * (3.0 - 2.0 * math.sqrt(G * 0.1)) - 1e-9
    assert np.all(h[mid] == 0.0) and np.all(h[np.abs(X) > 4.0 * 4.0] > 0.0)


SCENES = """
title = "Riemann problems"
description = "moving states"
[defaults.domain]
x = [0.0, 400.0]
left = "wall"
right = "wall"
[defaults.numerics]
dx = 1.0
h_max_factor = 25.0
[defaults.output]
times = [10.0]
grid_dx = 0.25
[defaults.compare]
exact = "riemann"

[[case]]
name = "colliding"
water = [{x = [0.0, 200.0], depth = 1.0, velocity = 2.0}, {x = [200.0, 400.0], depth = 1.0, velocity = -2.0}]

[[case]]
name = "parting"
water = [{x = [0.0, 200.0], depth = 1.0, velocity = -2.0}, {x = [200.0, 400.0], depth = 1.0, velocity = 2.0}]

[[case]]
name = "onto_stream"
water = [{x = [0.0, 200.0], depth = 2.0, velocity = 0.5}, {x = [200.0, 400.0], depth = 0.5, velocity = 1.0}]
tracer.C.initial = [{x = [0.0, 200.0], value = 1.0}]

[[case]]
name = "parting_dry"
water = [{x = [0.0, 200.0], depth = 0.1, velocity = -3.0}, {x = [200.0, 400.0], depth = 0.1, velocity = 3.0}]
"""


@pytest.mark.parametrize("case, waves", [("colliding", ("shock", "shock")),
                                         ("parting", ("rarefaction", "rarefaction")),
                                         ("onto_stream", ("rarefaction", "shock")),
                                         ("parting_dry", ("rarefaction", "rarefaction"))])
def test_moving_states_judged_and_converging(tmp_path, case, waves):
    """Measured L1 h at dx = 1 / 0.5 m, t = 10 s: colliding 0.0151 / 0.0076, parting 0.0092 /
    0.0048, onto a stream 0.0121 / 0.0063, parting to a dry middle 0.035 / 0.018; the star
    depth's relative error at dx = 1 / 0.5 / 0.25 m: colliding 6.0e-5 / 1.9e-5 / -8.7e-7,
    onto a stream -2.9e-4 / -8.7e-5 / -2.2e-6, parting -6.8e-3 / -2.3e-3 / -2.7e-4 (first order:
    the short middle between two fans), so each falls by more than 0.6 from dx = 1 to 0.5 m
    and the first two are within 2e-3 at 0.5 m. (Before the pressure was divided by the
    lattice sum S as the depth is, every wave ran sqrt(S) = 1.0017 fast: colliding -7.2e-4 /
    -7.6e-4 / -7.8e-4, not converging; parting -5.2e-3 / -6.5e-4 / +1.4e-3, through zero.)
    The onto-stream contact within 0.5 dx."""
    path = tmp_path / "riemann.toml"
    path.write_text(SCENES)
    rec = {}
    for dx in (1.0, 0.5):
        scene = load_scene(str(path), case, [f"numerics.dx={dx}"])
        paths = run_to_files(scene, str(tmp_path / str(dx)), progress=False)
        (rec[dx],) = run_metrics(paths["summary"].parent, scene).values()
    coarse, fine = rec[1.0], rec[0.5]
    assert (fine["left_wave"], fine["right_wave"]) == waves
    assert fine["l1_h"] < 0.6 * coarse["l1_h"] and fine["l1_h"] < 0.02
    if case != "parting_dry":
        assert abs(fine["h_star_rel_err"]) < 0.6 * abs(coarse["h_star_rel_err"])
    if case in ("colliding", "onto_stream"):
        assert abs(fine["h_star_rel_err"]) < 2e-3
    if case == "onto_stream":
        assert abs(fine["contact_err_dx"]) < 1.0


def test_colliding_streams_in_a_channel(tmp_path):
    """``riemann_2d``: the line's judge on a 2D channel's centre line. Colliding streams 1 m
    at +-2 m/s in a 40 m x 1 m box at dx = 0.1 m, t = 2 s: two shocks, star depth 1.7188 m
    against 1.7180 (+5e-4), L1 h 0.0074 over the reach."""
    path = tmp_path / "riemann2d.toml"
    path.write_text('''title = "2D Riemann"
description = "colliding streams in a channel"
[[case]]
name = "colliding"
domain = {x = [0.0, 40.0], y = [0.0, 1.0]}
water = [{x = [0.0, 20.0], depth = 1.0, velocity = 2.0}, {x = [20.0, 40.0], depth = 1.0, velocity = -2.0}]
numerics.dx = 0.1
output = {times = [2.0], grid_dx = 0.05}
compare.exact = "riemann_2d"
''')
    scene = load_scene(str(path), "colliding")
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert (r["left_wave"], r["right_wave"]) == ("shock", "shock") and r["y_centre"] == 0.5
    assert abs(r["h_star_rel_err"]) < 2e-3 and r["l1_h"] < 0.02


def test_judged_only_until_the_ends_can_be_heard(tmp_path):
    """Streams at +-2 m/s between walls 50 m either side of x0: each wall sends a fan at
    |u| + c = 5.13 m/s from t = 0 (the water leaves it), the shocks move out at 2.79 m/s,
    so the exact solution is the run's until 50 / (5.13 + 2.79 + 0.28) = 6.1 s at most."""
    path = tmp_path / "riemann.toml"
    path.write_text(SCENES.replace("[0.0, 400.0]", "[150.0, 250.0]").replace(
        "x = [0.0, 200.0]", "x = [150.0, 200.0]").replace("x = [200.0, 400.0]", "x = [200.0, 250.0]"))
    scene = load_scene(str(path), "colliding", ["numerics.dx=2.0", "output.times=[2.0, 20.0]"])
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    early, late = run_metrics(paths["summary"].parent, scene).values()
    assert early["t_valid"] == pytest.approx(50.0 / (2.0 + math.sqrt(G) + 2.7857 + 0.05 * 5.5714),
                                             rel=1e-3)
    assert early["exact_valid"] and np.isfinite(early["l1_h"])
    assert not late["exact_valid"] and np.isnan(late["l1_h"])

"""The three steady regimes over the Goutal-Maurel bump (SWASHES 3.1.1-3.1.3) from one
construction (``pipeline.exact.bump``), chosen by the outlet, and judged end to end:
subcritical everywhere (q = 4.42 m^2/s, h_out = 2 m), transcritical without a jump (q = 1.53
m^2/s, a supercritical outflow), on a channel that need not start at x = 0."""
import numpy as np
import pytest

from pipeline.compare import run_metrics
from pipeline.exact.bump import bump_bed, bump_regime, critical_depth, goutal_maurel
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

G = 9.81
X = np.linspace(0.0, 25.0, 2501)


def _head(h, q):
    return q * q / (2.0 * G * h * h) + h + bump_bed(X)


def test_subcritical_keeps_the_outlets_head():
    h, u = goutal_maurel(X, q=4.42, h_out=2.0)
    assert bump_regime(4.42, 2.0) == "subcritical"
    e = _head(h, 4.42)
    np.testing.assert_allclose(e, 4.42 ** 2 / (2 * G * 4.0) + 2.0, rtol=1e-12)
    assert np.all(u / np.sqrt(G * h) < 1.0)                  # subcritical everywhere
    assert h[-1] == pytest.approx(2.0, rel=1e-12)
    np.testing.assert_allclose(h * u, 4.42, rtol=1e-12)


def test_transcritical_without_a_jump():
    h, u = goutal_maurel(X, q=1.53, h_out=None)
    assert bump_regime(1.53, None) == "transcritical"
    hc = critical_depth(1.53)
    np.testing.assert_allclose(_head(h, 1.53), 1.5 * hc + 0.2, rtol=1e-12)   # E_up throughout
    fr = u / np.sqrt(G * h)
    assert np.all(fr[X < 9.99] < 1.0) and np.all(fr[X > 10.01] > 1.0)      # critical at the crest
    # SWASHES 3.1.2 imposes 0.66 m downstream "if the flow is subcritical": it is not
    h2, _ = goutal_maurel(X, q=1.53, h_out=0.66)
    np.testing.assert_array_equal(h2, h)


SCENES = """
title = "SWASHES bumps"
description = "subcritical and transcritical without shock"
[defaults.domain]
x = [0.0, 25.0]
left = "inflow"
right = "outflow"
[defaults.bed]
elevation = "where((x > 8) & (x < 12), 0.2 - 0.05*(x - 10)**2, 0.0)"
[defaults.numerics]
dx = 0.1
[defaults.output]
times = [40.0]
grid_dx = 0.05
[defaults.compare]
exact = "bump"

[[case]]
name = "subcritical_shifted"
domain.x = [100.0, 125.0]
bed.elevation = "where((x > 108) & (x < 112), 0.2 - 0.05*(x - 110)**2, 0.0)"
boundary.left.discharge = 4.42
boundary.right.depth = 2.0
water = [{x = [100.0, 125.0], surface = 2.0, velocity = "4.42 / (2.0 - where((x > 108) & (x < 112), 0.2 - 0.05*(x - 110)**2, 0.0))"}]

[[case]]
name = "transcritical"
boundary.left.discharge = 1.53
boundary.right = {}
water = [{x = [0.0, 25.0], surface = 0.66, velocity = "1.53 / (0.66 - where((x > 8) & (x < 12), 0.2 - 0.05*(x - 10)**2, 0.0))"}]
"""


@pytest.mark.parametrize("case, regime", [("subcritical_shifted", "subcritical"),
                                          ("transcritical", "transcritical")])
def test_steady_flow_over_the_bump_judged(tmp_path, case, regime):
    """From a level (or 0.66 m) surface the run settles to the regime's steady flow: depth
    rel. L1 below 1e-3 (measured 2.8e-4 / 3.3e-4 at dx = 0.05 m, 50 s; another regime's
    profile differs by several per cent at the crest: 1.707 m subcritical against h_c =
    1.258 m), the discharge uniform to 2 %, no jump recorded."""
    path = tmp_path / "bumps.toml"
    path.write_text(SCENES)
    scene = load_scene(str(path), case)
    paths = run_to_files(scene, str(tmp_path / case), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert r["regime"] == regime
    assert r["l1_h"] < 1e-3, r["l1_h"]
    assert r["q_uniformity"] < 0.02, r["q_uniformity"]
    assert np.isnan(r["jump_exact"])


def test_a_bump_channel_in_the_plane_is_judged_as_the_steady_flow(tmp_path):
    """The bump judge is the line's; a 2D channel over the same bump (SWASHES 3.1.1's
    subcritical flow) is recognised as the steady gradually varied flow, whose frictionless
    head is the same Bernoulli solution (to round-off)."""
    from pipeline.exact.registry import get, infer

    (tmp_path / "b.toml").write_text('''title = "t"
description = "a 2D channel over the bump"
[[case]]
name = "c"
domain = {x = [0.0, 25.0], y = [0.0, 0.5], left = "inflow", right = "outflow"}
bed.elevation = "where((x > 8) & (x < 12), 0.2 - 0.05 * (x - 10)**2, 0.0)"
water = [{x = [0.0, 25.0], surface = 2.0, velocity = 0.0}]
boundary.left = {discharge = 4.42}
boundary.right = {depth = 2.0}
numerics.dx = 0.1
output.times = [50.0]
''')
    scene = load_scene(str(tmp_path / "b.toml"), "c")
    assert infer(scene) == "steady_flow"
    sol = get("steady_flow")
    h = sol.profiles(sol.resolve(scene), X, 0.0)[0]
    assert np.max(np.abs(h - goutal_maurel(X, q=4.42, h_out=2.0)[0])) < 1e-12

"""Open boundaries by Riemann invariants and the 1D advection cases 1 and 2 (issue 3)."""
import numpy as np
import pytest

from pipeline.exact import tophat, unit_step
from pipeline.scenario import ScenarioError, load_scene
from pipeline.runner import run_scene

CASE1 = "scenarios/case1_tophat.toml"
CASE2 = "scenarios/case2_unit_step.toml"


@pytest.fixture(scope="module")
def case1():
    return run_scene(load_scene(CASE1, "tophat_sharp"),
                     progress=False)


def test_case1_tophat_exact_at_particles(case1):
    r = case1
    x, c = r.particle_array("x"), r.particle_array("C")
    for j, t in enumerate(r.times):
        ok = np.isfinite(x[:, j])
        assert c[ok, j].min() >= 0.0 and c[ok, j].max() <= 1.0
        ce = tophat(x[ok, j], t, 0.5, 2700.0, 3300.0)
        l1 = np.abs(c[ok, j] - ce).sum() / np.abs(ce).sum()
        assert l1 <= 0.01, (t, l1)


def test_case1_mass_constant_and_flow_uniform(case1):
    r = case1
    m = np.array(r.diagnostics["solute_mass"])[:, 0]
    assert np.abs(m - m[0]).max() / m[0] <= 1e-12          # the hat stays inside to 12000 s
    h, u = r.particle_array("h"), r.particle_array("u")
    assert np.nanmax(np.abs(h - 0.5)) / 0.5 <= 1e-3
    assert np.nanmax(np.abs(u - 0.5)) / 0.5 <= 1e-3
    assert r.diagnostics["boundary_warnings"] == []


def test_case1_sharp_grid_keeps_the_edges(case1):
    """Shepard smears the hat over the kernel support; the sharp option keeps it within
    half a particle spacing of each edge: its L1 is at most 2 * (dx/2) / 600 m."""
    r = case1
    xg = r.grid_x
    ce = tophat(xg, r.times[-1], 0.5, 2700.0, 3300.0)
    l1_sharp = np.abs(np.nan_to_num(r.grid_array("C")[-1]) - ce).sum() / ce.sum()
    shep = run_scene(load_scene(CASE1, "tophat"), progress=False)
    l1_shep = np.abs(np.nan_to_num(shep.grid_array("C")[-1]) - ce).sum() / ce.sum()
    assert l1_sharp <= 2 * 50.0 / 600.0
    assert l1_sharp < 0.2 * l1_shep


@pytest.mark.parametrize("case", ["du0", "du2", "du50"])
def test_case2_unit_step(case):
    scene = load_scene(CASE2, case)
    r = run_scene(scene, progress=False)
    x, c = r.particle_array("x")[:, -1], r.particle_array("C")[:, -1]
    ok = np.isfinite(x)
    ce = unit_step(x[ok], 9600.0, 0.5, scene.tracer["C"].Du)
    assert np.abs(c[ok] - ce).sum() / np.abs(ce).sum() <= 0.05
    assert c[ok].min() >= 0.0 and c[ok].max() <= 1.0
    # mass(t) - mass(0) - inflow + outflow - diffusive exchange stays at round-off
    m0 = r.diagnostics["solute_mass"][0][0]
    assert abs(r.diagnostics["solute_balance_residual"][-1][0]) <= 1e-10 * m0


def test_supercritical_flow_with_subcritical_conditions_warns():
    """Fr = 2.3: the outflow's imposed depth cannot be used, the inflow needs a depth."""
    scene = load_scene(CASE2, "du0", ["boundary.left.velocity=5.0", "water[0].velocity=5.0",
                                      "output.times=[1000.0]"])
    r = run_scene(scene, progress=False)
    w = " ".join(r.diagnostics["boundary_warnings"])
    assert "supercritical" in w and "left inflow" in w and "right outflow" in w


def test_supercritical_inflow_with_both_imposed_is_silent():
    """Supercritical: the inflow imposes depth and velocity, the outflow nothing."""
    scene = load_scene(CASE2, "du0", ["boundary.left.velocity=5.0", "boundary.left.depth=0.5",
                                      "water[0].velocity=5.0", "boundary.right={}",
                                      "output.times=[1000.0]"])
    r = run_scene(scene, progress=False)
    assert r.diagnostics["boundary_warnings"] == []
    u, h = r.particle_array("u")[:, -1], r.particle_array("h")[:, -1]
    assert np.nanmax(np.abs(u - 5.0)) < 1e-6 and np.nanmax(np.abs(h - 0.5)) < 1e-6


def test_inflow_concentration_time_series():
    """C entering = 1 for t < 2000 s, then 0: a slug of length u * 2000 = 1000 m enters."""
    scene = load_scene(CASE2, "du0", ['boundary.left.tracer.C="where(t < 2000.0, 1.0, 0.0)"',
                                      "output.times=[4000.0]"])
    r = run_scene(scene, progress=False)
    x, c = r.particle_array("x")[:, -1], r.particle_array("C")[:, -1]
    ok = np.isfinite(x)
    entered = (x[ok] < 2000.0) & (c[ok] == 1.0)
    # particles at 200 m spacing; the boundary slug occupies [2000 - 1000, 2000) = 5 particles
    assert entered.sum() == 5
    bal = r.diagnostics["boundary_balance"][-1]["left"]
    # each entering particle carries m/rho_w = 0.5 m x 200 m; 5 of them with C = 1
    assert bal["solute_in"][0] == pytest.approx(5 * 0.5 * 200.0, rel=1e-12)
    assert bal["water_in"] == pytest.approx(10 * 0.5 * 200.0, rel=1e-12)     # 0.5 m/s x 4000 s


def test_open_boundary_validation():
    with pytest.raises(ScenarioError, match="inflow imposes velocity or discharge"):
        load_scene(CASE2, "du0", ["boundary.left={tracer = {C = 1.0}}"])
    with pytest.raises(ScenarioError, match="concentration of every tracer"):
        load_scene(CASE2, "du0", ["boundary.left={velocity = 0.5}"])
    with pytest.raises(ScenarioError, match="never a velocity"):
        load_scene(CASE2, "du0", ["boundary.right.velocity=1.0"])
    with pytest.raises(ScenarioError, match="needs a \\[case.boundary.left\\]"):
        load_scene(CASE2, "du0", ['domain.left="outflow"', "boundary={right = {depth = 0.5}}"])


def test_scalar_time_formulas_match_numexpr():
    from pipeline.scenario.series import evaluate_time, time_function

    ts = np.linspace(0.0, 50.0, 501)
    for expr in ["where(t % 10.0 < 3.0, 1.0, 0.0)", "0.5*sin(2*pi*t/100) + 1",
                 "where((t > 5) & (t < 8), 2.0, -1.0)", "exp(-t/10)**2"]:
        f = time_function(expr)
        np.testing.assert_allclose([f(t) for t in ts], evaluate_time(expr, ts), atol=1e-14)


def test_inflow_series_from_csv_file(tmp_path):
    """A boundary series from a CSV file next to the scenario equals the same table inline;
    a missing column is a clear error naming the key and the file."""
    import shutil

    scen = tmp_path / "case2.toml"
    shutil.copy(CASE2, scen)
    (tmp_path / "inflow.csv").write_text("# concentration entering\nt,C\n0,1\n1999,1\n2001,0\n1e6,0\n")
    a = load_scene(scen, "du0", ['boundary.left.tracer.C={csv = "inflow.csv", column = "C"}',
                                 "output.times=[4000.0]"])
    b = load_scene(scen, "du0", ["boundary.left.tracer.C={t = [0.0, 1999.0, 2001.0, 1e6], "
                                 "value = [1.0, 1.0, 0.0, 0.0]}", "output.times=[4000.0]"])
    assert a.key() == b.key()
    ra, rb = run_scene(a, progress=False), run_scene(b, progress=False)
    np.testing.assert_array_equal(ra.particle_array("C"), rb.particle_array("C"))
    with pytest.raises(ScenarioError, match="boundary.left.tracer.C.*no column"):
        load_scene(scen, "du0", ['boundary.left.tracer.C={csv = "inflow.csv", column = "X"}'])

"""Property tests (issue 9): hypothesis draws small valid 1D scenes in a closed channel (walls
both ends): random beds (flat, or up to two Gaussian bumps), up to three water regions (some
dry bed between), a tracer region, Du, Manning n; 20 scenes, each run to 10 s. For every
scene, the run either completes with every particle field finite, or stops with a
SimulationError that names step, time and particle (no silent NaN). A completed run closes
its balances: water volume and solute mass to round-off (no sources, no open boundary), and
C stays within its initial bounds (no sources; the diffusion sum has positive weights).
"""
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pipeline.runner import run_scene  # noqa: E402
from pipeline.scenario import Scene  # noqa: E402
from pipeline.simulation import SimulationError  # noqa: E402


@st.composite
def scenes(draw):
    length = draw(st.floats(20.0, 60.0))
    n = draw(st.integers(40, 120))
    dx = length / n
    bumps = draw(st.lists(st.tuples(st.floats(0.1, 0.9), st.floats(0.05, 0.6),
                                    st.floats(1.0, 5.0)), max_size=2))
    bed = " + ".join(f"{a:.4f} * exp(-((x - {c * length:.4f}) / {w:.4f})**2)"
                     for c, a, w in bumps) or "0.0"
    cuts = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=6, unique=True)))
    water = []
    for a, b in zip(cuts[::2], cuts[1::2]):
        if (b - a) * length < 3.0 * dx:
            continue
        water.append({"x": [a * length, b * length], "depth": draw(st.floats(0.05, 2.0))})
    if not water:
        water = [{"x": [0.0, length], "depth": draw(st.floats(0.05, 2.0))}]
    lo, hi = sorted(draw(st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0))))
    c_value = draw(st.floats(0.0, 1.0))
    du = draw(st.sampled_from([0.0, 1e-3, 0.1, 1.0]))
    manning = draw(st.sampled_from([0.0, 0.01, 0.05]))
    return Scene.model_validate({
        "name": "drawn",
        "domain": {"x": [0.0, length], "left": "wall", "right": "wall"},
        "bed": {"elevation": bed, "manning_n": manning},
        "water": water,
        "tracer": {"C": {"Du": du, "background": 0.0,
                         "initial": [{"x": [lo * length, max(hi, lo + 0.05) * length],
                                      "value": c_value}]}},
        "numerics": {"dx": dx},
        "output": {"times": [2.0, 10.0], "grid_dx": dx}})


@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_drawn_scenes_close_their_balances_or_stop_clearly(scene):
    try:
        r = run_scene(scene, progress=False)
    except SimulationError as err:
        msg = str(err)
        assert "step" in msg and "t =" in msg and err.cause
        return
    assert r.status == "completed"
    for name in ("x", "u", "h", "C"):
        a = r.particle_array(name)
        assert np.isfinite(a[np.isfinite(r.particle_array("x"))]).all(), name
    d = r.diagnostics
    vol = np.asarray(d["water_volume"], float)
    assert np.abs(vol - vol[0]).max() <= 1e-12 * vol[0]
    mass = np.asarray(d["solute_mass"], float)[:, 0]
    if mass[0] > 0.0:
        assert np.abs(mass - mass[0]).max() <= 1e-10 * mass[0]
    c = r.particle_array("C")
    c0 = c[:, 0][np.isfinite(c[:, 0])]
    tol = 1e-12 * max(1.0, float(np.abs(c0).max()))
    assert np.nanmin(c) >= c0.min() - tol and np.nanmax(c) <= c0.max() + tol

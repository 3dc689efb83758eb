"""A 2D channel running along y is judged by the centre-line judges in its transposed frame
(``exact.transpose``): a wet-bed dam break along y and its twin along x (the same lattice
turned by a quarter) give the same run and so the same Stoker numbers; the dry-bed dam
break along y is Ritter's on its centre line (not the same run as its twin: the split
hexagons keep their orientation in the lattice, so the two fronts split differently)."""
import pytest

from pipeline.compare import run_metrics
from pipeline.exact.registry import infer
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

SCENES = '''title = "t"
description = "dam breaks along y and along x"
[[case]]
name = "wet_y"
domain = {x = [0.0, 1.0], y = [0.0, 6.0]}
water = [{x = [0.0, 1.0], y = [0.0, 2.0], depth = 0.5}, {x = [0.0, 1.0], y = [2.0, 6.0], depth = 0.1}]
tracer.C = {initial = [{x = [0.0, 1.0], y = [0.0, 2.0], value = 1.0}]}
numerics.dx = 0.05
output.times = [0.5]
[[case]]
name = "wet_x"
domain = {x = [0.0, 6.0], y = [0.0, 1.0]}
water = [{x = [0.0, 2.0], depth = 0.5}, {x = [2.0, 6.0], depth = 0.1}]
tracer.C = {initial = [{x = [0.0, 2.0], value = 1.0}]}
numerics.dx = 0.05
output.times = [0.5]
[[case]]
name = "dry_y"
domain = {x = [0.0, 1.0], y = [0.0, 6.0]}
water = [{x = [0.0, 1.0], y = [4.0, 6.0], depth = 0.5}]
numerics.dx = 0.05
output.times = [0.3]
[[case]]
name = "dry_x"
domain = {x = [0.0, 6.0], y = [0.0, 1.0]}
water = [{x = [4.0, 6.0], depth = 0.5}]
numerics.dx = 0.05
output.times = [0.3]
'''


@pytest.fixture(scope="module")
def judged(tmp_path_factory):
    d = tmp_path_factory.mktemp("along_y")
    (d / "s.toml").write_text(SCENES)
    out = {}
    for case in ("wet_y", "wet_x", "dry_y", "dry_x"):
        scene = load_scene(str(d / "s.toml"), case)
        out[case + "_inferred"] = infer(scene)
        paths = run_to_files(scene, str(d), progress=False)
        (out[case],) = run_metrics(paths["summary"].parent, scene).values()
    return out


def test_wet_dam_break_along_y_is_its_twin_along_x(judged):
    assert judged["wet_y_inferred"] == judged["wet_x_inferred"] == "stoker_2d"
    y, x = judged["wet_y"], judged["wet_x"]
    assert (y["axis"], x["axis"]) == ("y", "x")
    for k in ("l1_h", "l1_u", "l1_c", "h_m_rel_err", "shock_err_dx", "contact_err_dx"):
        assert y[k] == pytest.approx(x[k], rel=1e-9, abs=1e-12), k
    assert y["linf_v_centre"] < 1e-12


def test_dry_dam_break_along_y_against_ritter(judged):
    r, twin = judged["dry_y"], judged["dry_x"]
    assert judged["dry_y_inferred"] == judged["dry_x_inferred"] == "ritter_2d"
    assert (r["axis"], r["direction"]) == ("y", -1)      # the column at the north end
    # the same judge as its twin's; the runs differ by the split pattern's orientation
    # (measured L1 h 0.0126 along y, 0.0134 along x)
    assert r["l1_h"] == pytest.approx(twin["l1_h"], rel=0.1)
    assert r["linf_v_centre"] < 1e-12

"""``normal_flow`` on a line and in either direction: a 1 km channel on a slope of 1e-3 with
Manning n = 0.03 fed its normal discharge (d = 1 m, u_n = d^(2/3) S^(1/2) / n = 1.054 m/s)
from 0.95 m/s everywhere relaxes to the normal flow (friction time u_n / (2 g S) = 54 s;
judged at 1,000 s within the judge's 1 % band: measured 3.8e-4 in depth, 8.4e-4 in
velocity), the same when the bed rises along x and the water runs towards -x."""
import math

import pytest

from pipeline.compare import run_metrics
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

U = 1.0 ** (2.0 / 3.0) * math.sqrt(1e-3) / 0.03

SCENES = f"""
title = "1D normal flow"
description = "Manning on a slope, both directions"
[defaults.domain]
x = [0.0, 1000.0]
[defaults.numerics]
dx = 5.0
[defaults.output]
times = [1000.0]
grid_dx = 2.5
[defaults.compare]
exact = "normal_flow"

[[case]]
name = "down_x"
domain.left = "inflow"
domain.right = "outflow"
bed = {{elevation = "-0.001 * x", manning_n = 0.03}}
boundary.left.discharge = {U!r}
boundary.right.depth = 1.0
water = [{{x = [0.0, 1000.0], depth = 1.0, velocity = 0.95}}]

[[case]]
name = "up_x"
domain.left = "outflow"
domain.right = "inflow"
bed = {{elevation = "0.001 * x", manning_n = 0.03}}
boundary.right.discharge = {-U!r}
boundary.left.depth = 1.0
water = [{{x = [0.0, 1000.0], depth = 1.0, velocity = -0.95}}]
"""


def test_normal_flow_on_a_line_either_way(tmp_path):
    path = tmp_path / "normal.toml"
    path.write_text(SCENES)
    rec = {}
    for name in ("down_x", "up_x"):
        scene = load_scene(str(path), name)
        paths = run_to_files(scene, str(tmp_path / name), progress=False)
        (rec[name],) = run_metrics(paths["summary"].parent, scene).values()
    d, u = rec["down_x"], rec["up_x"]
    assert d["slope"] == pytest.approx(1e-3) and u["slope"] == pytest.approx(-1e-3)
    assert d["u_normal"] == pytest.approx(U) and u["u_normal"] == pytest.approx(-U)
    for r in (d, u):
        assert r["uniform"]
        assert r["h_dev_grid"] < 0.01 and r["u_dev_grid"] < 0.01
        assert r["h_dev_particles"] < 0.01 and r["u_dev_particles"] < 0.01
    for k in ("h_dev_grid", "u_dev_grid", "h_dev_particles", "u_dev_particles"):
        assert u[k] == pytest.approx(d[k], rel=1e-6, abs=1e-12), k      # the mirror image

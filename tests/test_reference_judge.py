"""``exact = "reference"``: a solution given as a CSV table. Judged by a table of the exact
Stoker state at the grid's own points of the judged reach, a run reads the same L1 / L2 /
Linf as the Stoker judge gives it (the table judge interpolates the grid at its points:
exact at grid points); a steady table (no t column) judges every output; a table without
an h column, or a file not found, is a ParameterError naming ``file``."""
import numpy as np
import pandas as pd
import pytest

from pipeline.compare import load_run, run_metrics
from pipeline.exact.dambreak import stoker
from pipeline.exact.registry import ParameterError
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

SCENE = """
title = "reference tables"
description = "a Stoker run judged by a table of its exact state"
[defaults.domain]
x = [0.0, 200.0]
left = "wall"
right = "wall"
[defaults.numerics]
dx = 1.0
[defaults.output]
times = [5.0, 10.0]
grid_dx = 0.5
[[defaults.water]]
x = [0.0, 100.0]
depth = 2.0
[[defaults.water]]
x = [100.0, 200.0]
depth = 0.5

[[case]]
name = "stoker"
compare.exact = "stoker"

[[case]]
name = "table"
compare = {exact = "reference", file = "FILE"}

[[case]]
name = "steady"
compare = {exact = "reference", file = "STEADY"}
"""


def test_a_table_of_the_exact_state_judges_as_the_exact_solution(tmp_path):
    tab, steady = tmp_path / "stoker.csv", tmp_path / "still.csv"
    path = tmp_path / "ref.toml"
    path.write_text(SCENE.replace("FILE", str(tab)).replace("STEADY", str(steady)))
    scene = load_scene(str(path), "stoker")
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    d = paths["summary"].parent
    exact = run_metrics(d, scene)
    xg = load_run(d).grid["x"]
    rows = []
    for t, r in exact.items():
        x = xg[(xg >= r["reach_lo"]) & (xg <= r["reach_hi"])]
        h, u = stoker(x, t, 2.0, 0.5, x0=100.0)
        rows.append(pd.DataFrame({"t": t, "x": x, "h": h, "u": u}))
    pd.concat(rows).to_csv(tab, index=False)
    got = run_metrics(d, load_scene(str(path), "table"))
    for t, r in exact.items():
        assert got[t]["reference_rows"] == int(np.sum((xg >= r["reach_lo"]) & (xg <= r["reach_hi"])))
        for k in ("l1_h", "l2_h", "linf_h", "l1_u", "linf_u"):
            assert got[t][k] == pytest.approx(r[k], rel=1e-12), (t, k)
    # a steady table: the still water far upstream, at every output
    pd.DataFrame({"x": np.linspace(0.0, 20.0, 41), "h": 2.0, "u": 0.0}).to_csv(steady, index=False)
    still = run_metrics(d, load_scene(str(path), "steady"))
    assert [r["reference_rows"] for r in still.values()] == [41, 41]
    assert all(r["linf_h"] < 1e-3 and r["linf_u"] < 1e-3 for r in still.values())


def test_bad_tables_are_named(tmp_path):
    bad = tmp_path / "bad.csv"
    pd.DataFrame({"x": [0.0, 1.0], "depth": [1.0, 1.0]}).to_csv(bad, index=False)
    path = tmp_path / "ref.toml"
    path.write_text(SCENE.replace("FILE", str(bad)).replace("STEADY", "nowhere.csv"))
    scene = load_scene(str(path), "table")
    with pytest.raises(ParameterError, match="no column h"):
        scene.compare.parameters(scene)
    scene = load_scene(str(path), "steady")
    with pytest.raises(ParameterError, match="'nowhere.csv' not found"):
        scene.compare.parameters(scene)

"""A published steady solution with friction over a variable bed, judged through a reference
table (``exact = "reference"``): MacDonald's long subcritical channel (SWASHES 3.1.4.1;
MacDonald et al. 1997). L = 1000 m, q = 2 m^2/s, Manning n = 0.033, the exact depth

    h(x) = (4 / g)^(1/3) (1 + exp(-16 (x / 1000 - 1/2)^2) / 2)

and the bed that makes it steady, from b' = (q^2 / (g h^3) - 1) h' - n^2 q^2 / h^(10/3),
b(L) = 0 (integrated here by the trapezoidal rule on 2,001 points, given to the scene as a
table). Started from the exact state with the discharge imposed upstream and h(L)
downstream, the run must stay on it: measured at dx = 5 m, t = 1,000 s, rel. L1 of depth
1.6e-3 over the channel and of velocity 1.6e-3; away from the inlet (x > 20 m) max |h -
h_exact| = 4.6e-3 m. Within 3 dx of the inlet the depth reads up to 5.7 % high (particles
too, with the discharge right to 0.8 %): the flow enters at Froude 0.986, where the steady
balance dh/dx = (S0 - Sf) / (1 - Fr^2) amplifies any imbalance of the forces 37 times (the
source terms along the outgoing characteristic move the inlet depth by 5e-4 m only)."""
import numpy as np
import pandas as pd
import pytest

from pipeline.compare import load_run, run_metrics
from pipeline.runner import run_to_files
from pipeline.scenario import load_scene

G, Q, N, L = 9.81, 2.0, 0.033, 1000.0


def _macdonald(x):
    s = np.exp(-16.0 * (x / L - 0.5) ** 2)
    h = (4.0 / G) ** (1.0 / 3.0) * (1.0 + 0.5 * s)
    dh = (4.0 / G) ** (1.0 / 3.0) * 0.5 * s * (-32.0 * (x / L - 0.5) / L)
    db = (Q * Q / (G * h ** 3) - 1.0) * dh - N * N * Q * Q / h ** (10.0 / 3.0)
    b = np.concatenate(([0.0], np.cumsum(0.5 * (db[1:] + db[:-1]) * np.diff(x))))
    return h, b - b[-1]


def _scene(path, table):
    x = np.linspace(0.0, L, 2001)
    h, b = _macdonald(x)
    pd.DataFrame({"x": x, "h": h, "u": Q / h}).to_csv(table, index=False)
    fmt = lambda a: "[" + ", ".join(f"{v:.15g}" for v in a) + "]"  # noqa: E731
    path.write_text(f'''title = "MacDonald subcritical"
description = "long channel with friction over the bed that keeps h(x) steady"
[[case]]
name = "mac"
domain = {{x = [0.0, {L}], left = "inflow", right = "outflow"}}
boundary.left.discharge = {Q}
boundary.right.depth = {float(h[-1])!r}
numerics.dx = 5.0
output.times = [1000.0]
output.grid_dx = 2.5
compare = {{exact = "reference", file = "{table}"}}
[case.bed]
manning_n = {N}
elevation = {{x = {fmt(x)}, value = {fmt(b)}}}
[[case.water]]
x = [0.0, {L}]
surface = {{x = {fmt(x)}, value = {fmt(h + b)}}}
velocity = {{x = {fmt(x)}, value = {fmt(Q / h)}}}
''')


def test_macdonald_subcritical_stays_on_its_exact_state(tmp_path):
    path, table = tmp_path / "mac.toml", tmp_path / "mac.csv"
    _scene(path, table)
    scene = load_scene(str(path), "mac")
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert r["reference_rows"] == 2001
    assert r["l1_h"] < 3e-3 and r["l1_u"] < 3e-3, (r["l1_h"], r["l1_u"])
    run = load_run(paths["summary"].parent)
    xg = run.grid["x"]
    he = np.interp(xg, *np.loadtxt(table, delimiter=",", skiprows=1, usecols=(0, 1)).T)
    err = np.abs(np.nan_to_num(run.grid["h"][-1]) - he)
    assert err[xg > 20.0].max() < 0.01            # 1 % of the depth away from the inlet
    assert r["linf_h"] == pytest.approx(err.max(), rel=1e-9)

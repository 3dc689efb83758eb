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


def _macdonald(x, supercritical=False):
    """MacDonald's subcritical depth (module docstring), or a supercritical one of the same
    construction, h = 0.68 (1 - 0.08 exp(-16 (x / L - 1/2)^2)) (Froude 1.18-1.35: below
    1.5, where steady supercritical flow with Manning friction breaks into roll waves; at
    Froude 1.8-2.3 the run did), and the bed."""
    s = np.exp(-16.0 * (x / L - 0.5) ** 2)
    ds = s * (-32.0 * (x / L - 0.5) / L)
    if supercritical:
        h, dh = 0.68 * (1.0 - 0.08 * s), -0.68 * 0.08 * ds
    else:
        h = (4.0 / G) ** (1.0 / 3.0) * (1.0 + 0.5 * s)
        dh = (4.0 / G) ** (1.0 / 3.0) * 0.5 * ds
    db = (Q * Q / (G * h ** 3) - 1.0) * dh - N * N * Q * Q / h ** (10.0 / 3.0)
    b = np.concatenate(([0.0], np.cumsum(0.5 * (db[1:] + db[:-1]) * np.diff(x))))
    return h, b - b[-1]


def _scene(path, table, supercritical=False, compare=None, mirrored=False):
    """The channel's scene; ``mirrored``: turned end for end (x -> L - x), the flow
    towards -x entering on the right."""
    x = np.linspace(0.0, L, 2001)
    h, b = _macdonald(x, supercritical)
    u = Q / h
    if mirrored:
        h, b, u = h[::-1], b[::-1], -u[::-1]
    pd.DataFrame({"x": x, "h": h, "u": u}).to_csv(table, index=False)
    fmt = lambda a: "[" + ", ".join(f"{v:.15g}" for v in a) + "]"  # noqa: E731
    inlet, outlet = ("right", "left") if mirrored else ("left", "right")
    h_in, h_out = (h[-1], h[0]) if mirrored else (h[0], h[-1])
    ends = (f"boundary.{inlet}.depth = {float(h_in)!r}\nboundary.{outlet} = {{}}" if supercritical
            else f"boundary.{outlet}.depth = {float(h_out)!r}")
    compare = compare or f'{{exact = "reference", file = "{table}"}}'
    path.write_text(f'''title = "MacDonald subcritical"
description = "long channel with friction over the bed that keeps h(x) steady"
[[case]]
name = "mac"
domain = {{x = [0.0, {L}], {inlet} = "inflow", {outlet} = "outflow"}}
boundary.{inlet}.discharge = {-Q if mirrored else Q}
{ends}
numerics.dx = 5.0
output.times = [1000.0]
output.grid_dx = 2.5
compare = {compare}
[case.bed]
manning_n = {N}
elevation = {{x = {fmt(x)}, value = {fmt(b)}}}
[[case.water]]
x = [0.0, {L}]
surface = {{x = {fmt(x)}, value = {fmt(h + b)}}}
velocity = {{x = {fmt(x)}, value = {fmt(u)}}}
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


# ---- the same channels judged by the steady gradually varied flow (exact = "steady_flow"),
# integrated from the scene's own bed and roughness: its depth is MacDonald's to the
# trapezoidal rule's error in the tabulated bed (1e-5 relative)
@pytest.mark.parametrize("supercritical", [False, True])
def test_steady_flow_integrates_macdonald(tmp_path, supercritical):
    from pipeline.exact.registry import get, infer

    path, table = tmp_path / "mac.toml", tmp_path / "mac.csv"
    _scene(path, table, supercritical, compare="{}")
    scene = load_scene(str(path), "mac")
    assert infer(scene) == "steady_flow"
    sol = get("steady_flow")
    p = sol.resolve(scene)
    assert p.branch == ("supercritical" if supercritical else "subcritical")
    x = np.linspace(0.0, L, 1001)
    h, u, _ = sol.profiles(p, x, 0.0)
    he = _macdonald(x, supercritical)[0]
    assert np.max(np.abs(h / he - 1.0)) < 1e-5
    assert np.allclose(h * u, Q, rtol=1e-12)


def test_steady_flow_refuses_a_flow_that_turns_critical(tmp_path):
    from pipeline.exact.registry import ParameterError, get

    path, table = tmp_path / "mac.toml", tmp_path / "mac.csv"
    _scene(path, table, compare="{}")
    # a supercritical inflow 0.5 m deep into this mild channel rises to the critical depth
    # downstream (an M3 curve ending in a jump)
    scene = load_scene(str(path), "mac", ["boundary.left.depth=0.5"])
    with pytest.raises(ParameterError, match="turns critical near x"):
        get("steady_flow").resolve(scene)


@pytest.mark.parametrize("supercritical", [False, True])
def test_sph_runs_judged_by_the_steady_flow(tmp_path, supercritical):
    """The SPH runs started on the exact state stay on it: measured at dx = 5 m, t = 1000 s,
    rel. L1 of depth 1.6e-3 (subcritical, as by the reference table) and 9.8e-4
    (supercritical; 4.1e-4 at dx = 2.5 m), the largest errors within 3 dx of the ends."""
    path, table = tmp_path / "mac.toml", tmp_path / "mac.csv"
    _scene(path, table, supercritical, compare='{exact = "steady_flow"}')
    scene = load_scene(str(path), "mac")
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert r["l1_h"] < 3e-3 and r["l1_u"] < 3e-3, (r["l1_h"], r["l1_u"])
    if not supercritical:       # the same run judged by the table of MacDonald's formula
        by_table = load_scene(str(path), "mac", [f'compare={{exact="reference", file="{table}"}}'])
        (ref,) = run_metrics(paths["summary"].parent, by_table).values()
        assert r["l1_h"] == pytest.approx(ref["l1_h"], abs=1e-4)
        assert r["linf_h"] == pytest.approx(ref["linf_h"], abs=1e-4)


def test_steady_flow_towards_minus_x_judged_in_the_mirror(tmp_path):
    from pipeline.exact.registry import get, infer

    sol = get("steady_flow")
    x = np.linspace(0.0, L, 501)
    got = {}
    for mirrored in (False, True):
        d = tmp_path / str(mirrored)
        d.mkdir()
        _scene(d / "mac.toml", d / "mac.csv", compare="{}", mirrored=mirrored)
        scene = load_scene(str(d / "mac.toml"), "mac")
        assert infer(scene) == "steady_flow"
        p = sol.resolve(scene)
        assert p.direction == (-1 if mirrored else 1) and p.q == Q
        got[mirrored] = sol.profiles(p, x, 0.0)[:2]
    # alike to the integration's accuracy against the tabulated bed (its adaptive steps meet
    # the table's kinks at mirrored positions, in floating point: 2.4e-7 m apart at most)
    assert np.allclose(got[True][0], got[False][0][::-1], rtol=1e-6)
    assert np.allclose(got[True][1], -got[False][1][::-1], rtol=1e-6)
    scene = load_scene(str(tmp_path / "True" / "mac.toml"), "mac", ['compare={exact="steady_flow"}'])
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert r["l1_h"] < 3e-3 and r["l1_u"] < 3e-3, (r["l1_h"], r["l1_u"])


@pytest.mark.parametrize("supercritical", [False, True])
def test_steady_flow_in_a_plane_channel(tmp_path, supercritical):
    """The same channels 30 m wide in the plane (the bed a table in x only): every grid row
    judged against the line's steady flow. Measured at dx = 10 m: L1 of depth 2.6e-3 /
    2.0e-3; the line's bound (3e-3 at dx = 5 m, first order at the ends) doubled for the
    doubled spacing. No cross-channel flow but round-off."""
    from pipeline.exact.registry import infer

    path, table = tmp_path / "mac.toml", tmp_path / "mac.csv"
    _scene(path, table, supercritical, compare="{}")
    path.write_text(path.read_text().replace("domain = {x = [0.0, 1000.0],",
                                             "domain = {x = [0.0, 1000.0], y = [0.0, 30.0],"))
    scene = load_scene(str(path), "mac", ["numerics.dx=10.0", "output.grid_dx=5.0"])
    assert infer(scene) == "steady_flow"
    paths = run_to_files(scene, str(tmp_path / "run"), progress=False)
    (r,) = run_metrics(paths["summary"].parent, scene).values()
    assert r["exact"] == "steady_flow"
    assert r["l1_h"] < 6e-3 and r["l1_u"] < 6e-3, (r["l1_h"], r["l1_u"])
    assert r["linf_v"] < 1e-10

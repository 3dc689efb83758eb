"""Scenario files: loading, validation messages, overrides, keys, fields and sweeps."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.scenario import (
    ScenarioError,
    Scene,
    evaluate,
    expand_sweep,
    initial_tracer,
    initial_water,
    load_scenario,
    load_scene,
    region_mask,
)
from pipeline.scenario.formula import FormulaError, check_formula

ROOT = Path(__file__).resolve().parents[1]
CASE5 = ROOT / "scenarios" / "case5_dambreak.toml"

BASE = """\
title = "test scene"
description = "first"

[[case]]
name = "a"
[case.domain]
x = [0.0, 10.0]
left = "wall"
right = "wall"
[case.bed]
elevation = 0.0
manning_n = 0.0
[[case.water]]
x = [0.0, 5.0]
depth = 1.0
[case.tracer.C]
Du = 0.0
[[case.tracer.C.initial]]
x = [0.0, 5.0]
value = 1.0
[case.numerics]
dx = 0.5
[case.output]
times = [1.0]
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def error_of(fn, *args, **kw) -> str:
    with pytest.raises(ScenarioError) as info:
        fn(*args, **kw)
    return str(info.value)


# --------------------------------------------------------------------------- shipped file

def test_shipped_case5_loads():
    sf = load_scenario(CASE5)
    assert list(sf.cases) == ["dry_bed", "wet_bed", "wet_bed_du100"]
    assert set(sf.sweeps) == {"dx", "dx_wet", "dx_wet_fine", "cfl"}
    for name, scene in sf.cases.items():
        assert isinstance(scene, Scene)
        assert scene.name == name
        assert scene.scenario == "case5_dambreak"
        assert scene.ndim == 1
        assert scene.has_tracer and scene.tracer_names == ("C",)
        assert scene.domain.left == scene.domain.right == "wall"
        assert scene.bed.elevation == 0.0 and scene.bed.manning_n == 0.0
        assert scene.numerics.cfl == 0.25
        assert len(scene.key()) == 16

    dry = sf.cases["dry_bed"]
    assert dry.domain.x == (0.0, 50.0)
    assert dry.numerics.dx == 0.5 and dry.numerics.dt_initial == 0.1
    assert dry.output.times == (2.0,) and dry.t_end == 2.0 and dry.grid_dx == 0.05
    assert dry.output_times == (0.0, 2.0)
    assert dry.tracer["C"].Du == 0.0

    wet = sf.cases["wet_bed"]
    assert wet.domain.x == (0.0, 2000.0)
    assert wet.numerics.dx == 1.0 and wet.numerics.dt_initial == 1.0
    assert wet.output.times == (50.0, 150.0)
    assert "no output time" in wet.description
    assert sf.cases["wet_bed_du100"].tracer["C"].Du == 100.0
    assert wet.key() != sf.cases["wet_bed_du100"].key()


def test_shipped_initial_fields():
    sf = load_scenario(CASE5)
    dry = sf.cases["dry_bed"]
    x = np.arange(0.25, 50.0, 0.5)
    d, u, wet = initial_water(dry, x)
    assert np.all(d[x <= 20] == 1.0) and np.all(d[x > 20] == 0.0)
    assert np.all(u == 0.0)
    assert np.array_equal(wet, x <= 20)
    c = initial_tracer(dry, "C", x)
    assert np.all(c[x <= 20] == 1.0) and np.all(c[x > 20] == 0.0)

    w = sf.cases["wet_bed"]
    x = np.array([0.0, 999.5, 1000.0, 1000.5, 2000.0])
    d, _, wet = initial_water(w, x)
    # the later region wins at the shared point x = 1000
    assert d.tolist() == [1.0, 1.0, 0.2, 0.2, 0.2]
    assert wet.all()
    assert initial_tracer(w, "C", x).tolist() == [0.7, 0.7, 0.5, 0.5, 0.5]


def test_load_scene_needs_case_when_several():
    msg = error_of(load_scene, CASE5)
    assert "case5_dambreak.toml" in msg and "dry_bed" in msg and "wet_bed" in msg
    msg = error_of(load_scene, CASE5, case="nope")
    assert "nope" in msg and "dry_bed" in msg


def test_single_case_default(tmp_path):
    scene = load_scene(write(tmp_path, BASE))
    assert scene.name == "a" and scene.scenario == "scene"
    assert scene.title == "test scene"
    assert scene.dx_b == 0.5 and scene.grid_dx == 0.5 and scene.t_end == 1.0


# --------------------------------------------------------------------------- overrides

def test_override_dotted_and_bare_leaf():
    s = load_scene(CASE5, "dry_bed", ["numerics.dx=0.25"])
    assert s.numerics.dx == 0.25
    s2 = load_scene(CASE5, "dry_bed", ["dx=0.25"])
    assert s2.numerics.dx == 0.25
    assert s.key() == s2.key()
    s3 = load_scene(CASE5, "wet_bed", {"Du": 100.0, "output.times": [10.0, 20.0]})
    assert s3.tracer["C"].Du == 100.0 and s3.output.times == (10.0, 20.0)
    # a key left at its default still resolves by its bare name
    s4 = load_scene(CASE5, "dry_bed", ["max_steps=5", "g=9.8"])
    assert s4.numerics.max_steps == 5 and s4.physics.g == 9.8
    # TOML values: strings, booleans, arrays, bare strings
    s5 = load_scene(CASE5, "dry_bed", ['left="wall"', "artificial_viscosity=false",
                                        "bed.elevation=0.01*x", "water[0].x=[0, 10]"])
    assert s5.numerics.artificial_viscosity is False
    assert s5.bed.elevation == "0.01*x"
    assert s5.water[0].x == (0.0, 10.0)


def test_override_ambiguous_and_unknown():
    msg = error_of(load_scene, CASE5, "wet_bed", ["depth=0.5"])
    assert "case5_dambreak.toml" in msg and "ambiguous" in msg
    assert "water[0].depth" in msg and "water[1].depth" in msg
    msg = error_of(load_scene, CASE5, "dry_bed", ["nosuchkey=1"])
    assert "nosuchkey" in msg and "case5_dambreak.toml" in msg
    msg = error_of(load_scene, CASE5, "dry_bed", ["dx"])
    assert "KEY=VALUE" in msg


def test_with_overrides_revalidates():
    s = load_scenario(CASE5).cases["dry_bed"]
    t = s.with_overrides({"numerics.dx": 0.125})
    assert t.numerics.dx == 0.125 and s.numerics.dx == 0.5
    assert t.key() != s.key()
    assert s.with_overrides({}).key() == s.key()
    msg = error_of(s.with_overrides, {"dx": -1.0})
    assert "case5_dambreak.toml" in msg and "numerics.dx = -1.0" in msg


# --------------------------------------------------------------------------- bad input

BAD = [
    # (replace this, with this, expected key path, expected value text)
    ("[case.numerics]\ndx = 0.5", "[case.numerics]\ndx = 0.5\ntypo = 3", "numerics.typo", "3"),
    ("dx = 0.5", "dx = -1.0", "numerics.dx", "-1.0"),
    ('left = "wall"', 'left = "open"', "domain.left", '"open"'),
    ("elevation = 0.0", 'elevation = "__import__(\'os\').system(1)"', "bed.elevation",
     "__import__"),
    ("elevation = 0.0", 'elevation = "os"', "bed.elevation", '"os"'),
    ("[[case.water]]\nx = [0.0, 5.0]", "[[case.water]]\nx = [0.0, 12.0]", "water[0].x",
     "[0.0, 12.0]"),
    ("depth = 1.0", 'depth = "1.0 - x"', "water[0].depth", '"1.0 - x"'),
    ("Du = 0.0", "Du = -2.0", "tracer.C.Du", "-2.0"),
    ("dx = 0.5", "dx = 20.0", "numerics.dx", "20.0"),
    ("times = [1.0]", "times = [1.0]\nt_end = 0.5", "output.times", "[1.0]"),
    ("[case.numerics]", "[case.numerics]\ncfl = 1.5", "numerics.cfl", "1.5"),
    ("[case.numerics]", "[case.numerics]\nmerge = 1.5", "numerics.merge", "mass ratio >= 2"),
    ("[case.tracer.C]", "[case.tracer.time]", "tracer.time", '"time"'),
    ("x = [0.0, 10.0]", "x = [10.0, 0.0]", "domain.x", "[10.0, 0.0]"),
    ("depth = 1.0", "depth = 1.0\nsurface = 1.0", "water[0]", "surface = 1.0"),
    ("manning_n = 0.0", "manning_n = true", "bed.manning_n", "true"),
]


@pytest.mark.parametrize("old,new,path,value", BAD)
def test_bad_input_names_file_path_and_value(tmp_path, old, new, path, value):
    assert old in BASE
    p = write(tmp_path, BASE.replace(old, new, 1), "bad_scene.toml")
    for fn in (load_scenario, load_scene):
        msg = error_of(fn, p)
        assert "bad_scene.toml" in msg, msg
        assert "case 'a'" in msg, msg
        assert path in msg, msg
        assert value in msg, msg


def test_error_message_format(tmp_path):
    p = write(tmp_path, BASE.replace("dx = 0.5", "dx = -1.0"), "fmt.toml")
    msg = error_of(load_scene, p)
    assert msg == f"{p}: case 'a': numerics.dx = -1.0: Input should be greater than 0"
    p = write(tmp_path, BASE.replace("[case.numerics]\ndx = 0.5",
                                     "[case.numerics]\ndxx = 0.5"), "fmt2.toml")
    msg = error_of(load_scene, p)
    assert "numerics.dxx = 0.5: Extra inputs are not permitted (did you mean 'dx'?)" in msg
    assert "numerics.dx: Field required" in msg
    assert len(msg.splitlines()) == 2


def test_error_from_defaults_says_so(tmp_path):
    text = BASE.replace('description = "first"',
                        'description = "first"\n[defaults]\nphysics.g = -9.81')
    msg = error_of(load_scenario, write(tmp_path, text))
    assert "physics.g = -9.81 (set in [defaults])" in msg


def test_toml_syntax_error_and_missing_file(tmp_path):
    p = write(tmp_path, BASE.replace("dx = 0.5", "dx = = 0.5"), "broken.toml")
    msg = error_of(load_scenario, p)
    assert "broken.toml" in msg and "TOML" in msg and "line" in msg
    msg = error_of(load_scene, tmp_path / "missing.toml")
    assert "missing.toml" in msg


def test_file_level_errors(tmp_path):
    msg = error_of(load_scenario, write(tmp_path, "colour = 1\n" + BASE, "top.toml"))
    assert "top.toml" in msg and "colour = 1" in msg and "Extra inputs" in msg
    msg = error_of(load_scenario, write(tmp_path, BASE + BASE.split("\n", 2)[2], "dup.toml"))
    assert "duplicate case name" in msg
    msg = error_of(load_scenario, write(tmp_path, 'title = "x"\n', "nocase.toml"))
    assert "nocase.toml" in msg and "case" in msg


def test_several_problems_one_error(tmp_path):
    text = BASE.replace("dx = 0.5", "dx = -1.0").replace("Du = 0.0", "Du = -1.0")
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, text))
    assert len(info.value.lines) == 2
    joined = "\n".join(info.value.lines)
    assert joined == str(info.value)
    assert "numerics.dx = -1.0" in joined and "tracer.C.Du = -1.0" in joined


# --------------------------------------------------------------------------- keys

def test_key_changes_with_parameters_not_description(tmp_path):
    a = load_scene(write(tmp_path, BASE, "k1.toml"))
    b = load_scene(write(tmp_path, BASE.replace('"first"', '"second"'), "k1.toml"))
    assert b.description == "second"
    assert a.key() == b.key() and a.canonical_json() == b.canonical_json()
    c = load_scene(write(tmp_path, BASE.replace("dx = 0.5", "dx = 5e-1"), "k1.toml"))
    assert a.key() == c.key()
    d = load_scene(write(tmp_path, BASE.replace("dx = 0.5", "dx = 0.25"), "k1.toml"))
    assert a.key() != d.key()
    # an explicit default is the same scene as an omitted one
    e = load_scene(write(tmp_path, BASE.replace("dx = 0.5", "dx = 0.5\ncfl = 0.25"), "k1.toml"))
    assert a.key() == e.key()
    f = load_scene(write(tmp_path, BASE.replace("times = [1.0]", "times = [1]\nt_end = 1.0"),
                         "k1.toml"))
    assert a.key() == f.key()
    # formulas are compared in a normalised spelling
    g = load_scene(write(tmp_path, BASE.replace("elevation = 0.0", 'elevation = "0.5*x"'),
                         "k1.toml"))
    h = load_scene(write(tmp_path, BASE.replace("elevation = 0.0", 'elevation = "5e-1 * x"'),
                         "k1.toml"))
    assert g.key() == h.key() != a.key()
    assert "description" not in a.params() and "title" not in a.params()
    assert a.params()["numerics"]["dx"] == 0.5


def test_key_includes_version(monkeypatch, tmp_path):
    import pipeline

    a = load_scene(write(tmp_path, BASE))
    k = a.key()
    monkeypatch.setattr(pipeline, "__version__", "999.0")
    assert a.key() != k


# --------------------------------------------------------------------------- fields

def test_formula_evaluation():
    x = np.linspace(0.0, 20.0, 201)
    b = evaluate("where((x>8)&(x<12), 0.2 - 0.05*(x-10)**2, 0.0)", x)
    expect = np.where((x > 8) & (x < 12), 0.2 - 0.05 * (x - 10) ** 2, 0.0)
    np.testing.assert_allclose(b, expect, rtol=0, atol=1e-15)
    np.testing.assert_allclose(evaluate("0.2 - 0.05*(x-10)**2", x), 0.2 - 0.05 * (x - 10) ** 2)
    np.testing.assert_allclose(evaluate("sin(pi*x/20)", x), np.sin(np.pi * x / 20))
    # chained comparisons, and/or, if-else and integer division are made numexpr-safe
    np.testing.assert_allclose(evaluate("1 if 8 < x < 12 else 0", x), ((x > 8) & (x < 12)) * 1.0)
    np.testing.assert_allclose(evaluate("x > 8 and x < 12", x), ((x > 8) & (x < 12)) * 1.0)
    assert evaluate("1/2", x)[0] == 0.5
    assert evaluate(0.3, x).shape == x.shape and np.all(evaluate(0.3, x) == 0.3)
    assert evaluate("pi", np.zeros(3)).tolist() == [np.pi] * 3
    assert float(evaluate("2*x", 1.5)) == 3.0
    np.testing.assert_allclose(evaluate("x + y", x, y=1.0), x + 1.0)


@pytest.mark.parametrize("expr", [
    "__import__('os')", "os", "os.system('ls')", "x.__class__", "open('f')", "lambda: 1",
    "[x]", "'a'", "sum(x)", "x[0]", "eval('1')", "", "x +",
])
def test_formula_forbidden(expr):
    with pytest.raises(FormulaError):
        check_formula(expr)
    with pytest.raises(FormulaError):
        evaluate(expr, np.zeros(3))


def test_formula_y_in_1d():
    with pytest.raises(FormulaError, match="y"):
        evaluate("x + y", np.zeros(3))


def test_table_interpolates():
    table = {"x": [0.0, 10.0, 20.0], "value": [0.0, 1.0, 0.0]}
    x = np.array([-5.0, 0.0, 5.0, 10.0, 15.0, 20.0, 25.0])
    assert evaluate(table, x).tolist() == [0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0]


def test_table_in_scene(tmp_path):
    text = BASE.replace("elevation = 0.0", "elevation = {x = [0.0, 10.0], value = [1.0, 0.0]}")
    s = load_scene(write(tmp_path, text))
    from pipeline.scenario import bed_elevation

    assert bed_elevation(s, np.array([0.0, 2.5, 10.0])).tolist() == [1.0, 0.75, 0.0]
    text = BASE.replace("elevation = 0.0", "elevation = {x = [0.0, 5.0], value = [1.0, 0.0]}")
    msg = error_of(load_scene, write(tmp_path, text))
    assert "bed.elevation.x" in msg and "cover" in msg
    text = BASE.replace("elevation = 0.0", "elevation = {x = [0.0, 10.0, 5.0], value = [1, 0, 1]}")
    msg = error_of(load_scene, write(tmp_path, text))
    assert "bed.elevation.x" in msg and "increasing" in msg


def test_surface_region(tmp_path):
    text = BASE.replace("elevation = 0.0", 'elevation = "0.1*x"').replace(
        "depth = 1.0", "surface = 0.3")
    s = load_scene(write(tmp_path, text))
    x = np.array([0.0, 1.0, 2.0, 4.0, 6.0])
    d, u, wet = initial_water(s, x)
    np.testing.assert_allclose(d, [0.3, 0.2, 0.1, 0.0, 0.0], atol=1e-15)
    assert wet.tolist() == [True, True, True, False, False]


def test_region_mask_inclusive():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    assert region_mask((1.0, 2.0), x).tolist() == [False, True, True, False]


# --------------------------------------------------------------------------- sweeps

SWEEPS = """
[[sweep]]
name = "dx"
[sweep.values]
"numerics.dx" = [0.5, 0.25, 0.125]

[[sweep]]
name = "pair"
mode = "zip"
[sweep.values]
dx = [0.5, 0.25]
Du = [0.0, 1.0]

[[sweep]]
name = "grid"
[sweep.values]
dx = [0.5, 0.25]
"tracer.C.Du" = [0.0, 1.0, 2.0]
"""


def test_sweep_expansion(tmp_path):
    sf = load_scenario(write(tmp_path, BASE + SWEEPS))
    runs = expand_sweep(sf, "dx")
    assert [r[0] for r in runs] == ["a"] * 3
    assert [r[1] for r in runs] == [{"numerics.dx": v} for v in (0.5, 0.25, 0.125)]
    assert [r[2].numerics.dx for r in runs] == [0.5, 0.25, 0.125]
    assert len({r[2].key() for r in runs}) == 3

    pair = expand_sweep(sf, "pair")
    assert [(r[2].numerics.dx, r[2].tracer["C"].Du) for r in pair] == [(0.5, 0.0), (0.25, 1.0)]
    assert pair[0][1] == {"numerics.dx": 0.5, "tracer.C.Du": 0.0}

    grid = expand_sweep(sf, "grid")
    assert len(grid) == 6
    assert [(r[2].numerics.dx, r[2].tracer["C"].Du) for r in grid][:3] == [
        (0.5, 0.0), (0.5, 1.0), (0.5, 2.0)]

    msg = error_of(expand_sweep, sf, "nope")
    assert "nope" in msg and "dx" in msg


def test_shipped_sweeps():
    sf = load_scenario(CASE5)
    runs = expand_sweep(sf, "dx")
    assert [(c, s.numerics.dx) for c, _, s in runs] == [
        ("dry_bed", 0.5 / 2 ** k) for k in range(8)]        # 0.5 m halved seven times
    wet = expand_sweep(sf, "dx_wet")
    assert {c for c, _, _ in wet} == {"wet_bed", "wet_bed_du100"} and len(wet) == 6


def test_sweep_errors(tmp_path):
    bad_zip = BASE + '[[sweep]]\nname = "z"\nmode = "zip"\n[sweep.values]\ndx = [0.5, 0.25]\nDu = [0.0]\n'
    msg = error_of(load_scenario, write(tmp_path, bad_zip, "zip.toml"))
    assert "zip.toml" in msg and "sweep 'z'" in msg and "equal length" in msg

    bad_val = BASE + '[[sweep]]\nname = "v"\n[sweep.values]\ndx = [0.5, -0.25]\n'
    msg = error_of(load_scenario, write(tmp_path, bad_val, "val.toml"))
    assert "sweep 'v'" in msg and "numerics.dx = -0.25" in msg

    bad_case = BASE + '[[sweep]]\nname = "c"\ncases = ["b"]\n[sweep.values]\ndx = [0.5]\n'
    msg = error_of(load_scenario, write(tmp_path, bad_case, "case.toml"))
    assert "sweep 'c'" in msg and "b" in msg

    bad_mode = BASE + '[[sweep]]\nname = "m"\nmode = "cartesian"\n[sweep.values]\ndx = [0.5]\n'
    msg = error_of(load_scenario, write(tmp_path, bad_mode, "mode.toml"))
    assert "mode = \"cartesian\"" in msg


def test_a_dx_too_fine_for_this_machine_is_a_validation_error(monkeypatch):
    """The particle count and a memory estimate, named on numerics.dx, before any run."""
    import pipeline.scenario.resources as resources

    monkeypatch.setattr(resources, "physical_memory", lambda: 2 ** 30)   # 1 GiB
    with pytest.raises(ScenarioError) as exc:
        load_scene(CASE5, "dry_bed", ["numerics.dx=1e-5"])        # 50 m / 1e-5 m
    msg = str(exc.value)
    assert "numerics.dx" in msg and "5,000,000 particles" in msg and "GiB" in msg
    assert load_scene(CASE5, "dry_bed", ["numerics.dx=1e-3"]).numerics.dx == 1e-3


@pytest.mark.parametrize("key, value", [("boundary.left.discharge", -0.18),
                                        ("boundary.left.discharge", "0.18 - 0.01 * t")])
def test_an_inflow_flowing_out_is_a_validation_error(key, value):
    """Case 4's left inflow imposes a discharge along +x: a negative one (at once, or
    later in the run) names the key, the value and the time."""
    bump = ROOT / "scenarios" / "case4_bump.toml"
    with pytest.raises(ScenarioError) as exc:
        load_scene(bump, None, [f"{key}={value!r}" if isinstance(value, str) else f"{key}={value}"])
    msg = str(exc.value)
    assert "boundary.left.discharge" in msg and "into the domain" in msg and "at t =" in msg

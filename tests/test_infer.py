"""Scenes that name no exact solution are judged by the one they evidently are
(``registry.infer``: each solution's ``detect`` on the scene's sampled initial state, then
its parameters resolved). Every shipped case that names a solution is recognised as that
solution with its ``[case.compare]`` ignored, and a run whose scene names none is judged
by the inferred one (``compare.judge_settings``, the reports' case pages)."""
import pathlib

import pytest

from pipeline.compare import run_metrics
from pipeline.exact.registry import infer
from pipeline.runner import run_to_files
from pipeline.scenario import load_scenario, load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = [(f, name) for f in sorted((ROOT / "scenarios").glob("*.toml"))
         for name in load_scenario(str(f)).cases]


@pytest.mark.parametrize("path, case", CASES, ids=[f"{p.stem}/{c}" for p, c in CASES])
def test_shipped_cases_are_recognised(path, case):
    scene = load_scene(str(path), case)
    assert infer(scene) == scene.compare.exact


@pytest.mark.parametrize("body, want", [
    # still water with a level surface over a bump, closed
    ('domain.x = [0.0, 10.0]\nbed.elevation = "0.2 * exp(-(x - 5.0)**2)"\n'
     'water = [{x = [0.0, 10.0], surface = 0.5}]', "lake_at_rest"),
    # the same water with a dry bed beside it is a dam, not a lake
    ('domain.x = [0.0, 10.0]\nwater = [{x = [0.0, 4.0], depth = 0.5}]', "ritter"),
    ('domain.x = [0.0, 10.0]\nwater = [{x = [0.0, 4.0], depth = 0.5}, {x = [4.0, 10.0], '
     'depth = 0.1}]', "stoker"),
    # colliding streams: a Riemann problem, not a dam break
    ('domain.x = [0.0, 10.0]\nwater = [{x = [0.0, 5.0], depth = 0.5, velocity = 1.0}, '
     '{x = [5.0, 10.0], depth = 0.5, velocity = -1.0}]', "riemann"),
    # a dam break over a bed with relief has no such exact solution
    ('domain.x = [0.0, 10.0]\nbed.elevation = "0.1 * x"\nwater = [{x = [0.0, 4.0], '
     'depth = 0.5}]', None),
    # a Gaussian pulse diffusing in a closed pool
    ('domain.x = [0.0, 50.0]\nwater = [{x = [0.0, 50.0], depth = 1.0}]\n'
     'tracer.C = {Du = 0.5, initial = [{x = [0.0, 50.0], value = "exp(-(x - 10.0)**2)"}]}',
     "advection_diffusion"),
    # a wet-bed dam break across a 2D channel
    ('domain = {x = [0.0, 10.0], y = [0.0, 1.0]}\nwater = [{x = [0.0, 4.0], depth = 0.5}, '
     '{x = [4.0, 10.0], depth = 0.1}]', "stoker_2d"),
    # a column narrower than the channel: Ritter on the centre line until the side waves come
    ('domain = {x = [0.0, 10.0], y = [0.0, 2.0]}\nwater = [{x = [0.0, 4.0], y = [0.5, 1.5], '
     'depth = 0.5}]', "ritter_2d"),
    # a 2D dam break over a mound: only invariants, and those only where the scene is
    # symmetric about its centre line
    ('domain = {x = [0.0, 10.0], y = [0.0, 2.0]}\nbed.elevation = "0.2 * exp(-(x - 6.0)**2 - '
     '(y - 1.0)**2)"\nwater = [{x = [0.0, 4.0], depth = 0.5}]', "invariants"),
    ('domain = {x = [0.0, 10.0], y = [0.0, 2.0]}\nbed.elevation = "0.2 * exp(-(x - 6.0)**2 - '
     '(y - 0.7)**2)"\nwater = [{x = [0.0, 4.0], depth = 0.5}]', None),
])
def test_scenes_without_compare(tmp_path, body, want):
    path = tmp_path / "s.toml"
    path.write_text(f'title = "t"\ndescription = "d"\n[[case]]\nname = "c"\n{body}\n'
                    'numerics.dx = 0.5\noutput.times = [0.5]\n')
    assert infer(load_scene(str(path), "c")) == want


def test_a_run_naming_none_is_judged_by_the_inferred_solution(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('title = "t"\ndescription = "d"\n[[case]]\nname = "c"\n'
                    'domain.x = [0.0, 100.0]\nwater = [{x = [0.0, 50.0], depth = 1.0}, '
                    '{x = [50.0, 100.0], depth = 0.5}]\nnumerics.dx = 1.0\n'
                    'output.times = [5.0]\n')
    scene = load_scene(str(path), "c")
    assert scene.compare.exact is None
    paths = run_to_files(scene, str(tmp_path), progress=False)
    rec = run_metrics(paths["summary"].parent, scene)[5.0]
    assert rec["exact"] == "stoker"
    assert abs(rec["h_m_rel_err"]) < 0.01      # judged: the middle depth of Stoker's state


def test_inference_order_does_not_depend_on_import_order():
    """A module of the general solution imported first (as a test of it does) must not put
    it before the special ones: the top hat stays the top hat."""
    import subprocess
    import sys

    code = ("import pipeline.exact.judge_profile, pipeline.exact.judge_tide\n"
            "from pipeline.scenario import load_scene\n"
            "from pipeline.exact.registry import infer\n"
            "print(infer(load_scene('scenarios/case1_tophat.toml', 'tophat')))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == "tophat"


def test_a_dam_across_a_channel_along_y(tmp_path):
    """A channel along y is judged in its transposed frame (tests/test_channel_along_y.py);
    one that cannot be turned (walls inside the box) says so."""
    from pipeline.exact.registry import ParameterError, get

    path = tmp_path / "y.toml"
    body = ('domain = {x = [0.0, 1.0], y = [0.0, 6.0]}\n'
            'water = [{x = [0.0, 1.0], y = [0.0, 2.0], depth = 0.5}, '
            '{x = [0.0, 1.0], y = [2.0, 6.0], depth = 0.1}]\n'
            'numerics.dx = 0.05\noutput.times = [0.5]\n')
    island = 'walls = [{polygon = [[0.4, 4.0], [0.6, 4.0], [0.6, 4.2], [0.4, 4.2]]}]\n'
    path.write_text(f'title = "t"\ndescription = "d"\n[[case]]\nname = "c"\n{body}'
                    f'[[case]]\nname = "island"\n{body}{island}')
    assert infer(load_scene(str(path), "c")) == "stoker_2d"
    scene = load_scene(str(path), "island")
    assert infer(scene) is None
    with pytest.raises(ParameterError, match="a channel along y is judged only"):
        get("stoker_2d").resolve(scene)

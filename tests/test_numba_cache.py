"""Stale numba caches are dropped when any source of the kernel package changes (a kernel
inlines helpers of other modules, which numba's own per-file stamp does not see)."""

from pipeline.sph import _drop_stale_caches


def test_caches_are_dropped_when_any_source_changes_and_kept_otherwise(tmp_path):
    (tmp_path / "geometry.py").write_text("x = 1\n")
    (tmp_path / "momentum.py").write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    assert _drop_stale_caches(tmp_path, also=())                   # no stamp yet: a fresh record
    built = [cache / "momentum.f-1.py311.nbi", cache / "momentum.f-1.py311.1.nbc"]
    for f in built:
        f.write_bytes(b"compiled")
    assert not _drop_stale_caches(tmp_path, also=())               # same sources: kept
    assert all(f.exists() for f in built)
    (tmp_path / "geometry.py").write_text("x = 3\n")      # only the inlined helper changed
    assert _drop_stale_caches(tmp_path, also=())
    assert not any(f.exists() for f in built)
    assert not _drop_stale_caches(tmp_path, also=())


def test_the_caches_of_kernels_elsewhere_that_inline_the_helpers_go_too(tmp_path):
    """``simulation.checks`` inlines ``geometry.finite`` and ``speed`` and caches in its own
    package: an edit of the helpers alone drops its build as well."""
    sph, other = tmp_path / "sph", tmp_path / "simulation"
    (sph / "__pycache__").mkdir(parents=True)
    (other / "__pycache__").mkdir(parents=True)
    (sph / "geometry.py").write_text("x = 1\n")
    assert _drop_stale_caches(sph, also=(other,))
    built = other / "__pycache__" / "checks.f-9.py311.1.nbc"
    built.write_bytes(b"compiled")
    assert not _drop_stale_caches(sph, also=(other,))     # same sources: kept
    assert built.exists()
    (sph / "geometry.py").write_text("x = 2\n")
    assert _drop_stale_caches(sph, also=(other,))
    assert not built.exists()


_RUN = r"""
import copy, hashlib
from pipeline.compare import extremes as E
from pipeline.scenario import Scene, load_scene
from pipeline.simulation import Simulation
row = [r for r in E.ROWS if r.name == "h_r / h_l = 0.05"][0]
scenes = [load_scene("scenarios/case5_dambreak.toml", "wet_bed",
                     ["numerics.dx=2.0", "output.times=[40.0]"]),
          Scene.model_validate(copy.deepcopy(row.scene)),
          load_scene("scenarios/case4_bump.toml", "bump", ["numerics.dx=0.1",
                                                           "output.times=[5.0]"]),
          load_scene("scenarios/dambreak_2d.toml", "dry_bed", ["numerics.dx=0.1"]),
          load_scene("scenarios/case6_mound.toml", "du10", ["numerics.dx=0.2",
                                                           "output.times=[1.0]"])]
for scene in scenes:
    sim = Simulation(scene, progress=False)
    sim.run()
    p = sim.model.p
    print(scene.name, sim.step, hashlib.sha256(
        p.x[:p.n].tobytes() + p.v[:p.n].tobytes() + p.rho[:p.n].tobytes()
        + p.h[:p.n].tobytes() + p.conc[:, :p.n].tobytes()).hexdigest())
"""


def test_a_fresh_build_and_the_cached_one_give_the_same_bits(tmp_path):
    """The kernels numba compiles in a process and those it loads from its cache in the
    next give the same state bit for bit, on a line and in a plane, with walls, a bed, a
    tracer and splitting (they did not while the pair loops' fast-math flags allowed
    contraction into fused multiply-adds, 5b's first density differing by 3.4e-13 at one
    particle, nor while they had 'nsz' with 'reassoc': every one of these scenes differed).
    A cache directory of its own makes the first run compile everything."""
    import os
    import pathlib
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[1]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "NUMBA_NUM_THREADS": "1"}
    runs = [subprocess.run([sys.executable, "-c", _RUN], cwd=root, env=env, capture_output=True,
                           text=True, check=True).stdout.split() for _ in range(2)]
    assert any((tmp_path / "cache").rglob("*.nbc"))       # the second run had a cache to load
    assert runs[0] == runs[1]

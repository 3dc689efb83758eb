"""SPH shallow-water equations coupled to the advection-diffusion equation.

Layout (dependencies point one way):
scenario -> sph -> simulation -> output -> sweep -> compare -> report; ``exact`` holds
the analytic solutions used by ``compare`` and the tests.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("pipeline")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.3.2"

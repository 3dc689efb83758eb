"""Write an example terrain as CF netCDF: the conical mound of case 6 on a grid.

    python data/terrain/make_mound.py [OUT.nc] [--dx 0.05]

The file (default ``data/terrain/mound.nc``, not committed) has 1D coordinates ``x`` and
``y`` (m) and the bed elevation ``b(y, x) = max(1 - r, 0)``, ``r`` the distance from
(12, 2.5) m, over the case 6 box [0, 25] x [0, 5] m. A 2D scene reads it with

    [case.bed]
    elevation = {file = "../data/terrain/mound.nc", variable = "b"}

(the path relative to the scenario file).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def mound(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The case 6 mound on the grid ``(y, x)``, m."""
    gx, gy = np.meshgrid(x, y)
    return np.maximum(1.0 - np.hypot(gx - 12.0, gy - 2.5), 0.0)


def write(path: Path, dx: float = 0.05) -> Path:
    import netCDF4

    x = np.linspace(0.0, 25.0, int(round(25.0 / dx)) + 1)
    y = np.linspace(0.0, 5.0, int(round(5.0 / dx)) + 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    with netCDF4.Dataset(path, "w") as ds:
        ds.Conventions = "CF-1.11"
        ds.title = "Case 6 conical mound (example terrain)"
        ds.source = "data/terrain/make_mound.py"
        ds.createDimension("y", len(y))
        ds.createDimension("x", len(x))
        for name, vals, axis in (("x", x, "X"), ("y", y, "Y")):
            v = ds.createVariable(name, "f8", (name,))
            v.units = "m"
            v.axis = axis
            v.standard_name = f"projection_{name}_coordinate"
            v.long_name = f"{name} (local Cartesian)"
            v[:] = vals
        b = ds.createVariable("b", "f8", ("y", "x"))
        b.units = "m"
        b.long_name = "bed elevation"
        b[:] = mound(x, y)
    return path


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(Path(__file__).with_name("mound.nc")))
    ap.add_argument("--dx", type=float, default=0.05, help="grid spacing, m")
    a = ap.parse_args(argv)
    print(write(Path(a.out), a.dx))


if __name__ == "__main__":
    main()

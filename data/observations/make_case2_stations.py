"""Write case2_stations.csv: synthetic station observations for paper case 2.

C(t) at the stations x = 3000 m and x = 4500 m, t = 0, 200, ..., 9600 s, from the exact
solution ``pipeline.exact.unit_step`` (step inflow C = 1 at x = 0 plus the initial slug
C = 1 on [0, 1000] m) with u = 0.5 m/s and a stated Du = 3.0 m^2/s. No noise is added.

    /work/main/.venv/bin/python data/observations/make_case2_stations.py
"""
from pathlib import Path

import numpy as np

from pipeline.exact import unit_step

DU = 3.0          # m^2/s, the "true" diffusivity the calibration should recover
U = 0.5           # m/s
STATIONS = (3000.0, 4500.0)
TIMES = np.arange(0.0, 9600.0 + 1.0, 200.0)
OUT = Path(__file__).with_name("case2_stations.csv")


def main(path=OUT):
    lines = [f"# made by make_case2_stations.py from pipeline.exact.unit_step with "
             f"Du = {DU} m^2/s, u = {U} m/s, C_boundary = 1, slug C = 1 on [0, 1000] m; "
             f"t in s, x in m, C dimensionless",
             "t,x,C"]
    for x in STATIONS:
        c = np.array([float(np.asarray(unit_step(np.array([x]), t, U, DU))[0]) for t in TIMES])
        lines += [f"{t:.1f},{x:.1f},{ci:.10g}" for t, ci in zip(TIMES, c)]
    Path(path).write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    print(main())

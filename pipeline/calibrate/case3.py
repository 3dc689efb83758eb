"""Paper case 3: fit Du to the reported leading-edge positions of the disk tracer.

The observations (``data/observations/case3_leading_edge.csv``) are leading-edge
positions ``x_leading(t)``, not concentrations. They are passed to the generic
:func:`pipeline.calibrate.fit.calibrate` as a ``t, x, C`` table with one dummy station
(``x = 0``) whose "value" ``C`` is the leading-edge position; the forward model is the
exact :func:`pipeline.exact.disk.leading_edge`, so the misfit is the RMS of the x
differences (m) over the rows with ``t > 0`` (at ``t = 0`` the edge is ``x0 + R`` for any
Du). The paper does not define its threshold, so it is a parameter.

Where the exact centre value is below the threshold the edge does not exist; the
forward model then returns the centre ``x0 + u t`` (the limit of the edge as the centre
value falls to the threshold), which keeps the misfit continuous in Du.
"""
import math

import numpy as np
import pandas as pd

from ..exact.disk import RADIUS, X0, leading_edge
from .fit import calibrate

U_CASE3 = 2.929
THRESHOLDS = (1e-3, 1e-2, 0.05, 0.1, 0.5)


def load_leading_edges(csv):
    """The ``Du_label, t, x_leading`` table (``#`` lines are comments); adds ``Du``."""
    df = pd.read_csv(csv, comment="#", skipinitialspace=True, dtype={"Du_label": str})
    df.columns = [str(c).strip() for c in df.columns]
    need = {"Du_label", "t", "x_leading"}
    if not need <= set(df.columns):
        raise ValueError(f"{csv}: need columns {sorted(need)}, found {list(df.columns)}")
    df["Du_label"] = df["Du_label"].str.strip()
    df["Du"] = df["Du_label"].astype(float)
    return df


def forward_leading_edge(Du, times, stations, threshold, u=U_CASE3):
    """``(len(times), len(stations))`` exact leading edges (every column the same)."""
    pred = np.empty((len(times), len(stations)))
    for i, t in enumerate(times):
        xe = leading_edge(float(t), u, float(Du), threshold)
        pred[i] = X0 + u * float(t) if math.isnan(xe) else xe
    return pred


def _as_obs(series):
    s = series[series["t"] > 0]
    return pd.DataFrame({"t": s["t"].to_numpy(float), "x": 0.0,
                         "C": s["x_leading"].to_numpy(float)})


def calibrate_case3(obs_csv, threshold=0.01, u=U_CASE3, bounds=(1.0, 1e6), Du_label=1e5,
                    coarse=13, **kw):
    """Fit Du (m^2/s) to the ``Du_label`` series (default the paper's Du = 1e5 one).

    Returns a :class:`CalibrationResult`; its misfit is the RMS leading-edge
    difference (m). ``kw`` goes to :func:`calibrate`.
    """
    df = load_leading_edges(obs_csv)
    series = df[np.isclose(df["Du"], float(Du_label))]
    if series.empty:
        raise ValueError(f"{obs_csv}: no rows with Du_label = {Du_label}")

    def fw(Du, times, stations):
        return forward_leading_edge(Du, times, stations, threshold, u)

    res = calibrate(_as_obs(series), fw, bounds=bounds, coarse=coarse, **kw)
    res.details.update(threshold=threshold, u=u, Du_label=float(Du_label),
                       misfit_label=f"RMS misfit of the leading-edge position x (m), "
                                    f"threshold C = {threshold:g}")
    return res


def threshold_study(obs_csv, thresholds=THRESHOLDS, **kw):
    """``{threshold: CalibrationResult}`` of :func:`calibrate_case3` per threshold."""
    return {th: calibrate_case3(obs_csv, threshold=th, **kw) for th in thresholds}


def du0_differences(obs_csv, u=U_CASE3):
    """The paper's Du = 0 edges against the exact ``x0 + u t + R``: DataFrame
    ``t, x_paper, x_exact, diff`` (``diff = x_paper - x_exact``, m)."""
    df = load_leading_edges(obs_csv)
    s = df[df["Du"] == 0.0]
    t = s["t"].to_numpy(float)
    exact = X0 + u * t + RADIUS
    xp = s["x_leading"].to_numpy(float)
    return pd.DataFrame({"t": t, "x_paper": xp, "x_exact": exact, "diff": xp - exact})

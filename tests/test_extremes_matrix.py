"""The extremes matrix (issue 9): every row of ``pipeline.compare.extremes.ROWS`` runs and
meets its check against an exact solution or an invariant (or stops with the clear error
its row allows). The slow rows (1e5 particles, 1e6 steps, the 2D pool at Du = 1e8 on the
Chebyshev path) run with ``-m slow``; the known failures (rows tagged ``known_failure``,
with their ``reason``) are kept as strict xfails so that they are seen, and noticed when
they are fixed.
"""
import numpy as np
import pytest

from pipeline.compare import extremes as E


def _param(row):
    marks = []
    if row.slow:
        marks.append(pytest.mark.slow)
    if row.tags.get("known_failure"):
        marks.append(pytest.mark.xfail(strict=True, reason=row.tags.get("reason", "known failure")))
    return pytest.param(row, marks=marks, id=f"{row.group}: {row.name}")


@pytest.mark.parametrize("row", [_param(r) for r in E.ROWS])
def test_row(row):
    v = E.run_row(row)
    assert v.ok, v.measured


def test_pool_exact_series_is_the_step_and_keeps_the_mean():
    x = np.linspace(0.25, 49.75, 100)
    c0 = E.pool_exact(x, 0.0, 1.0, modes=200_001)
    assert np.all(np.abs(c0[(x < 24.0)] - 1.0) < 1e-3) and np.all(np.abs(c0[x > 26.0]) < 1e-3)
    for t in (0.1, 10.0, 1e3):
        assert abs(E.pool_exact(x, t, 1.0).mean() - 0.5) < 1e-3


def test_slope_velocity_tends_to_normal_flow():
    assert E.slope_velocity(1e4, 0.1) == pytest.approx(np.sqrt(1e-3) / 0.1, rel=1e-12)
    assert E.slope_velocity(0.01, 0.1) == pytest.approx(9.81e-5, rel=1e-4)


def test_report_page_lists_every_row_with_its_result(tmp_path, monkeypatch):
    """The page and its table: rows, checks, results; a failing row is marked and listed in
    SUMMARY.md's lines."""
    from pipeline.report.extremes_page import extremes_page

    never = E.Row("diffusion", "an impossible check", E.ROWS[0].scene,
                  lambda r, s: (False, "measured 1, bound 0"), "C below zero")
    monkeypatch.setattr(E, "ROWS", [E.ROWS[0], E.ROWS[1], never])
    path, lines, head = extremes_page(tmp_path, "fast", log=lambda m: None)
    text = path.read_text()
    assert head == "2 of 3 rows pass"
    for row in E.ROWS:
        assert row.name in text
    assert "FAIL" in text and "measured 1, bound 0" in text
    assert any("FAIL diffusion / an impossible check" in line for line in lines)
    csv = (tmp_path / "tables" / "extremes.csv").read_text()
    assert csv.count("\n") == 4
    assert extremes_page(tmp_path, "none", log=None) == (None, [], "")

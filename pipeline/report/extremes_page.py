"""The extremes-matrix page: every row of :data:`pipeline.compare.extremes.ROWS` run now,
with its check and what it measured (``extremes.html``, ``tables/extremes.csv``)."""
from __future__ import annotations

import html

from .layout import page, write

#: which rows a profile runs: none, the fast ones (the test suite's), or all
MODES = {"quick": "none", "default": "fast", "full": "all"}


def extremes_page(out_dir, mode, log):
    """Run the rows ``mode`` asks for ("fast": all but the slow ones, "all") and write the
    page; returns ``(page path, SUMMARY.md lines, headline)``, or ``(None, [], "")`` for
    "none"."""
    if mode == "none":
        return None, [], ""
    from ..compare.extremes import ROWS, matrix_table

    rows = [r for r in ROWS if mode == "all" or not r.slow]
    left_out = [r.name for r in ROWS if r not in rows]
    df = matrix_table(rows, log=log)
    tables = out_dir / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    df.to_csv(tables / "extremes.csv", index=False)
    n_pass = int((df["result"] == "pass").sum())
    parts = [
        "<p>Small scenes at the edges of the method's range (issue 9), each judged by an exact "
        "solution or an invariant. A row passes when the run meets its check, or stops with "
        "a clear error where the row allows one. The same rows are the tests of "
        "<code>tests/test_extremes_matrix.py</code>; the scenes and checks are "
        "<code>pipeline/compare/extremes.py</code>, those in a plane (the groups named "
        "2D) <code>pipeline/compare/extreme_scenes_2d.py</code>.</p>",
        f"<p><b>{n_pass} of {len(df)} rows pass.</b>"
        + (f" Left out in this profile (slow; the <code>full</code> profile runs them): "
           f"{html.escape(', '.join(left_out))}." if left_out else "") + "</p>"]
    for group, g in df.groupby("group", sort=False):
        parts.append(f"<h2>{html.escape(group)}</h2>")
        cells = []
        for r in g.itertuples():
            mark = "pass" if r.result == "pass" else '<b style="color:#b00">FAIL</b>'
            cells.append(f"<tr><td>{html.escape(r.row)}</td><td>{html.escape(r.check)}</td>"
                         f"<td>{mark}</td><td>{html.escape(str(r.measured))}</td>"
                         f"<td>{'' if r.steps is None else int(r.steps)}</td>"
                         f"<td>{r.wall_s:.2f}</td></tr>")
        parts.append('<table class="tbl"><tr><th>row</th><th>check</th><th>result</th>'
                     "<th>measured</th><th>steps</th><th>wall (s)</th></tr>"
                     + "".join(cells) + "</table>")
    path = write(out_dir / "extremes.html", page("Extremes matrix", "\n".join(parts),
                                                   "index.html"), log)
    failed = df[df["result"] != "pass"]
    head = f"{n_pass} of {len(df)} rows pass"
    lines = [f"- {head} ([extremes.html](extremes.html), tables/extremes.csv)."]
    lines += [f"  - FAIL {r.group} / {r.row}: {r.measured}" for r in failed.itertuples()]
    return path, lines, head

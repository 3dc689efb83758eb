"""What differs on a line (1D): mirror points for walls (``walls``), the bed as a line of
bottom particles (``bottom``) and the grid scatter on ``(x)`` (``scatter``). Open sections
at x = x_o are the same on a line and across a plane (``pipeline.sph.sections``). The pair terms themselves are dimension-generic
(``pipeline.sph.geometry``); a plane gets its own modules for these four things."""

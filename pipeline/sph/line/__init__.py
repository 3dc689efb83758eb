"""What differs on a line (1D): mirror points for walls (``walls``), point sections for
open boundaries (``sections``), the bed as a line of bottom particles (``bottom``) and the
grid scatter on ``(x)`` (``scatter``). The pair terms themselves are dimension-generic
(``pipeline.sph.geometry``); a plane gets its own modules for these four things."""

"""What differs in a plane (2D): mirror images across the sides of a box for walls
(``walls``), the bed as a lattice of bottom particles with the 2x2 correction matrix
(``bottom``) and the grid scatter on ``(y, x)`` (``scatter``). The pair terms are the same
as on a line (``pipeline.sph.geometry``)."""

"""Numba kernels of the SPH shallow-water + solute model (arrays in, arrays out; no I/O).

One physical term per module, with its formula and source in the docstrings:
``kernels`` (cubic spline), ``neighbours`` (cell-linked list), ``density`` (summation with
variable h by Newton-Raphson), ``momentum`` (variational pressure force and artificial
viscosity), ``bed`` (bottom particles with corrected kernels), ``friction`` (Manning),
``transport`` (solute diffusion), ``walls`` (mirror particles), ``interpolate`` (grids).
"""

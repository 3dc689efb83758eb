"""Numba kernels of the SPH shallow-water + solute model (arrays in, arrays out; no I/O).

One physical term per module, each written once for a line and a plane over the helpers of
``geometry`` (numba specialises them by the layout of the position array): ``kernels``
(cubic spline), ``neighbours`` (cell-linked list), ``density`` (summation with variable h
by Newton-Raphson), ``momentum`` (variational pressure force and artificial viscosity),
``bed`` (bed slope), ``integrate`` (leap-frog kicks and drift, Manning friction, time step),
``transport`` (solute diffusion). ``state`` declares the particle fields (units, CF
attributes) and the named tuples the kernels take. What differs per dimension lives in its
own package: ``line`` (mirror points, point sections, the bed line, the grid scatter on x).
"""

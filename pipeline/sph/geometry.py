"""Geometry of a line and of a plane, for the pair terms (numba).

Each term is written once over these helpers; numba specialises them by the layout of the
position array (``@overload`` on its type): ``x`` of shape ``(n,)`` is a line (a point is a
float, a vector a float), ``x`` of shape ``(n, 2)`` a plane (a point and a vector are
pairs ``(x, y)``). Everything that is a vector in the physics (separation, velocity,
acceleration, bed gradient) is one of these values, so a term reads as its formula:

    d = separation(pi, point(xs, j));  r = distance(d);  a = axpy(a, -m_j f, unit(d, r))

``d_m`` (the dimension) enters the smoothing-length law h = h0 (rho0 / rho)^(1/d_m), the
grad-h factor beta and the kernel normalisation; ``dim`` gives it as a compile-time
constant. The cell grid of the neighbour search (``CellGrid``: lower corner, cell width,
cells per axis) is a row of cells on a line and rows of cells in a plane: a neighbourhood
is a range of rows (one on a line), each a range of consecutive cells, whose particles are
consecutive in cell order (``row_range``, ``row_cells``, ``cell_gap``).

The plain-Python functions below are stubs that numba replaces; calling them outside a
jitted function raises. numba's on-disk cache of a kernel is keyed to the kernel's own file:
after editing a helper here, delete ``pipeline/sph/__pycache__`` (a clean checkout, as in
CI, has none).
"""
import math

from numba import types
from numba.extending import overload

_A2D = 15.0 / (7.0 * math.pi)


def _stub(name):
    def stub(*args):
        raise NotImplementedError(f"geometry.{name} is for numba-compiled code only")
    stub.__name__ = stub.__qualname__ = name
    return stub


_NAMES = ("dim point zero separation distance dot axpy quotient unit store add_to "
          "add_to_part sum_parts speed finite "
          "along_x set_along_x dilate_max "
          "kernel_norm gradient_norm smoothing_length cell_index row_range row_cells "
          "cell_gap").split()
(dim, point, zero, separation, distance, dot, axpy, quotient, unit, store, add_to,
 add_to_part, sum_parts, speed, finite,
 along_x, set_along_x, dilate_max,
 kernel_norm, gradient_norm, smoothing_length, cell_index, row_range, row_cells,
 cell_gap) = (_stub(n) for n in _NAMES)


def _plane(x):
    return isinstance(x, types.Array) and x.ndim == 2


def _line(x):
    return isinstance(x, types.Array) and x.ndim == 1


def _is_pair(v):
    return isinstance(v, types.BaseTuple)


@overload(dim, inline="always")
def _dim(x):
    """d_m, the number of space dimensions, from the position array's layout."""
    if _line(x):
        return lambda x: 1
    if _plane(x):
        return lambda x: 2


@overload(point, inline="always")
def _point(x, i):
    """Position of particle i: a float on a line, a pair in a plane."""
    if _line(x):
        return lambda x, i: x[i]
    if _plane(x):
        return lambda x, i: (x[i, 0], x[i, 1])


@overload(zero, inline="always")
def _zero(x):
    """The zero vector of the geometry of ``x``."""
    if _line(x):
        return lambda x: 0.0
    if _plane(x):
        return lambda x: (0.0, 0.0)


@overload(separation, inline="always")
def _separation(a, b):
    """a - b."""
    if _is_pair(a):
        return lambda a, b: (a[0] - b[0], a[1] - b[1])
    return lambda a, b: a - b


@overload(distance, inline="always")
def _distance(d):
    """|d| (on a line abs(d), no square root)."""
    if _is_pair(d):
        return lambda d: math.sqrt(d[0] * d[0] + d[1] * d[1])
    return lambda d: abs(d)


@overload(dot, inline="always")
def _dot(a, b):
    """a . b."""
    if _is_pair(a):
        return lambda a, b: a[0] * b[0] + a[1] * b[1]
    return lambda a, b: a * b


@overload(axpy, inline="always")
def _axpy(a, s, d):
    """a + s d (vectors a, d; scalar s)."""
    if _is_pair(a):
        return lambda a, s, d: (a[0] + s * d[0], a[1] + s * d[1])
    return lambda a, s, d: a + s * d


@overload(quotient, inline="always")
def _quotient(d, s):
    """d / s (vector d, scalar s)."""
    if _is_pair(d):
        return lambda d, s: (d[0] / s, d[1] / s)
    return lambda d, s: d / s


@overload(unit, inline="always")
def _unit(d, r):
    """d / |d| for |d| = r > 0 (on a line the sign of d, with no division)."""
    if _is_pair(d):
        def impl(d, r):
            inv = 1.0 / r
            return (d[0] * inv, d[1] * inv)
        return impl
    return lambda d, r: 1.0 if d > 0.0 else -1.0


@overload(store, inline="always")
def _store(arr, i, val):
    """arr[i] = val for a vector field (shape (n,) or (n, 2))."""
    if _plane(arr):
        def impl(arr, i, val):
            arr[i, 0] = val[0]
            arr[i, 1] = val[1]
        return impl
    if _line(arr):
        def impl(arr, i, val):
            arr[i] = val
        return impl


@overload(add_to, inline="always")
def _add_to(arr, i, s, val):
    """arr[i] += s val for a vector field."""
    if _plane(arr):
        def impl(arr, i, s, val):
            arr[i, 0] += s * val[0]
            arr[i, 1] += s * val[1]
        return impl
    if _line(arr):
        def impl(arr, i, s, val):
            arr[i] += s * val
        return impl


@overload(add_to_part, inline="always")
def _add_to_part(arr, b, i, s, val):
    """arr[b, i] += s val for a vector field split in parts along a leading axis (shape
    (B, n) or (B, n, 2): one part per block of a parallel pair loop)."""
    if isinstance(arr, types.Array) and arr.ndim == 3:
        def impl(arr, b, i, s, val):
            arr[b, i, 0] += s * val[0]
            arr[b, i, 1] += s * val[1]
        return impl
    if isinstance(arr, types.Array) and arr.ndim == 2:
        def impl(arr, b, i, s, val):
            arr[b, i] += s * val
        return impl


@overload(sum_parts)
def _sum_parts(arr, b0, b1, i):
    """The vector sum over parts b0 <= b < b1 of arr[b, i], in order of b."""
    if isinstance(arr, types.Array) and arr.ndim == 3:
        def impl(arr, b0, b1, i):
            a0 = 0.0
            a1 = 0.0
            for b in range(b0, b1):
                a0 += arr[b, i, 0]
                a1 += arr[b, i, 1]
            return (a0, a1)
        return impl
    if isinstance(arr, types.Array) and arr.ndim == 2:
        def impl(arr, b0, b1, i):
            a = 0.0
            for b in range(b0, b1):
                a += arr[b, i]
            return a
        return impl


@overload(speed, inline="always")
def _speed(v, i):
    """|v_i| of a vector field."""
    if _plane(v):
        return lambda v, i: math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
    if _line(v):
        return lambda v, i: abs(v[i])


@overload(finite, inline="always")
def _finite(v, i):
    """Whether every component of v_i is finite."""
    if _plane(v):
        # abs(a) + abs(b) is finite only if both are (no short-circuit: numba's SSA warns on it)
        return lambda v, i: math.isfinite(abs(v[i, 0]) + abs(v[i, 1]))
    if _line(v):
        return lambda v, i: math.isfinite(v[i])


@overload(along_x, inline="always")
def _along_x(a, i):
    """The x component of a_i (a position or a velocity)."""
    if _plane(a):
        return lambda a, i: a[i, 0]
    if _line(a):
        return lambda a, i: a[i]


@overload(set_along_x, inline="always")
def _set_along_x(a, i, val):
    """a_i = (val, 0): a vector along x."""
    if _plane(a):
        def impl(a, i, val):
            a[i, 0] = val
            a[i, 1] = 0.0
        return impl
    if _line(a):
        def impl(a, i, val):
            a[i] = val
        return impl


@overload(kernel_norm, inline="always")
def _kernel_norm(x, h):
    """Normalisation a_d of the cubic spline: 1/h on a line, 15/(7 pi h^2) in a plane."""
    if _line(x):
        return lambda x, h: 1.0 / h
    if _plane(x):
        return lambda x, h: _A2D / (h * h)


@overload(gradient_norm, inline="always")
def _gradient_norm(x, inv_h):
    """a_d(h) / h from 1/h, the factor of dW/dr = a_d / h dw_shape(r / h): 1/h^2 on a
    line, 15/(7 pi h^3) in a plane."""
    if _line(x):
        return lambda x, inv_h: inv_h * inv_h
    if _plane(x):
        return lambda x, inv_h: _A2D * inv_h * inv_h * inv_h


@overload(smoothing_length, inline="always")
def _smoothing_length(x, h0, rho0, rho):
    """h = h0 (rho0 / rho)^(1/d_m) (paper eq. 13)."""
    if _line(x):
        return lambda x, h0, rho0, rho: h0 * rho0 / rho
    if _plane(x):
        return lambda x, h0, rho0, rho: h0 * math.sqrt(rho0 / rho)


# ------------------------------------------------------------------ the cell grid

@overload(cell_index, inline="always")
def _cell_index(grid, p):
    """Flat index of the cell holding point p (points outside are clamped into the edge
    cells; their distances stay exact). Cells are numbered row by row (x fastest)."""
    if _is_pair(p):
        def impl(grid, p):
            nx = grid.shape[0]
            cx = _clamp(int(math.floor((p[0] - grid.lo[0]) / grid.cw)), nx)
            cy = _clamp(int(math.floor((p[1] - grid.lo[1]) / grid.cw)), grid.shape[1])
            return cy * nx + cx
        return impl

    def impl(grid, p):
        return _clamp(int(math.floor((p - grid.lo[0]) / grid.cw)), grid.shape[0])
    return impl


def _clamp(c, nc):
    pass


@overload(_clamp, inline="always")
def _clamp_impl(c, nc):
    def impl(c, nc):
        if c < 0:
            return 0
        if c >= nc:
            return nc - 1
        return c
    return impl


@overload(row_range, inline="always")
def _row_range(grid, p, radius):
    """First and last row of cells within ``radius`` of p (one row, 0, on a line)."""
    if _is_pair(p):
        def impl(grid, p, radius):
            ny = grid.shape[1]
            r0 = int(math.floor((p[1] - radius - grid.lo[1]) / grid.cw))
            r1 = int(math.floor((p[1] + radius - grid.lo[1]) / grid.cw))
            return max(r0, 0), min(r1, ny - 1)
        return impl
    return lambda grid, p, radius: (0, 0)


@overload(row_cells, inline="always")
def _row_cells(grid, p, radius, row):
    """First and last flat cell index of ``row`` within ``radius`` of p along x."""
    def impl(grid, p, radius, row):
        px = _px(p)
        nx = grid.shape[0]
        c0 = int(math.floor((px - radius - grid.lo[0]) / grid.cw))
        c1 = int(math.floor((px + radius - grid.lo[0]) / grid.cw))
        return row * nx + max(c0, 0), row * nx + min(c1, nx - 1)
    return impl


def _px(p):
    pass


@overload(_px, inline="always")
def _px_impl(p):
    if _is_pair(p):
        return lambda p: p[0]
    return lambda p: p


def _axis_gap(pk, c, lo, cw, nc):
    pass


@overload(_axis_gap, inline="always")
def _axis_gap_impl(pk, c, lo, cw, nc):
    def impl(pk, c, lo, cw, nc):
        # the edge cells also hold any particle clamped into them: no gap there
        if c == 0 or c == nc - 1:
            return 0.0
        left = lo + c * cw
        if pk < left:
            return left - pk
        right = left + cw
        if pk > right:
            return pk - right
        return 0.0
    return impl


@overload(cell_gap, inline="always")
def _cell_gap(grid, p, c):
    """Distance from p to the nearest point of cell c (0 inside it)."""
    if _is_pair(p):
        def impl(grid, p, c):
            nx = grid.shape[0]
            cy = c // nx
            gx = _axis_gap(p[0], c - cy * nx, grid.lo[0], grid.cw, nx)
            gy = _axis_gap(p[1], cy, grid.lo[1], grid.cw, grid.shape[1])
            return math.sqrt(gx * gx + gy * gy)
        return impl
    return lambda grid, p, c: _axis_gap(p, c, grid.lo[0], grid.cw, grid.shape[0])


@overload(dilate_max)
def _dilate_max(grid, hmax, reach, spread, lane):
    """reach[c] = the largest h of any particle whose support (2 h) can reach cell c: each
    cell's hmax spread over the cells within k(hmax) = ceil(2 hmax / cw) + 1 of it (a box of
    cells). A pair loop searching 2 max(h_i, reach[cell of i]) around i finds every j with
    r < 2 max(h_i, h_j), without the domain-wide largest h.

    On a line, one pass of ``_spread_line`` (O(cells) whatever k; ``spread`` and ``lane``
    hold its queue).
    In a plane the box is spread by rows, then by columns (``spread`` holds the first
    pass), each source cell writing its 2 k + 1 neighbours along the axis (k is 3-4 cells
    for most, and the cells are walked in memory order): exact, because k grows with h,
    so the largest value a cell receives along its row also carries the widest reach
    along the column."""
    if grid.types[2].count == 1:
        def impl(grid, hmax, reach, spread, lane):
            _spread_line(hmax, reach, spread, lane, grid.shape[0], grid.cw)
        return impl

    def impl(grid, hmax, reach, spread, lane):
        nx = grid.shape[0]
        ny = grid.shape[1]
        _spread_max(hmax, spread, nx, ny, grid.cw, 0)      # along each row (x)
        _spread_max(spread, reach, nx, ny, grid.cw, 1)     # then along each column (y)
    return impl


def _spread_max(src, dst, nx, ny, cw, axis):
    pass


@overload(_spread_max)
def _spread_max_impl(src, dst, nx, ny, cw, axis):
    def impl(src, dst, nx, ny, cw, axis):
        """dst[c'] = the largest src[c] with c' within k(src[c]) cells of c along ``axis``
        (0: x, 1: y), k(h) = ceil(2 h / cw) + 1."""
        dst[:] = 0.0
        stride = 1 if axis == 0 else nx
        length = nx if axis == 0 else ny
        for c in range(nx * ny):
            hc = src[c]
            if hc <= 0.0:
                continue
            cy = c // nx
            a = c - cy * nx if axis == 0 else cy
            k = int(math.ceil(2.0 * hc / cw)) + 1
            for t in range(max(0, a - k), min(length, a + k + 1)):
                d = c + (t - a) * stride
                if hc > dst[d]:
                    dst[d] = hc
    return impl


def _spread_line(src, dst, vals, reach, length, cw):
    pass


@overload(_spread_line, inline="always")
def _spread_line_impl(src, dst, vals, reach, length, cw):
    def impl(src, dst, vals, reach, length, cw):
        """On a line of cells: dst[t] = the largest src[t'] with |t - t'| <= k(src[t']),
        k(h) = ceil(2 h / cw) + 1 (0 where none), in two sweeps (from the left, then from
        the right) of a queue of the cells still in reach (their values in ``vals``, the
        last position each reaches in ``reach``): its values fall and its reaches grow
        from front to back, because k grows with h (a newer, larger value reaches farther
        and retires every smaller one before it)."""
        for sweep in range(2):
            head = 0
            tail = 0
            for u in range(length):
                c = u if sweep == 0 else length - 1 - u
                v = src[c]
                if v > 0.0:
                    e = u + int(math.ceil(2.0 * v / cw)) + 1
                    while tail > head and vals[tail - 1] <= v:
                        tail -= 1            # no larger, and reaching no farther: retired
                    if tail == head or e > reach[tail - 1]:
                        vals[tail] = v
                        reach[tail] = e
                        tail += 1
                while tail > head and reach[head] < u:
                    head += 1
                best = vals[head] if tail > head else 0.0
                if sweep == 0 or best > dst[c]:
                    dst[c] = best
    return impl

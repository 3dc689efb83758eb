"""Spatial fields of a scene: numbers, formulas in ``x`` (and ``y``), and tables.

A *field spec* is one of

* a number: the field is constant;
* a formula string, e.g. ``"where((x > 8) & (x < 12), 0.2 - 0.05*(x - 10)**2, 0.0)"``,
  evaluated with numexpr (never with Python's ``eval``) after its syntax tree has been
  checked against an allow-list: variables ``x`` (and ``y``), the constant ``pi``,
  numbers, arithmetic, comparisons, ``&``, ``|``, ``~`` and the functions in
  :data:`FUNCTIONS`;
* a table ``{x = [...], value = [...]}`` (``x`` strictly increasing), interpolated
  linearly.

Public helpers: :func:`evaluate`, :func:`check_formula`, :func:`canonical_formula`,
:func:`region_mask`, :func:`bed_elevation`, :func:`manning_n`, :func:`initial_water`,
:func:`initial_tracer`.
"""
from __future__ import annotations

import ast
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Mapping

import numexpr
import numpy as np
from numexpr import expressions as _ne_expressions

if TYPE_CHECKING:  # pragma: no cover
    from .model import Scene

__all__ = [
    "FUNCTIONS",
    "VARIABLES",
    "CONSTANTS",
    "FormulaError",
    "check_formula",
    "canonical_formula",
    "formula_names",
    "evaluate",
    "region_mask",
    "bed_elevation",
    "manning_n",
    "initial_water",
    "initial_tracer",
]

# Element-wise numexpr functions a formula may call (reductions such as sum/max and the
# complex/string helpers are left out on purpose).
_WANTED_FUNCTIONS = (
    "where", "abs", "sign", "sqrt", "exp", "expm1", "log", "log10", "log1p", "log2",
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2",
    "sinh", "cosh", "tanh", "arcsinh", "arccosh", "arctanh",
    "floor", "ceil", "trunc", "round", "fmod", "hypot", "copysign",
    "maximum", "minimum",
)
FUNCTIONS: frozenset[str] = frozenset(
    f for f in _WANTED_FUNCTIONS if f in _ne_expressions.functions
)
VARIABLES: frozenset[str] = frozenset({"x", "y"})
CONSTANTS: dict[str, float] = {"pi": float(np.pi)}

_MAX_FORMULA_LENGTH = 4000

_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.BitAnd, ast.BitOr)
_UNARYOPS = (ast.UAdd, ast.USub, ast.Invert, ast.Not)
_CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
_OP_TEXT = {
    ast.FloorDiv: "//", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitXor: "^", ast.Is: "is", ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in",
}


class FormulaError(ValueError):
    """A formula string that is not allowed or cannot be evaluated."""


def _allowed_text() -> str:
    return (
        "allowed: variables x, y; constant pi; numbers; + - * / ** %; comparisons; "
        "& | ~; functions " + ", ".join(sorted(FUNCTIONS))
    )


class _Normalise(ast.NodeTransformer):
    """Check every node against the allow-list and rewrite to numexpr's dialect.

    * integer constants become floats (``1/2`` is 0.5, ``x**2`` is ``x**2.0``);
    * ``a < x < b`` becomes ``(a < x) & (x < b)``;
    * ``and`` / ``or`` / ``not`` become ``&`` / ``|`` / ``~``;
    * ``a if c else b`` becomes ``where(c, a, b)``.
    """

    def __init__(self, variables: frozenset[str] = VARIABLES) -> None:
        self.names: set[str] = set()
        self.variables = variables

    def generic_visit(self, node: ast.AST) -> ast.AST:  # anything not listed below
        raise FormulaError(f"{type(node).__name__} is not allowed in a formula; {_allowed_text()}")

    def visit_Expression(self, node: ast.Expression) -> ast.AST:
        node.body = self.visit(node.body)
        return node

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        v = node.value
        if isinstance(v, bool):
            return node
        if isinstance(v, (int, float)):
            return ast.Constant(value=float(v))
        raise FormulaError(f"constant {v!r} is not allowed in a formula (numbers only)")

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.variables or node.id in CONSTANTS:
            self.names.add(node.id)
            return node
        if node.id in FUNCTIONS:
            raise FormulaError(f"function {node.id!r} must be called, as in {node.id}(...)")
        raise FormulaError(f"name {node.id!r} is not allowed in a formula; {_allowed_text()}")

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        if not isinstance(node.op, _BINOPS):
            op = _OP_TEXT.get(type(node.op), type(node.op).__name__)
            raise FormulaError(f"operator {op!r} is not allowed in a formula; {_allowed_text()}")
        node.left = self.visit(node.left)
        node.right = self.visit(node.right)
        return node

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        if not isinstance(node.op, _UNARYOPS):  # pragma: no cover - all unary ops listed
            raise FormulaError(f"operator {type(node.op).__name__} is not allowed in a formula")
        operand = self.visit(node.operand)
        op = ast.Invert() if isinstance(node.op, ast.Not) else node.op
        return ast.UnaryOp(op=op, operand=operand)

    def visit_BoolOp(self, node: ast.BoolOp) -> ast.AST:
        op = ast.BitAnd() if isinstance(node.op, ast.And) else ast.BitOr()
        values = [self.visit(v) for v in node.values]
        out = values[0]
        for v in values[1:]:
            out = ast.BinOp(left=out, op=op, right=v)
        return out

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        for op in node.ops:
            if not isinstance(op, _CMPOPS):
                text = _OP_TEXT.get(type(op), type(op).__name__)
                raise FormulaError(f"comparison {text!r} is not allowed in a formula")
        operands = [self.visit(node.left)] + [self.visit(c) for c in node.comparators]
        parts = [
            ast.Compare(left=operands[i], ops=[op], comparators=[operands[i + 1]])
            for i, op in enumerate(node.ops)
        ]
        out: ast.AST = parts[0]
        for p in parts[1:]:
            out = ast.BinOp(left=out, op=ast.BitAnd(), right=p)
        return out

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        self.names.add("where")
        return ast.Call(
            func=ast.Name(id="where", ctx=ast.Load()),
            args=[self.visit(node.test), self.visit(node.body), self.visit(node.orelse)],
            keywords=[],
        )

    def visit_Call(self, node: ast.Call) -> ast.AST:
        if not isinstance(node.func, ast.Name):
            raise FormulaError(
                "only plain function calls such as sin(x) are allowed in a formula "
                "(no attribute access)"
            )
        name = node.func.id
        if name not in FUNCTIONS:
            raise FormulaError(f"function {name!r} is not allowed in a formula; {_allowed_text()}")
        if node.keywords:
            raise FormulaError(f"keyword arguments are not allowed in a formula ({name}(...))")
        args = []
        for a in node.args:
            if isinstance(a, ast.Starred):
                raise FormulaError("*args are not allowed in a formula")
            args.append(self.visit(a))
        self.names.add(name)
        return ast.Call(func=ast.Name(id=name, ctx=ast.Load()), args=args, keywords=[])


@lru_cache(maxsize=1024)
def _compile(expr: str, variables: frozenset[str] = VARIABLES) -> tuple[str, frozenset[str]]:
    """Return (numexpr text, names used) for a formula, or raise FormulaError."""
    if not isinstance(expr, str):
        raise FormulaError(f"a formula must be a string, got {type(expr).__name__}")
    if len(expr) > _MAX_FORMULA_LENGTH:
        raise FormulaError(f"formula longer than {_MAX_FORMULA_LENGTH} characters")
    if not expr.strip():
        raise FormulaError("empty formula")
    try:
        tree = ast.parse(expr.strip(), mode="eval")
    except SyntaxError as exc:
        raise FormulaError(f"formula is not a valid expression: {exc.msg}") from None
    norm = _Normalise(variables)
    tree = norm.visit(tree)
    ast.fix_missing_locations(tree)
    text = ast.unparse(tree)
    return text, frozenset(norm.names)


def check_formula(expr: str) -> str:
    """Check a formula's syntax and names (raise :class:`FormulaError`); return it unchanged."""
    text, names = _compile(expr)
    # One evaluation on a tiny sample catches what the parser cannot (wrong argument
    # counts, operand types). Values themselves are checked by the caller over a region.
    sample = np.linspace(0.0, 1.0, 3)
    _run(text, names, sample, sample if "y" in names else None, expr)
    return expr


def canonical_formula(expr: str) -> str:
    """A normalised spelling of a formula (same text for ``0.5*x`` and ``5e-1 * x``)."""
    return _compile(expr)[0]


def formula_names(expr: str) -> frozenset[str]:
    """Variables, constants and functions a formula uses."""
    return _compile(expr)[1]


def _run(text: str, names: frozenset[str], x: np.ndarray, y: np.ndarray | None, expr: str) -> np.ndarray:
    local: dict[str, Any] = {"x": x}
    if "y" in names:
        if y is None:
            raise FormulaError(f"formula {expr!r} uses y, but the scene is one-dimensional")
        local["y"] = y
    local.update(CONSTANTS)
    local = {k: v for k, v in local.items() if k in names}
    try:
        with np.errstate(all="ignore"):
            out = numexpr.evaluate(text, local_dict=local, global_dict={})
    except FormulaError:
        raise
    except Exception as exc:  # numexpr raises several types (TypeError, ValueError, ...)
        raise FormulaError(f"formula {expr!r} cannot be evaluated: {exc}") from None
    out = np.asarray(out)
    if np.iscomplexobj(out):
        raise FormulaError(f"formula {expr!r} gives complex values")
    return out


def _is_table(spec: Any) -> bool:
    if isinstance(spec, Mapping):
        return set(spec) == {"x", "value"}
    return hasattr(spec, "x") and hasattr(spec, "value")


def evaluate(spec: Any, x: Any, y: Any = None) -> np.ndarray:
    """Evaluate a field spec at positions ``x`` (and ``y``); float64 array shaped like ``x``.

    ``spec`` is a number, a formula string or a table (a :class:`~pipeline.scenario.model.Table`
    or a mapping ``{"x": [...], "value": [...]}``; linear interpolation, constant beyond the
    ends). Raises :class:`FormulaError` for a bad formula.
    """
    xa = np.asarray(x, dtype=np.float64)
    ya = None if y is None else np.broadcast_to(np.asarray(y, dtype=np.float64), xa.shape)
    if isinstance(spec, bool):
        raise FormulaError("a field must be a number, a formula or a table, not a boolean")
    if isinstance(spec, (int, float, np.integer, np.floating)):
        return np.full(xa.shape, float(spec), dtype=np.float64)
    if isinstance(spec, str):
        text, names = _compile(spec)
        out = _run(text, names, xa, ya, spec)
        return np.array(np.broadcast_to(out, xa.shape), dtype=np.float64)
    if _is_table(spec):
        if isinstance(spec, Mapping):
            tx, tv = spec["x"], spec["value"]
        else:
            tx, tv = spec.x, spec.value
        tx = np.asarray(tx, dtype=np.float64)
        tv = np.asarray(tv, dtype=np.float64)
        return np.interp(xa, tx, tv)
    raise FormulaError(
        f"a field must be a number, a formula string or a table {{x = [...], value = [...]}}; "
        f"got {type(spec).__name__}"
    )


def region_mask(x_range: Any, x: Any) -> np.ndarray:
    """Boolean mask of ``x_range[0] <= x <= x_range[1]`` (inclusive, with a round-off margin)."""
    a, b = float(x_range[0]), float(x_range[1])
    tol = 1e-12 * max(1.0, abs(a), abs(b))
    xa = np.asarray(x, dtype=np.float64)
    return (xa >= a - tol) & (xa <= b + tol)


def bed_elevation(scene: "Scene", x: Any) -> np.ndarray:
    """Bed elevation b(x), m."""
    return evaluate(scene.bed.elevation, x)


def manning_n(scene: "Scene", x: Any) -> np.ndarray:
    """Manning roughness n(x), s m^-1/3."""
    return evaluate(scene.bed.manning_n, x)


def initial_water(scene: "Scene", x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial ``(depth, velocity, wet_mask)`` at positions ``x``.

    Water regions are applied in order, later ones overriding earlier ones where they
    overlap. A region given by ``surface`` gets ``depth = max(surface - bed, 0)``.
    Outside every region (and wherever the depth is 0) the water is absent: depth 0 and
    velocity 0.
    """
    xa = np.asarray(x, dtype=np.float64)
    depth = np.zeros(xa.shape)
    velocity = np.zeros(xa.shape)
    bed = None
    for region in scene.water:
        m = region_mask(region.x, xa)
        if not m.any():
            continue
        xm = xa[m]
        if region.depth is not None:
            d = evaluate(region.depth, xm)
        else:
            if bed is None:
                bed = bed_elevation(scene, xa)
            d = evaluate(region.surface, xm) - bed[m]
        depth[m] = np.clip(d, 0.0, None)
        velocity[m] = evaluate(region.velocity, xm)
    wet = depth > 0.0
    velocity[~wet] = 0.0
    return depth, velocity, wet


def initial_tracer(scene: "Scene", name: str, x: Any) -> np.ndarray:
    """Initial concentration (kg m^-3) of tracer ``name`` at positions ``x``."""
    try:
        tracer = scene.tracer[name]
    except KeyError:
        known = ", ".join(scene.tracer) or "none"
        raise KeyError(f"scene {scene.name!r} has no tracer {name!r} (tracers: {known})") from None
    xa = np.asarray(x, dtype=np.float64)
    c = np.full(xa.shape, float(tracer.background))
    for region in tracer.initial:
        m = region_mask(region.x, xa)
        if m.any():
            c[m] = evaluate(region.value, xa[m])
    return c


# --------------------------------------------------------------------------- time series

TIME_VARIABLES: frozenset[str] = frozenset({"t"})


def _is_time_table(spec: Any) -> bool:
    if isinstance(spec, Mapping):
        return set(spec) == {"t", "value"}
    return hasattr(spec, "t") and hasattr(spec, "value")


def check_time_formula(expr: str) -> str:
    """Check a formula in ``t`` (a boundary time series); return it unchanged."""
    text, names = _compile(expr, TIME_VARIABLES)
    evaluate_time(expr, np.linspace(0.0, 1.0, 3))
    return expr


def evaluate_time(spec: Any, t: Any) -> np.ndarray:
    """Evaluate a boundary time series at times ``t`` (s): a number, a formula in ``t``
    (e.g. ``"where(t % 10 < 3, 1.0, 0.0)"``, numexpr after the allow-list check) or a table
    ``{t = [...], value = [...]}`` (linear, constant beyond the ends)."""
    ta = np.asarray(t, dtype=np.float64)
    if isinstance(spec, bool):
        raise FormulaError("a time series must be a number, a formula in t or a table")
    if isinstance(spec, (int, float, np.integer, np.floating)):
        return np.full(ta.shape, float(spec))
    if isinstance(spec, str):
        text, names = _compile(spec, TIME_VARIABLES)
        local = {k: v for k, v in {"t": ta, **CONSTANTS}.items() if k in names}
        try:
            with np.errstate(all="ignore"):
                out = numexpr.evaluate(text, local_dict=local, global_dict={})
        except Exception as exc:
            raise FormulaError(f"formula {spec!r} cannot be evaluated: {exc}") from None
        return np.array(np.broadcast_to(out, ta.shape), dtype=np.float64)
    if _is_time_table(spec):
        tt = np.asarray(spec["t"] if isinstance(spec, Mapping) else spec.t, dtype=np.float64)
        tv = np.asarray(spec["value"] if isinstance(spec, Mapping) else spec.value, dtype=np.float64)
        return np.interp(ta, tt, tv)
    raise FormulaError("a time series must be a number, a formula in t or a table "
                       "{t = [...], value = [...]}")


_SCALAR_BINOPS = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b, ast.Mod: lambda a, b: a % b,
    ast.BitAnd: lambda a, b: bool(a) and bool(b), ast.BitOr: lambda a, b: bool(a) or bool(b),
}
_SCALAR_CMP = {
    ast.Lt: lambda a, b: a < b, ast.LtE: lambda a, b: a <= b, ast.Gt: lambda a, b: a > b,
    ast.GtE: lambda a, b: a >= b, ast.Eq: lambda a, b: a == b, ast.NotEq: lambda a, b: a != b,
}


def _scalar_closure(node: ast.AST):
    """A Python closure for a checked, normalised formula tree (no eval: each node maps to
    a fixed operation; names are the formula variables and constants)."""
    if isinstance(node, ast.Expression):
        return _scalar_closure(node.body)
    if isinstance(node, ast.Constant):
        v = node.value
        return lambda env: v
    if isinstance(node, ast.Name):
        name = node.id
        return lambda env: env[name]
    if isinstance(node, ast.BinOp):
        f, a, b = _SCALAR_BINOPS[type(node.op)], _scalar_closure(node.left), _scalar_closure(node.right)
        return lambda env: f(a(env), b(env))
    if isinstance(node, ast.UnaryOp):
        a = _scalar_closure(node.operand)
        if isinstance(node.op, ast.USub):
            return lambda env: -a(env)
        if isinstance(node.op, ast.UAdd):
            return a
        return lambda env: not a(env)
    if isinstance(node, ast.Compare) and len(node.ops) == 1:
        f, a, b = _SCALAR_CMP[type(node.ops[0])], _scalar_closure(node.left), _scalar_closure(node.comparators[0])
        return lambda env: f(a(env), b(env))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        args = [_scalar_closure(a) for a in node.args]
        if node.func.id == "where":
            c, a, b = args
            return lambda env: a(env) if c(env) else b(env)
        fn = getattr(np, {"arctan2": "arctan2"}.get(node.func.id, node.func.id))
        return lambda env: fn(*(g(env) for g in args))
    raise FormulaError(f"cannot evaluate {type(node).__name__} as a scalar")


def time_function(expr: str):
    """A fast scalar evaluator t -> float of a checked formula in ``t`` (for boundary time
    series evaluated every step; same allow-list as numexpr's path, no eval)."""
    text, _ = _compile(expr, TIME_VARIABLES)
    f = _scalar_closure(ast.parse(text, mode="eval"))
    env = dict(CONSTANTS)

    def at(t):
        env["t"] = float(t)
        return float(f(env))
    return at

"""The formula language of scenario files: an allow-listed subset of Python expressions.

A formula string such as ``"where((x > 8) & (x < 12), 0.2 - 0.05*(x - 10)**2, 0.0)"`` is
parsed with :mod:`ast` and every node is checked against an allow-list before anything
is evaluated: the axis variables (``x`` and ``y`` for fields, ``t`` for time series),
the constant ``pi``, numbers, arithmetic, comparisons, ``&``, ``|``, ``~`` and the
element-wise functions in :data:`FUNCTIONS`. Nothing is ever passed to Python's
``eval``. A checked formula is evaluated two ways that give the same numbers:

* on arrays with numexpr (:func:`evaluate_formula`);
* on one float by a tree of Python closures (:func:`scalar_formula`), fast enough to be
  called every time step.
"""
from __future__ import annotations

import ast
from functools import lru_cache
from typing import Any, Callable, Mapping

import numexpr
import numpy as np
from numexpr import expressions as _ne_expressions

from .errors import FormulaError

__all__ = [
    "FUNCTIONS",
    "VARIABLES",
    "TIME_VARIABLES",
    "CONSTANTS",
    "FormulaError",
    "compile_formula",
    "check_formula",
    "canonical_formula",
    "formula_names",
    "evaluate_formula",
    "scalar_formula",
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
#: Variables of a spatial field (``y`` is for 2D scenes: a 1D scene rejects it).
VARIABLES: frozenset[str] = frozenset({"x", "y"})
#: Variables of a time series.
TIME_VARIABLES: frozenset[str] = frozenset({"t"})
CONSTANTS: dict[str, float] = {"pi": float(np.pi)}

_MAX_FORMULA_LENGTH = 4000

_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.BitAnd, ast.BitOr)
_UNARYOPS = (ast.UAdd, ast.USub, ast.Invert, ast.Not)
_CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
_OP_TEXT = {
    ast.FloorDiv: "//", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitXor: "^", ast.Is: "is", ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in",
}


def _allowed_text(variables: frozenset[str]) -> str:
    names = ", ".join(sorted(variables))
    return (
        f"allowed: variable{'s' if len(variables) > 1 else ''} {names}; constant pi; "
        "numbers; + - * / ** %; comparisons; & | ~; functions " + ", ".join(sorted(FUNCTIONS))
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

    def _allowed(self) -> str:
        return _allowed_text(self.variables)

    def generic_visit(self, node: ast.AST) -> ast.AST:  # anything not listed below
        raise FormulaError(f"{type(node).__name__} is not allowed in a formula; {self._allowed()}")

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
        raise FormulaError(f"name {node.id!r} is not allowed in a formula; {self._allowed()}")

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        if not isinstance(node.op, _BINOPS):
            op = _OP_TEXT.get(type(node.op), type(node.op).__name__)
            raise FormulaError(f"operator {op!r} is not allowed in a formula; {self._allowed()}")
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
            raise FormulaError(f"function {name!r} is not allowed in a formula; {self._allowed()}")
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
def compile_formula(expr: str, variables: frozenset[str] = VARIABLES) -> tuple[str, frozenset[str]]:
    """Return (numexpr text, names used) for a formula in ``variables``, or raise
    :class:`FormulaError`."""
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


def check_formula(expr: str, variables: frozenset[str] = VARIABLES) -> str:
    """Check a formula's syntax and names (raise :class:`FormulaError`); return it unchanged."""
    compile_formula(expr, variables)
    # One evaluation on a tiny sample catches what the parser cannot (wrong argument
    # counts, operand types). Values themselves are checked by the caller over a region.
    sample = np.linspace(0.0, 1.0, 3)
    evaluate_formula(expr, {v: sample for v in variables}, sample.shape, variables)
    return expr


def canonical_formula(expr: str, variables: frozenset[str] = VARIABLES) -> str:
    """A normalised spelling of a formula (same text for ``0.5*x`` and ``5e-1 * x``)."""
    return compile_formula(expr, variables)[0]


def formula_names(expr: str, variables: frozenset[str] = VARIABLES) -> frozenset[str]:
    """Variables, constants and functions a formula uses."""
    return compile_formula(expr, variables)[1]


def evaluate_formula(expr: str, env: Mapping[str, Any], shape: tuple,
                     variables: frozenset[str] = VARIABLES) -> np.ndarray:
    """Evaluate a formula with numexpr; ``env`` maps the variables given to arrays that
    broadcast to ``shape``. A variable the formula uses but ``env`` lacks (``y`` in a 1D
    scene) is an error. Returns a float64 array of ``shape``."""
    text, names = compile_formula(expr, variables)
    local: dict[str, Any] = {}
    for name in sorted(names & variables):
        if env.get(name) is None:
            raise FormulaError(f"formula {expr!r} uses {name}, but the scene is one-dimensional")
        local[name] = env[name]
    local.update({k: v for k, v in CONSTANTS.items() if k in names})
    try:
        with np.errstate(all="ignore"):
            out = numexpr.evaluate(text, local_dict=local, global_dict={})
    except Exception as exc:  # numexpr raises several types (TypeError, ValueError, ...)
        raise FormulaError(f"formula {expr!r} cannot be evaluated: {exc}") from None
    out = np.asarray(out)
    if np.iscomplexobj(out):
        raise FormulaError(f"formula {expr!r} gives complex values")
    return np.array(np.broadcast_to(out, shape), dtype=np.float64)


# --------------------------------------------------------------------------- scalar path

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
        fn = getattr(np, node.func.id)
        return lambda env: fn(*(g(env) for g in args))
    raise FormulaError(f"cannot evaluate {type(node).__name__} as a scalar")


def scalar_formula(expr: str, variable: str,
                   variables: frozenset[str] | None = None) -> Callable[[float], float]:
    """A fast scalar evaluator ``v -> float`` of a checked formula in one ``variable``
    (same allow-list and numbers as :func:`evaluate_formula`, no eval)."""
    text, _ = compile_formula(expr, variables if variables is not None else frozenset({variable}))
    f = _scalar_closure(ast.parse(text, mode="eval"))
    env = dict(CONSTANTS)

    def at(v):
        env[variable] = float(v)
        return float(f(env))
    return at

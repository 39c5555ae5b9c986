"""Formulas from text without running code: a whitelisted walk of Python's ``ast``.

`parse` reads arithmetic text (a spring law ``"z + 0.5*z**3"``, a cached derivation) into a
sympy expression. It never calls ``eval``, ``sympify`` or ``parse_expr``: the text is parsed by
``ast.parse`` (which only builds a tree) and every node is checked against a `Grammar` before
the sympy object is built directly (``sp.Add``, ``sp.Mul``, ``sp.Pow``, ``sp.Integer``, ...).

A grammar allows only

* numbers: int and float literals (no complex), each at most ``max_literal_chars`` characters
  and of magnitude at most ``max_magnitude``;
* the names it lists: symbols, constants (``pi``) and one-argument functions (``exp``);
* ``+ - * / **``, unary ``+``/``-`` and parentheses.

Every other node (attributes, subscripts, calls of other names, keywords, lambdas,
comprehensions, comparisons, strings, ``^``, ...) is refused with a `ParameterError` naming the
token and what is allowed.

Sizes are bounded so that no text makes sympy work long: the text's length, its node count and
nesting depth; exponents must be numbers of magnitude at most ``max_exponent`` (also after
sympy combines them: ``(z**64)**64`` is ``z**4096``). Every constant sub-expression is
evaluated alongside in floating point (its *shadow*), and must stay a finite real number: a
tower like ``exp(exp(1e15))``, which sympy would try to evaluate to the last digit, is refused
at its first overflow, as are ``1/0``, ``log(0)`` and ``sqrt(-1)``.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import math
import operator
import sys
from collections.abc import Callable, Mapping

import sympy as sp

from harness.core.errors import ParameterError


@dataclasses.dataclass(frozen=True)
class Function:
    """A named function a grammar allows: its sympy form and its float form (for the shadow).

    Attributes
    ----------
    symbolic : callable
        The sympy function of one argument (``sp.exp``).
    numeric : callable
        The same function of one float (``math.exp``).
    """

    symbolic: Callable[[sp.Expr], sp.Expr]
    numeric: Callable[[float], float]


#: Smooth functions of one argument, each a `Function` under its sympy (and Python ``math``)
#: name; ``lambdify(..., "math")`` and numba compile every one.
SMOOTH_FUNCTIONS: Mapping[str, Function] = {
    name: Function(getattr(sp, name), getattr(math, name))
    for name in (
        "exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh",
        "asin", "acos", "atan", "asinh", "acosh", "atanh", "erf",
    )
}
#: Constants by their sympy names, with their float values.
CONSTANTS: Mapping[str, tuple[sp.Expr, float]] = {"pi": (sp.pi, math.pi), "E": (sp.E, math.e)}

#: Why a name users reach for is missing from every grammar.
_HINTS = {
    "I": "it must be real",
    "j": "it must be real",
    "Abs": "it must be smooth at 0",
    "abs": "it must be smooth at 0",
    "sign": "it must be smooth at 0",
    "Piecewise": "it must be smooth at 0",
    "Heaviside": "it must be smooth at 0",
    "Max": "it must be smooth at 0",
    "Min": "it must be smooth at 0",
    "Pow": "write powers as a**b",
}
#: The Python operators a grammar allows, and how messages name the others.
_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_REFUSED_OPERATORS = {
    ast.BitXor: "'^' (use ** for powers)",
    ast.Mod: "'%'",
    ast.FloorDiv: "'//'",
    ast.MatMult: "'@'",
    ast.LShift: "'<<'",
    ast.RShift: "'>>'",
    ast.BitAnd: "'&'",
    ast.BitOr: "'|'",
    ast.Invert: "'~'",
    ast.Not: "'not'",
}
#: How messages name the kinds of node no grammar allows.
_NODE_NAMES = {
    ast.Attribute: "attribute access",
    ast.Subscript: "a subscript",
    ast.Lambda: "a lambda",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a comprehension",
    ast.Compare: "a comparison",
    ast.BoolOp: "'and'/'or'",
    ast.IfExp: "a conditional",
    ast.NamedExpr: "':='",
    ast.Starred: "'*' unpacking",
    ast.Tuple: "a comma",
    ast.List: "a list",
    ast.Set: "a set",
    ast.Dict: "a dict",
    ast.JoinedStr: "an f-string",
    ast.Await: "'await'",
    ast.Yield: "'yield'",
    ast.YieldFrom: "'yield'",
    ast.Slice: "a slice",
}
#: The float arithmetic of the shadow (`_Walk.build`), by operator.
_ARITHMETIC = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
#: The largest literal any grammar reads: beyond it a number has no float shadow.
_LARGEST = sys.float_info.max
#: Quoted text in messages is cut to this many characters, so the message stays one short line.
_SHOWN = 60


@dataclasses.dataclass(frozen=True)
class Grammar:
    """What `parse` accepts: the names and the size limits.

    Attributes
    ----------
    symbols : mapping of str to sympy.Symbol
        The variables, by the name the text uses (their assumptions are the caller's).
    functions : mapping of str to Function
        The allowed calls, each of one argument (default `SMOOTH_FUNCTIONS`).
    constants : mapping of str to (sympy.Expr, float)
        Allowed constant names (default none; `CONSTANTS` has pi and E).
    max_length : int
        Longest text, in characters.
    max_nodes : int
        Most ``ast`` nodes.
    max_depth : int
        Deepest nesting (a chain ``a + b - c ...`` or ``a * b / c ...`` is one level).
    max_literal_chars : int
        Longest number literal, in characters.
    max_magnitude : float
        Largest |literal|.
    max_exponent : float
        Largest |exponent| of a power, also after sympy combines powers.
    """

    symbols: Mapping[str, sp.Symbol]
    functions: Mapping[str, Function] = dataclasses.field(default_factory=lambda: SMOOTH_FUNCTIONS)
    constants: Mapping[str, tuple[sp.Expr, float]] = dataclasses.field(default_factory=dict)
    max_length: int = 2000
    max_nodes: int = 1000
    max_depth: int = 50
    max_literal_chars: int = 40
    max_magnitude: float = 1e15
    max_exponent: float = 64

    def __post_init__(self) -> None:
        clash = set(self.symbols) & (set(self.functions) | set(self.constants))
        if clash:
            raise ValueError(f"grammar names must be symbols, functions or constants, not several, got {sorted(clash)}")

    def allowed(self) -> str:
        """The allowed forms, for messages: ``numbers, z, + - * / **, parentheses, functions exp, ...``."""
        forms = ["numbers", *self.symbols, *self.constants, "+ - * / **", "parentheses"]
        if self.functions:
            forms.append(f"the functions {', '.join(self.functions)}")
        return ", ".join(forms)


def _shown(text: str) -> str:
    return repr(text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "...")


@dataclasses.dataclass
class _Walk:
    """One `parse`: the text (to quote tokens), the grammar and the message's wording."""

    text: str
    grammar: Grammar
    what: str
    field: str | None

    def refuse(self, problem: str, hint: str | None = None) -> ParameterError:
        return ParameterError(
            f"{self.what} must not contain {problem}{f' ({hint})' if hint else ''}; allowed are "
            f"{self.grammar.allowed()}; got {_shown(self.text)}",
            field=self.field,
        )

    def token(self, node: ast.AST) -> str:
        segment = ast.get_source_segment(self.text, node)
        return _shown(segment) if segment else type(node).__name__

    def build(self, node: ast.AST, depth: int) -> tuple[sp.Expr, float | None]:
        """The sympy expression of ``node`` and its shadow: its float value if it is constant, else None."""
        if depth > self.grammar.max_depth:
            raise self.refuse(f"nesting deeper than {self.grammar.max_depth} levels")
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                value, shadow = self.build(node.operand, depth + 1)
                return -value, None if shadow is None else -shadow
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            raise self.refuse(f"the operator {_REFUSED_OPERATORS[type(node.op)]}")
        if isinstance(node, ast.BinOp):
            return self.operation(node, depth)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        kind = _NODE_NAMES.get(type(node), type(node).__name__)
        raise self.refuse(f"{kind} {self.token(node)}")

    def number(self, node: ast.Constant) -> tuple[sp.Expr, float]:
        value = node.value
        if isinstance(value, complex):
            raise self.refuse(f"the complex number {self.token(node)}", "it must be real")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.refuse(f"the literal {self.token(node)}")
        segment = ast.get_source_segment(self.text, node) or repr(value)
        limit = self.grammar.max_magnitude
        if len(segment) > self.grammar.max_literal_chars or not abs(value) <= limit or abs(value) > _LARGEST:
            raise self.refuse(
                f"the number {_shown(segment)}",
                f"numbers have at most {self.grammar.max_literal_chars} characters and |value| <= {limit:g}",
            )
        # A float literal is the double Python reads (53 bits), not a decimal of more digits.
        return (sp.Integer(value) if isinstance(value, int) else sp.Float(value)), float(value)

    def name(self, node: ast.Name) -> tuple[sp.Expr, float | None]:
        if node.id in self.grammar.symbols:
            return self.grammar.symbols[node.id], None
        if node.id in self.grammar.constants:
            return self.grammar.constants[node.id]
        if node.id in self.grammar.functions:
            raise self.refuse(f"the function {node.id!r} without an argument")
        raise self.refuse(f"the name {node.id!r}", _HINTS.get(node.id))

    def operation(self, node: ast.BinOp, depth: int) -> tuple[sp.Expr, float | None]:
        if type(node.op) not in _OPERATORS:
            raise self.refuse(f"the operator {_REFUSED_OPERATORS.get(type(node.op), type(node.op).__name__)}")
        if isinstance(node.op, ast.Pow):
            return self.power(node, depth)
        # A chain a + b - c + ... (or a * b / c ...) is walked as one level, without recursion:
        # sympy prints long sums, and the cache reads them back.
        additive = isinstance(node.op, (ast.Add, ast.Sub))
        family = (ast.Add, ast.Sub) if additive else (ast.Mult, ast.Div)
        operands: list[tuple[type, ast.AST]] = []
        while isinstance(node, ast.BinOp) and isinstance(node.op, family):
            operands.append((type(node.op), node.right))
            node = node.left
        first, shadow = self.build(node, depth + 1)
        terms = [first]
        for op, operand in reversed(operands):
            value, value_shadow = self.build(operand, depth + 1)
            if op is ast.Div and value == 0:
                raise self.refuse(f"a division by zero {self.token(operand)}")
            terms.append({ast.Add: value, ast.Sub: -value, ast.Mult: value, ast.Div: sp.Pow(value, -1)}[op])
            if shadow is not None and value_shadow is not None:
                shadow = self.shadow(functools.partial(_ARITHMETIC[op], shadow, value_shadow), operand)
            else:
                shadow = None
        return (sp.Add(*terms) if additive else sp.Mul(*terms)), shadow

    def power(self, node: ast.BinOp, depth: int) -> tuple[sp.Expr, float | None]:
        exponent, exponent_shadow = self.build(node.right, depth + 1)
        if exponent_shadow is None:
            raise self.refuse(f"the exponent {self.token(node.right)}", "exponents must be numbers")
        if not abs(exponent_shadow) <= self.grammar.max_exponent:
            raise self.refuse(f"the exponent {self.token(node.right)}", f"|exponent| <= {self.grammar.max_exponent:g}")
        base, base_shadow = self.build(node.left, depth + 1)
        shadow = None if base_shadow is None else self.shadow(lambda: base_shadow**exponent_shadow, node)
        if base == 0 and exponent_shadow < 0:
            raise self.refuse(f"a division by zero {self.token(node)}")
        return sp.Pow(base, exponent), shadow

    def call(self, node: ast.Call, depth: int) -> tuple[sp.Expr, float | None]:
        if not isinstance(node.func, ast.Name):
            kind = _NODE_NAMES.get(type(node.func), "a call of")
            raise self.refuse(f"{kind} {self.token(node.func)}")
        name = node.func.id
        if name not in self.grammar.functions:
            raise self.refuse(f"the function {name!r}", _HINTS.get(name))
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise self.refuse(f"the call {self.token(node)}", f"{name}() takes one argument, by position")
        function = self.grammar.functions[name]
        argument, argument_shadow = self.build(node.args[0], depth + 1)
        shadow = None if argument_shadow is None else self.shadow(lambda: function.numeric(argument_shadow), node)
        return function.symbolic(argument), shadow

    def shadow(self, evaluate: Callable[[], float], node: ast.AST) -> float:
        """A constant's float value; refused where it has none (overflow, pole, outside the domain)."""
        try:
            value = evaluate()
        except (ArithmeticError, ValueError):
            raise self.refuse(f"{self.token(node)}, which is not a finite real number") from None
        if isinstance(value, complex):
            raise self.refuse(f"{self.token(node)}, which is not a finite real number", "it must be real")
        if not math.isfinite(value):
            raise self.refuse(f"{self.token(node)}, which is not a finite real number")
        return value


def parse(text: str, grammar: Grammar, *, what: str = "expression", field: str | None = None) -> sp.Expr:
    """The sympy expression of ``text`` under ``grammar``.

    Parameters
    ----------
    text : str
        Arithmetic in the grammar's names (module docstring).
    grammar : Grammar
        The allowed names and the size limits.
    what : str
        How messages name the text (``"spring law expression"``).
    field : str, optional
        The field a refusal is about (`ParameterError.field`).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ParameterError
        The text is not in the grammar: the message quotes the token and lists what is allowed.
    """
    if not isinstance(text, str):
        raise ParameterError(f"{what} must be text, got {text!r}", field=field)
    text = text.strip()
    walk = _Walk(text, grammar, what, field)
    if len(text) > grammar.max_length:
        raise walk.refuse(f"more than {grammar.max_length} characters (it has {len(text)})")
    if not text:
        raise ParameterError(f"{what} must be a formula in {', '.join(grammar.symbols)}, got {text!r}", field=field)
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as error:
        hint = "use ** for powers" if "^" in text else None
        raise walk.refuse(f"a syntax error ({error.msg})", hint) from None
    except (ValueError, RecursionError, MemoryError) as error:
        raise walk.refuse(f"text Python cannot parse ({type(error).__name__})") from None
    count = sum(1 for _ in ast.walk(tree))
    if count > grammar.max_nodes:
        raise walk.refuse(f"more than {grammar.max_nodes} terms and operators (it has {count})")
    expression, _ = walk.build(tree.body, 0)
    for power in expression.atoms(sp.Pow):
        if power.exp.is_Number and not abs(power.exp) <= grammar.max_exponent:
            raise walk.refuse(f"the power {_shown(sp.sstr(power))}", f"|exponent| <= {grammar.max_exponent:g}")
    if expression.has(sp.I, sp.zoo, sp.oo, sp.nan):
        raise walk.refuse(f"{_shown(sp.sstr(expression))}, which is not finite and real", "it must be real")
    return expression

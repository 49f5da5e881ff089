"""Formula text → sympy, by a whitelist parser.

The grammar accepts exactly: numbers (``2``, ``0.5``, ``1e-3``), the variables ``x y z t`` (or the
variables the caller allows), the constant ``pi``, the operators ``+ - * / **`` with parentheses, and
the functions ``sin cos tan exp log sqrt abs atan2 sinh cosh tanh``.  Anything else — attribute access,
``__import__``, ``lambda``, strings, unknown names, calls to any other function, numbers that overflow a
float, nesting deeper than :data:`MAX_DEPTH` — raises :class:`~gvfield.errors.ExpressionError` naming
the offending token and its position.
So do a division by zero and constants that are not finite reals (``log(0)``, ``sqrt(-1)``).
User text is never passed to ``eval``, ``sympify`` or ``parse_expr``: the parser builds the sympy
expression node by node.

Precedence follows Python: ``-x**2`` is ``-(x**2)`` and ``**`` is right-associative.

>>> parse("x**2/9 + y**2 - 1")
x**2/9 + y**2 - 1
"""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

import sympy as sp

from ..errors import ExpressionError

__all__ = ["FUNCTIONS", "MAX_DEPTH", "MAX_LENGTH", "VARIABLES", "parse", "symbol"]

#: The variables a formula may use by default (coordinates x, y, z and time t).
VARIABLES: tuple[str, ...] = ("x", "y", "z", "t")

#: Whitelisted functions and their number of arguments.
FUNCTIONS: dict[str, tuple[object, int]] = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "exp": (sp.exp, 1),
    "log": (sp.log, 1),
    "sqrt": (sp.sqrt, 1),
    "abs": (sp.Abs, 1),
    "atan2": (sp.atan2, 2),
    "sinh": (sp.sinh, 1),
    "cosh": (sp.cosh, 1),
    "tanh": (sp.tanh, 1),
}

#: Longest formula accepted, in characters.
MAX_LENGTH = 10_000
#: Deepest nesting accepted: parentheses, function calls, powers and signs inside one another. A chain
#: like ``x**x**…**x`` 60 deep is legal Python but its exact derivatives exceed the recursion limit of
#: sympy (30 deep takes ~2 s); no path or obstacle needs more than a handful of levels.
MAX_DEPTH = 32

_LARGEST_EXACT_INT = 2**53
_MAX_EXACT_BITS = 4096
_TOKEN = re.compile(
    r"(?P<space>\s+)"
    r"|(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|[-+*/(),])"
)
_HINTS = {
    "^": " (use ** for powers)",
    "'": " (strings are not allowed)",
    '"': " (strings are not allowed)",
    ".": " (attribute access is not allowed)",
    "[": " (indexing is not allowed)",
    ":": " (lambda, slices and annotations are not allowed)",
    "=": " (assignments and comparisons are not allowed)",
}


def _exact_bits(expr: sp.Expr) -> int:
    """Bits of the largest exact number (integer or rational) in ``expr``."""
    return max((max(abs(n.p), n.q).bit_length() for n in expr.atoms(sp.Rational)), default=0)


def symbol(name: str) -> sp.Symbol:
    """The real sympy symbol gvfield uses for a variable name (e.g. ``symbol("x")``)."""
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class _Token:
    kind: str  # "number", "name", "op", "end", "error"
    text: str
    position: int


def _tokens(text: str) -> list[_Token]:
    """Split ``text`` into tokens; an unknown character becomes an ``error`` token (reported lazily)."""
    tokens, position = [], 0
    while position < len(text):
        match = _TOKEN.match(text, position)
        if match is None:
            tokens.append(_Token("error", text[position], position))
            break
        if match.lastgroup != "space":
            tokens.append(_Token(match.lastgroup, match.group(), position))
        position = match.end()
    tokens.append(_Token("end", "", len(text)))
    return tokens


class _Parser:
    """Recursive-descent parser over the token list; builds sympy nodes directly."""

    def __init__(self, text: str, variables: Iterable[str]) -> None:
        self.text = text
        self.variables = {name: symbol(name) for name in variables}
        self.tokens = _tokens(text)
        self.index = 0
        self.depth = 0

    # -- helpers ---------------------------------------------------------------------------
    def peek(self) -> _Token:
        return self.tokens[self.index]

    def advance(self) -> _Token:
        token = self.tokens[self.index]
        self._check_token(token)
        self.index += 1
        return token

    def fail(self, message: str, token: _Token) -> ExpressionError:
        return ExpressionError(message, self.text, token.position)

    def _check_token(self, token: _Token) -> None:
        if token.kind == "error":
            hint = _HINTS.get(token.text, "")
            raise self.fail(f"character {token.text!r} is not allowed{hint}", token)

    def expect(self, text: str) -> None:
        token = self.peek()
        self._check_token(token)
        if token.text != text or token.kind != "op":
            found = "end of formula" if token.kind == "end" else repr(token.text)
            raise self.fail(f"expected {text!r}, found {found}", token)
        self.index += 1

    # -- grammar ---------------------------------------------------------------------------
    def parse(self) -> sp.Expr:
        if self.peek().kind == "end":
            raise ExpressionError("empty formula", self.text, None)
        expr = self.sum()
        token = self.peek()
        self._check_token(token)
        if token.kind != "end":
            raise self.fail(f"unexpected {token.text!r} (expected an operator)", token)
        # sympy folds numbers exactly (1e308*10, (1e200*x)**2, long integer products) and evaluates
        # functions of constants (log(0) is zoo, sqrt(-1) is I): reject what is not a finite real.
        for number in expr.atoms(sp.Number):
            if not math.isfinite(float(number)):
                problem = "undefined" if number is sp.nan else "out of range"
                raise ExpressionError(
                    f"a number computed from the formula is {problem} ({str(sp.N(number, 4))[:40]})",
                    self.text,
                    None,
                )
        for constant in (sp.zoo, sp.I):
            if expr.has(constant):
                raise ExpressionError(
                    f"the formula is not a finite real function ({constant}: a function outside its domain)",
                    self.text,
                    None,
                )
        return expr

    def sum(self) -> sp.Expr:
        expr = self.product()
        while self.peek().kind == "op" and self.peek().text in "+-":
            op = self.advance().text
            right = self.product()
            expr = expr + right if op == "+" else expr - right
        return expr

    def product(self) -> sp.Expr:
        expr = self.unary()
        while self.peek().kind == "op" and self.peek().text in ("*", "/"):
            token = self.advance()
            op = token.text
            right = self.unary()
            if op == "/" and right.is_Number and right.is_zero:
                raise self.fail("division by zero", token)
            expr = expr * right if op == "*" else expr / right
        return expr

    def unary(self) -> sp.Expr:
        # every nesting (a sign, a power's exponent, parentheses, a call's arguments) passes here
        token = self.peek()
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail(
                f"formula nested too deeply: more than {MAX_DEPTH} levels of parentheses, function calls, "
                "powers and signs inside one another",
                token,
            )
        try:
            if token.kind == "op" and token.text in "+-":
                self.advance()
                operand = self.unary()
                return -operand if token.text == "-" else operand
            return self.power()
        finally:
            self.depth -= 1

    def power(self) -> sp.Expr:
        base = self.atom()
        token = self.peek()
        if token.kind == "op" and token.text == "**":
            self.advance()
            exponent = self.unary()
            return self._pow(base, exponent, token)
        return base

    def _pow(self, base: sp.Expr, exponent: sp.Expr, token: _Token) -> sp.Expr:
        # sympy raises the exact numbers in a base to an exact power: (1/3)**9**9, (3*x)**9**9 and
        # (pi/3)**9**9 would all compute 3**387420489. Such powers are taken in floating point instead.
        huge = exponent.is_Number and _exact_bits(base) * abs(float(exponent)) > _MAX_EXACT_BITS
        if huge and not base.is_Number and base.is_number:
            with contextlib.suppress(TypeError):  # a complex constant: rejected once parsed
                base = sp.Float(float(base))
        if base.is_Number and exponent.is_Number:
            # Fold in floating point: an exact power like 9**9**9 must not be computed exactly.
            try:
                value = math.pow(float(base), float(exponent))
            except (OverflowError, ValueError):
                raise self.fail("the power of these numbers is out of range", token) from None
            if not math.isfinite(value):
                raise self.fail("the power of these numbers is out of range", token)
            exact = sp.Pow(base, exponent) if abs(value) < _LARGEST_EXACT_INT and not huge else None
            return exact if exact is not None and exact.is_real else sp.Float(value)
        return sp.Pow(base, sp.Float(exponent) if huge else exponent)

    def atom(self) -> sp.Expr:
        token = self.advance()
        if token.kind == "number":
            return self._number(token)
        if token.kind == "name":
            return self._name(token)
        if token.kind == "op" and token.text == "(":
            expr = self.sum()
            self.expect(")")
            return expr
        found = "end of formula" if token.kind == "end" else repr(token.text)
        raise self.fail(f"expected a number, a variable, a function or '(', found {found}", token)

    def _number(self, token: _Token) -> sp.Expr:
        text = token.text
        if text.isdigit():
            if int(text) >= _LARGEST_EXACT_INT:
                value = float(text)
                if not math.isfinite(value):
                    raise self.fail(f"number {text!r} is out of range", token)
                return sp.Float(value)
            return sp.Integer(int(text))
        value = float(text)
        if not math.isfinite(value):
            raise self.fail(f"number {text!r} is out of range", token)
        return sp.Float(value)

    def _name(self, token: _Token) -> sp.Expr:
        name = token.text
        next_token = self.peek()
        if next_token.kind == "op" and next_token.text == "(":
            return self._call(token)
        if name in self.variables:
            return self.variables[name]
        if name == "pi":
            return sp.pi
        if name in FUNCTIONS:
            raise self.fail(f"function {name!r} must be called, as {name}(...)", token)
        allowed = ", ".join([*self.variables, "pi"])
        raise self.fail(f"unknown name {name!r} (allowed names: {allowed})", token)

    def _call(self, token: _Token) -> sp.Expr:
        name = token.text
        if name not in FUNCTIONS:
            allowed = ", ".join(FUNCTIONS)
            raise self.fail(f"unknown function {name!r} (allowed functions: {allowed})", token)
        function, arity = FUNCTIONS[name]
        self.expect("(")
        args = [self.sum()]
        while self.peek().kind == "op" and self.peek().text == ",":
            self.advance()
            args.append(self.sum())
        self.expect(")")
        if len(args) != arity:
            plural = "argument" if arity == 1 else "arguments"
            raise self.fail(f"{name} takes {arity} {plural}, got {len(args)}", token)
        result = function(*args)
        if name == "atan2" and not isinstance(result, sp.atan2) and result.has(sp.I):
            # sympy writes atan2 of constants whose signs it cannot decide as a complex logarithm
            with contextlib.suppress(TypeError):  # complex arguments: rejected once parsed
                result = sp.Float(math.atan2(float(args[0]), float(args[1])))
        return result


def parse(text: str, variables: Iterable[str] = VARIABLES) -> sp.Expr:
    """Parse a formula into a sympy expression, accepting only the whitelist grammar.

    Parameters
    ----------
    text
        The formula, e.g. ``"(x - 2)**2 + y**2 - 1"``.
    variables
        The variable names allowed (default ``x, y, z, t``). Variables become real sympy symbols.

    Returns
    -------
    sympy.Expr
        The expression, built node by node (never by ``eval`` or ``sympify``).

    Raises
    ------
    ExpressionError
        If the text is empty, too long, or contains anything outside the grammar; the message names
        the offending token and its position.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"a formula must be a string, got {type(text).__name__}", "", None)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"formula longer than {MAX_LENGTH} characters", text[:40], None)
    try:
        return _Parser(text, variables).parse()
    except RecursionError:
        raise ExpressionError("formula nested too deeply", text[:40], None) from None

"""Tests of the whitelist formula parser :mod:`gvfield.model.expr`."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st

import gvfield.model.expr
from gvfield.errors import ExpressionError, GvfieldError
from gvfield.model.expr import FUNCTIONS, MAX_DEPTH, MAX_LENGTH, parse, symbol
from gvfield.model.implicit import Implicit

X, Y, Z, T = (symbol(n) for n in "xyzt")


# -- accepted grammar ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("x**2/9 + y**2 - 1", X**2 / 9 + Y**2 - 1),
        ("x + y + z + t", X + Y + Z + T),
        ("  x\t+\n y ", X + Y),
        ("2", sp.Integer(2)),
        ("0.5", sp.Float(0.5)),
        (".5", sp.Float(0.5)),
        ("3.", sp.Float(3.0)),
        ("1e-3", sp.Float(1e-3)),
        ("2.5E+2", sp.Float(250.0)),
        ("pi", sp.pi),
        ("2*pi*x", 2 * sp.pi * X),
        # precedence and associativity, as in Python
        ("-x**2", -(X**2)),
        ("(-x)**2", X**2),
        ("-2**2", sp.Integer(-4)),
        ("2**3**2", sp.Integer(512)),
        ("(2**3)**2", sp.Integer(64)),
        ("x**y**z", X ** (Y**Z)),
        ("(x**y)**z", (X**Y) ** Z),
        ("2**-1", sp.Rational(1, 2)),
        ("x**-2", X**-2),
        ("2*3+4", sp.Integer(10)),
        ("2*(3+4)", sp.Integer(14)),
        ("8/4/2", sp.Integer(1)),
        ("8-4-2", sp.Integer(2)),
        ("x/y/z", X / (Y * Z)),
        ("x - y - z", X - Y - Z),
        ("x - (y - z)", X - Y + Z),
        ("--x", X),
        ("+x", X),
        ("x - -y", X + Y),
        ("2*x**2*y", 2 * X**2 * Y),
        # functions
        ("sin(x)", sp.sin(X)),
        ("cos(x + y)", sp.cos(X + Y)),
        ("tan(2*x)", sp.tan(2 * X)),
        ("exp(-t)", sp.exp(-T)),
        ("log(x)", sp.log(X)),
        ("sqrt(x**2 + y**2)", sp.sqrt(X**2 + Y**2)),
        ("abs(x)", sp.Abs(X)),
        ("atan2(y, x)", sp.atan2(Y, X)),
        ("sinh(x)", sp.sinh(X)),
        ("cosh(x)", sp.cosh(X)),
        ("tanh(x)", sp.tanh(X)),
        ("sin(cos(x))**2", sp.sin(sp.cos(X)) ** 2),
    ],
)
def test_parse_gives_the_expected_sympy_expression(text: str, expected: sp.Expr) -> None:
    result = parse(text)
    assert result == expected
    assert sp.simplify(result - expected) == 0


def test_variables_are_real_symbols() -> None:
    x = parse("x")
    assert x == symbol("x")
    assert x.is_real
    assert x != sp.Symbol("x")  # a plain (complex) symbol is a different symbol
    # real symbols let sympy simplify: sqrt(x**2) is |x|
    assert parse("sqrt(x**2)") == sp.Abs(X)


def test_custom_variables() -> None:
    u, v = symbol("u"), symbol("v")
    assert parse("u*v + 1", variables=("u", "v")) == u * v + 1
    with pytest.raises(ExpressionError, match=r"unknown name 'x' \(allowed names: u, v, pi\) at position 0"):
        parse("x + u", variables=("u", "v"))


def test_numbers_are_exact_where_python_would_be_exact() -> None:
    assert parse("1/3") == sp.Rational(1, 3)
    assert parse("2**10") == sp.Integer(1024)
    # large integers (not exactly representable) and big powers become floats, not huge exact integers
    big = parse("9007199254740993")
    assert isinstance(big, sp.Float)
    assert float(big) == 9007199254740992.0
    power = parse("2**1000")
    assert isinstance(power, sp.Float)
    assert float(power) == pytest.approx(2.0**1000, rel=1e-15)


def test_every_whitelisted_function_is_accepted_with_its_arity() -> None:
    assert set(FUNCTIONS) == {
        "sin",
        "cos",
        "tan",
        "exp",
        "log",
        "sqrt",
        "abs",
        "atan2",
        "sinh",
        "cosh",
        "tanh",
    }
    for name, (function, arity) in FUNCTIONS.items():
        args = ", ".join(["x", "y"][:arity])
        assert parse(f"{name}({args})") == function(*[X, Y][:arity])


# -- rejections: message names the token and its position -------------------------------------------


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ("__import__('os')", ["unknown function '__import__'", "position 0"]),
        ("x.__class__", ["character '.' is not allowed", "attribute access", "position 1"]),
        ("lambda: 0", ["unknown name 'lambda'", "position 0"]),
        ("open('f')", ["unknown function 'open'", "position 0"]),
        ("1e999999", ["number '1e999999' is out of range", "position 0"]),
        ("x + 1e400", ["number '1e400' is out of range", "position 4"]),
        ("x ^ 2", ["character '^' is not allowed", "use ** for powers", "position 2"]),
        ("'abc'", ['character "\'" is not allowed', "strings are not allowed", "position 0"]),
        ('x + "a"', ["character '\"' is not allowed", "strings are not allowed", "position 4"]),
        ("w + x", ["unknown name 'w'", "position 0"]),
        ("x + w", ["unknown name 'w'", "position 4"]),
        ("x + foo(y)", ["unknown function 'foo'", "position 4"]),
        ("eval(x)", ["unknown function 'eval'", "position 0"]),
        ("sin", ["function 'sin' must be called", "position 0"]),
        ("atan2(x)", ["atan2 takes 2 arguments, got 1", "position 0"]),
        ("1 + atan2(x, y, z)", ["atan2 takes 2 arguments, got 3", "position 4"]),
        ("sin(x, y)", ["sin takes 1 argument, got 2", "position 0"]),
        ("(x + 1", ["expected ')', found end of formula", "position 6"]),
        ("sin(x", ["expected ')', found end of formula", "position 5"]),
        ("x + 1)", ["unexpected ')'", "position 5"]),
        ("x y", ["unexpected 'y'", "position 2"]),
        ("2 x", ["unexpected 'x'", "position 2"]),
        ("x +", ["found end of formula", "position 3"]),
        ("x * * y", ["found '*'", "position 4"]),
        ("()", ["found ')'", "position 1"]),
        ("x[0]", ["character '[' is not allowed", "indexing", "position 1"]),
        ("x = 1", ["character '=' is not allowed", "position 2"]),
        ("x == 1", ["character '=' is not allowed", "position 2"]),
        ("x; y", ["character ';' is not allowed", "position 1"]),
        ("9**9**9**9", ["out of range", "position 4"]),
        ("0**-1", ["out of range", "position 1"]),
        ("(-8)**(1/3)", ["out of range", "position 4"]),
        ("1/0 + x", ["division by zero", "position 1"]),
        ("x + 2/0.0", ["division by zero", "position 5"]),
        ("x/(y - y)", ["division by zero", "position 1"]),
    ],
)
def test_rejections_name_the_token_and_position(text: str, parts: list[str]) -> None:
    with pytest.raises(ExpressionError) as info:
        parse(text)
    message = str(info.value)
    for part in parts:
        assert part in message, (part, message)
    assert repr(text) in message  # the formula is quoted
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, GvfieldError)


@pytest.mark.parametrize(
    ("text", "position"), [("x ^ 2", 2), ("w + x", 0), ("(x + 1", 6), ("x + 1)", 5), ("x.y", 1)]
)
def test_error_carries_text_and_position(text: str, position: int) -> None:
    with pytest.raises(ExpressionError) as info:
        parse(text)
    assert info.value.position == position
    assert info.value.text == text


def test_empty_and_blank_formulas_are_rejected() -> None:
    for text in ("", "   ", "\n\t"):
        with pytest.raises(ExpressionError, match="empty formula"):
            parse(text)


@pytest.mark.parametrize("value", [5, 1.5, None, b"x + y", ["x"], sp.Symbol("x")])
def test_non_string_input_is_rejected(value: object) -> None:
    with pytest.raises(ExpressionError, match=f"a formula must be a string, got {type(value).__name__}"):
        parse(value)  # type: ignore[arg-type]


def test_too_long_text_is_rejected() -> None:
    text = "+".join(["x"] * (MAX_LENGTH // 2 + 1))
    assert len(text) > MAX_LENGTH
    with pytest.raises(ExpressionError, match=f"formula longer than {MAX_LENGTH} characters"):
        parse(text)
    # just under the limit is fine
    assert parse("x" + " " * (MAX_LENGTH - 1)) == X


@pytest.mark.parametrize(
    "text",
    [
        "(" * 5000,
        "(" * 4000 + "x" + ")" * 4000,
        "-" * 9000 + "x",
        "sin(" * 1500 + "x" + ")" * 1500,
        "x" + "**x" * 3000,
    ],
)
def test_deep_nesting_is_rejected_cleanly(text: str) -> None:
    assert len(text) <= MAX_LENGTH
    start = time.perf_counter()
    with pytest.raises(ExpressionError, match="formula nested too deeply"):
        parse(text)
    assert time.perf_counter() - start < 5.0


@pytest.mark.parametrize("text", ["9**9**9**9", "9**9**9", "99**99**99", "2**(2**(2**(2**(2**2))))"])
def test_power_towers_fail_fast(text: str) -> None:
    start = time.perf_counter()
    with pytest.raises(ExpressionError, match=r"the power of these numbers is out of range at position \d+"):
        parse(text)
    assert time.perf_counter() - start < 1.0


_HUGE_POWERS = [
    "9**9**9**9",
    "(1/3)**9**9",
    "3**-9**9",
    "(pi/3)**9**9",
    "(3*x)**9**9",
    "(x/3)**9**9",
    "sqrt(3)**9**9",
    "((3*x)**100)**100",
    "(((3*x)**30)**30)**30",
    "-atan2(5, 5)**5**5",
]


def test_huge_exact_powers_are_never_computed() -> None:
    """sympy would compute 3**387420489 exactly for each of these; in a subprocess, so a hang fails."""
    script = (
        "import sys, time\n"
        "from gvfield.model.expr import parse\n"
        "from gvfield.errors import ExpressionError\n"
        "for text in sys.argv[1:]:\n"
        "    start = time.perf_counter()\n"
        "    try:\n"
        "        parse(text)\n"
        "    except ExpressionError:\n"
        "        pass\n"
        "    print(time.perf_counter() - start)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, *_HUGE_POWERS], capture_output=True, text=True, timeout=60, check=True
    )
    times = [float(line) for line in done.stdout.split()]
    assert len(times) == len(_HUGE_POWERS)
    assert max(times) < 1.0, dict(zip(_HUGE_POWERS, times, strict=True))
    # and what they give: exact where it is cheap, floating point (or out of range) otherwise
    assert float(parse("(1/3)**9**9")) == 0.0
    assert float(parse("3**-9**9")) == 0.0
    assert float(parse("-atan2(5, 5)**5**5")) == 0.0
    assert parse("(1/3)**3") == sp.Rational(1, 27)
    assert parse("(3*x)**2") == 9 * X**2
    assert parse("(pi/4)**2") == sp.pi**2 / 16
    for text in ["(pi/3)**9**9", "(3*x)**9**9", "sqrt(3)**9**9", "((3*x)**100)**100"]:
        with pytest.raises(ExpressionError, match="out of range"):
            parse(text)
    small = parse("(x/3)**9**9")
    assert small.free_symbols == {X}
    assert float(small.subs(X, 1.0)) == 0.0


@pytest.mark.parametrize(
    "text",
    [
        "x*1e308*10 + y",
        "1e300*1e300*x",
        "x*1e308 + y + x*1e308",
        "(1e200*x)**2",
        "*".join(["99999999"] * 50),
        "exp(1e300)*x",
        "sinh(1e15) + y",
    ],
)
def test_numbers_computed_from_the_formula_must_fit_a_float(text: str) -> None:
    with pytest.raises(ExpressionError, match="a number computed from the formula is out of range"):
        parse(text)


@pytest.mark.parametrize(
    ("text", "part"),
    [
        ("log(0) + x", "zoo"),
        ("tan(pi/2)*x", "zoo"),
        ("sqrt(-1) + x", "I"),
        ("sqrt(-4)*x", "I"),
        ("log(-2) + x", "I"),
        ("atan2(0, 0) + x", "undefined (nan)"),
    ],
)
def test_constants_that_are_not_finite_reals_are_rejected(text: str, part: str) -> None:
    with pytest.raises(ExpressionError) as info:
        parse(text)
    assert part in str(info.value)
    assert "not a finite real function" in str(info.value) or "undefined" in str(info.value)


def test_atan2_of_constants_stays_real() -> None:
    assert parse("atan2(1, -1)") == 3 * sp.pi / 4
    assert parse("atan2(-1, 0)") == -sp.pi / 2
    # sympy cannot decide the sign of tan(sinh(2)) and would write a complex logarithm
    value = parse("atan2(8, tan(sinh(2))) + x") - X
    assert isinstance(value, sp.Float)
    assert float(value) == pytest.approx(math.atan2(8, math.tan(math.sinh(2))), rel=1e-15)
    assert not parse("atan2(-1, tan(sinh(2)))*y").has(sp.I)


def test_module_never_evaluates_user_text() -> None:
    source = Path(gvfield.model.expr.__file__).read_text()
    for forbidden in ("eval(", "exec(", "sympify(", "parse_expr(", "sp.S("):
        assert forbidden not in source, forbidden
    # and no call to such a function under any spelling (re.compile of the token pattern is fine)
    banned = {"eval", "exec", "sympify", "parse_expr", "S", "__import__", "lambdify"}
    calls = [node for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Call)]
    assert calls  # the walk sees the module's calls
    for node in calls:
        func = node.func
        if isinstance(func, ast.Name):
            assert func.id not in banned | {"compile"}, ast.unparse(node)
        elif isinstance(func, ast.Attribute):
            assert func.attr not in banned, ast.unparse(node)


def test_malicious_text_does_not_run() -> None:
    for text in ["__import__('os').system('false')", "().__class__.__bases__[0]", "exec('1')"]:
        with pytest.raises(ExpressionError):
            parse(text)


# -- round trip: random expression trees, printed and parsed back -----------------------------------

# A tree is a tuple: ("num", value) | ("var", name) | ("neg", a) | (op, a, b) for op in + - * / ** |
# ("call", name, a[, b]). Printing uses Python's precedence with the fewest parentheses, so the test
# exercises precedence and associativity as well as the grammar.

_LEVEL = {"+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "**": 4}
_UNARY = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "sinh", "cosh", "tanh"]

_numbers = st.one_of(
    st.integers(0, 12).map(lambda n: ("num", str(n), float(n))),
    st.sampled_from(["0.5", "1.25", "2.5", ".75", "3.", "1e-1", "2E0"]).map(lambda s: ("num", s, float(s))),
)
_variables = st.sampled_from(["x", "y", "z", "t", "pi"]).map(lambda n: ("var", n))


def _extend(children: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.tuples(st.sampled_from("+-*/"), children, children),
        st.tuples(
            st.just("**"), children, st.one_of(st.integers(0, 3).map(lambda n: ("num", str(n), n)), children)
        ),
        st.tuples(st.just("neg"), children),
        st.tuples(st.just("call"), st.sampled_from(_UNARY), children),
        st.tuples(st.just("call"), st.just("atan2"), children, children),
    )


_trees = st.recursive(st.one_of(_numbers, _variables), _extend, max_leaves=8)


def _level(tree: tuple) -> int:
    return _LEVEL.get(tree[0], 5)


def _print(tree: tuple) -> str:
    kind = tree[0]
    if kind == "num":
        return tree[1]
    if kind == "var":
        return tree[1]
    if kind == "call":
        return f"{tree[1]}({', '.join(_print(a) for a in tree[2:])})"
    if kind == "neg":
        operand = tree[1]
        text = _print(operand)
        return "-" + (f"({text})" if _level(operand) < 3 else text)
    left, right = tree[1], tree[2]
    lt, rt = _print(left), _print(right)
    if kind == "**":
        lt = f"({lt})" if _level(left) <= 4 else lt  # a**b**c is a**(b**c); (-a)**b needs parentheses
        rt = f"({rt})" if _level(right) < 3 else rt  # x**-y is fine, x**(y+z) is not
        return f"{lt}**{rt}"
    level = _LEVEL[kind]
    lt = f"({lt})" if _level(left) < level else lt
    rt = f"({rt})" if _level(right) <= level else rt
    return f"{lt} {kind} {rt}"


class _Reject(Exception):
    pass


def _evaluate(tree: tuple, env: dict[str, float], scale: list[float]) -> float:
    """Evaluate a tree directly with Python floats and :mod:`math`; track the largest magnitude.

    Points where the function is discontinuous or steep (branch cut of atan2, log/sqrt/powers near 0,
    poles) are rejected: there rounding differences between two evaluation orders are not small.
    """
    kind = tree[0]
    if kind == "num":
        return float(tree[2])
    if kind == "var":
        return env[tree[1]]
    args = [_evaluate(a, env, scale) for a in tree[2 if kind == "call" else 1 :]]
    near_zero = [abs(a) <= 1e-6 * scale[0] for a in args]
    try:
        if kind == "neg":
            value = -args[0]
        elif kind == "call":
            name = tree[1]
            if name == "atan2" and near_zero[0] and args[1] <= 0.0:
                raise _Reject  # the branch cut of atan2
            if name in ("log", "sqrt") and near_zero[0]:
                raise _Reject
            value = abs(args[0]) if name == "abs" else getattr(math, name)(*args)
        elif kind == "+":
            value = args[0] + args[1]
        elif kind == "-":
            value = args[0] - args[1]
        elif kind == "*":
            value = args[0] * args[1]
        elif kind == "/":
            if near_zero[1]:
                raise _Reject
            value = args[0] / args[1]
        else:
            base, exponent = args
            if near_zero[0] and not (exponent >= 0 and float(exponent).is_integer()):
                raise _Reject
            if abs(exponent) > 64:  # sympy splits (pi*x)**3125 into pi**3125*x**3125, which overflows
                raise _Reject
            value = base**exponent
    except (ZeroDivisionError, OverflowError, ValueError):
        raise _Reject from None
    if isinstance(value, complex) or not math.isfinite(value) or abs(value) > 1e6:
        raise _Reject
    scale[0] = max(scale[0], abs(value))
    return value


_coordinate = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)


@given(tree=_trees, x=_coordinate, y=_coordinate, z=_coordinate, t=_coordinate)
def test_printed_trees_parse_back_to_the_same_function(
    tree: tuple, x: float, y: float, z: float, t: float
) -> None:
    env = {"x": x + 0.0, "y": y + 0.0, "z": z + 0.0, "t": t + 0.0, "pi": math.pi}  # + 0.0: no -0.0
    scale = [1.0]
    try:
        expected = _evaluate(tree, env, scale)
    except _Reject:
        assume(False)
    text = _print(tree)
    parsed = parse(text)
    function = sp.lambdify([X, Y, Z, T], parsed, modules="math")
    actual = complex(function(env["x"], env["y"], env["z"], env["t"]))
    assert actual.imag == 0.0, text
    assert math.isclose(actual.real, expected, rel_tol=1e-9, abs_tol=1e-9 * scale[0]), (text, parsed)


def test_printer_uses_python_precedence() -> None:
    """The test's own printer must agree with Python's parser, or the round trip proves little."""
    tree = ("**", ("neg", ("var", "x")), ("**", ("var", "y"), ("neg", ("var", "z"))))
    assert _print(tree) == "(-x)**y**-z"
    tree = ("-", ("var", "x"), ("-", ("var", "y"), ("*", ("var", "z"), ("var", "t"))))
    assert _print(tree) == "x - (y - z * t)"
    tree = ("neg", ("**", ("var", "x"), ("num", "2", 2)))
    assert _print(tree) == "-x**2"
    assert parse(_print(tree)) == -(X**2)


@given(tree=_trees)
def test_printed_trees_are_also_python_and_agree_with_python_structure(tree: tuple) -> None:
    """Each printed tree is valid Python whose AST has the tree's shape (checks the printer itself)."""
    text = _print(tree)
    node = ast.parse(text, mode="eval").body

    def shape(n: ast.AST) -> tuple:
        if isinstance(n, ast.Constant):
            return ("num",)
        if isinstance(n, ast.Name):
            return ("var",)
        if isinstance(n, ast.UnaryOp):
            return ("neg", shape(n.operand))
        if isinstance(n, ast.Call):
            return ("call", n.func.id, *(shape(a) for a in n.args))
        ops = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
        return (ops[type(n.op)], shape(n.left), shape(n.right))

    def tree_shape(t: tuple) -> tuple:
        if t[0] in ("num", "var"):
            return (t[0],)
        if t[0] == "call":
            return ("call", t[1], *(tree_shape(a) for a in t[2:]))
        return (t[0], *(tree_shape(a) for a in t[1:]))

    assert shape(node) == tree_shape(tree), text


@given(st.text(alphabet="xyt0123456789+-*/() .,^'a_[]", max_size=30))
def test_arbitrary_text_either_parses_or_raises_expression_error(text: str) -> None:
    try:
        result = parse(text)
    except ExpressionError as error:
        assert "formula" in str(error)
        if error.position is not None:
            assert 0 <= error.position <= len(text)
    else:
        assert isinstance(result, sp.Basic)
        assert result.free_symbols <= {X, Y, T}


@pytest.mark.parametrize(
    "text",
    [
        "x**" * 200 + "x + y",
        "x**" * (MAX_DEPTH + 1) + "x",
        "exp(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1),
    ],
)
def test_nesting_beyond_the_limit_is_refused_before_sympy_differentiates_it(text: str) -> None:
    """A chain of powers 200 deep parsed before, then RecursionError in the exact derivatives (issue 15,
    item 3): the parser refuses it at the first level beyond MAX_DEPTH, naming the position."""
    with pytest.raises(ExpressionError, match=rf"more than {MAX_DEPTH} levels") as info:
        Implicit(text)
    assert info.value.position is not None and len(str(info.value)) < 500


def test_nesting_at_the_limit_is_accepted_and_differentiated() -> None:
    phi = Implicit("(" * (MAX_DEPTH - 1) + "x" + ")" * (MAX_DEPTH - 1) + " + y**2")
    np.testing.assert_allclose(phi.gradient([[1.0, 2.0]]), [[1.0, 4.0]])

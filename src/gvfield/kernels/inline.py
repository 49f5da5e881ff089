"""Source-level inlining of straight-line functions into generated kernels (internal).

A *straight-line* function is a sequence of assignments followed by one ``return``: every sympy
generated :class:`~gvfield.kernels.parts.KernelPart` function, and the small library functions. A statement
``a, b = f(x, y)`` that calls such a function is replaced by the function's body, with its parameters
substituted by the call's arguments and its locals renamed with a prefix unique to the call site. LLVM
then sees one flat function (faster than a call, and cheaper to compile than numba's IR-level
``inline="always"``). Functions with branches or loops are left as calls. The composite fields' field
loops are written this way (:func:`inlined_function`), with the definitions of the shared modules they
import from (:mod:`gvfield.kernels.shared`).
"""

from __future__ import annotations

import ast
from collections.abc import Collection

__all__ = ["inline_calls", "inlined_function", "inlined_lines"]


def _body(function: ast.FunctionDef) -> list[ast.stmt]:
    """The statements of a function, without its docstring."""
    first = function.body[0]
    docstring = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
    return function.body[1:] if docstring and len(function.body) > 1 else function.body


def _straight_line(function: ast.FunctionDef) -> bool:
    *assignments, last = _body(function)
    simple = all(
        isinstance(s, ast.Assign) and all(isinstance(t, ast.Name) for t in s.targets) for s in assignments
    )
    plain_args = not (function.args.vararg or function.args.kwarg or function.args.kwonlyargs)
    return simple and plain_args and isinstance(last, ast.Return) and last.value is not None


class _Substitute(ast.NodeTransformer):
    """Parameters → argument expressions, locals → prefixed names."""

    def __init__(self, arguments: dict[str, ast.expr], local: set[str], prefix: str) -> None:
        self.arguments, self.local, self.prefix = arguments, local, prefix

    def visit_Name(self, node: ast.Name) -> ast.expr:
        if node.id in self.arguments:
            return ast.copy_location(_copy(self.arguments[node.id]), node)
        if node.id in self.local:
            return ast.copy_location(ast.Name(self.prefix + node.id, node.ctx), node)
        return node


def _copy(node: ast.expr) -> ast.expr:
    return ast.parse(ast.unparse(node), mode="eval").body


def _expand(function: ast.FunctionDef, call: ast.Call, target: ast.expr, prefix: str) -> list[ast.stmt]:
    names = [a.arg for a in function.args.args]
    arguments = dict(zip(names, call.args, strict=True))
    *statements, last = _body(function)
    local = {t.id for s in statements for t in s.targets}
    substitute = _Substitute(arguments, local, prefix)
    body = [substitute.visit(ast.parse(ast.unparse(s)).body[0]) for s in statements]
    result = substitute.visit(_copy(last.value))
    return [*body, ast.Assign(targets=[target], value=result, lineno=0)]


class _Inliner:
    def __init__(self, functions: dict[str, ast.FunctionDef], prefix: str = "_i") -> None:
        self.functions = functions
        self.prefix = prefix
        self.count = 0

    def _call_site(self, statement: ast.stmt) -> tuple[ast.FunctionDef, ast.Call, ast.expr] | None:
        if not (isinstance(statement, ast.Assign) and len(statement.targets) == 1):
            return None
        call = statement.value
        if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and not call.keywords):
            return None
        function = self.functions.get(call.func.id)
        if function is None or len(call.args) != len(function.args.args):
            return None
        return function, call, statement.targets[0]

    def body(self, statements: list[ast.stmt]) -> list[ast.stmt]:
        result: list[ast.stmt] = []
        for statement in statements:
            if isinstance(statement, ast.If | ast.For | ast.While):
                statement.body, statement.orelse = self.body(statement.body), self.body(statement.orelse)
            site = self._call_site(statement)
            if site is None:
                result.append(statement)
                continue
            self.count += 1
            result.extend(_expand(*site, prefix=f"{self.prefix}{self.count}_"))
        return result


def _straight_line_functions(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef) and _straight_line(f)}


def inline_calls(source: str, into: Collection[str]) -> str:
    """Inline the calls to straight-line module-level functions inside the functions named ``into``.

    Parameters
    ----------
    source
        The module's source.
    into
        Names of the module-level functions whose bodies are rewritten.

    Returns
    -------
    str
        The rewritten module source (other functions unchanged).
    """
    tree = ast.parse(source)
    inliner = _Inliner(_straight_line_functions(tree))
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in into:
            node.body = inliner.body(node.body)
    return ast.unparse(ast.fix_missing_locations(tree))


def inlined_function(function: str, definitions: str) -> str:
    """The source of the one function ``function`` defines, with its calls to the straight-line functions
    that ``definitions`` defines inlined (the calls to the others stay: the module imports them)."""
    name = ast.parse(function).body[0].name
    tree = ast.parse(inline_calls(definitions + "\n\n" + function, {name}))
    rewritten = next(node for node in tree.body if isinstance(node, ast.FunctionDef) and node.name == name)
    return ast.unparse(rewritten) + "\n"


def inlined_lines(lines: list[str], definitions: str, prefix: str = "_p") -> list[str]:
    """A block of statements (lines of source, not indented) with its calls to the straight-line functions
    that ``definitions`` defines inlined, their locals renamed ``{prefix}{k}_name`` (k counts the call
    sites); the lines of the rewritten block, to be placed in a function whose other names do not start
    with ``prefix``."""
    inliner = _Inliner(_straight_line_functions(ast.parse(definitions)), prefix)
    block = ast.Module(body=inliner.body(ast.parse("\n".join(lines)).body), type_ignores=[])
    return ast.unparse(ast.fix_missing_locations(block)).split("\n")

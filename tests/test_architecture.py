"""The architecture rules that import-linter does not check (its contracts in pyproject.toml — the layers,
no cycles, matplotlib only in gvfield.plot — run as ``lint-imports`` in ``make test``): no module imports a
private name of another, modules stay small, every subpackage says what it holds and may import."""

from __future__ import annotations

import ast
from pathlib import Path

import gvfield

PACKAGE = Path(gvfield.__file__).parent
#: A module longer than this says why at its top, in a line that starts with "Long: ".
MAX_LINES = 450


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _absolute(module: list[str], is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute module an ``import from`` statement names, in module ``module`` (its dotted parts)."""
    if not node.level:
        return node.module or ""
    base = module if is_package else module[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def private_imports(source: str, module: list[str], is_package: bool = False) -> list[str]:
    """``module.name`` of every underscore name that ``source`` imports from a gvfield module."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.ImportFrom):
            continue
        origin = _absolute(module, is_package, node)
        if origin.split(".")[0] == "gvfield":
            found += [f"{origin}.{a.name}" for a in node.names if a.name.startswith("_")]
    return found


def _dotted(path: Path) -> tuple[list[str], bool]:
    parts = ["gvfield", *path.relative_to(PACKAGE).with_suffix("").parts]
    return (parts[:-1], True) if parts[-1] == "__init__" else (parts, False)


def test_no_module_imports_a_private_name_of_another() -> None:
    found = {
        p.relative_to(PACKAGE).as_posix(): private_imports(p.read_text("utf-8"), *_dotted(p))
        for p in _modules()
    }
    assert {name: names for name, names in found.items() if names} == {}


def test_the_check_sees_private_imports_at_any_depth() -> None:
    source = (
        "from ..kernels.compiler import _hidden, shown\nfrom .composite import _also\nimport numpy as _np\n"
    )
    found = private_imports(source, ["gvfield", "model", "example"])
    assert found == ["gvfield.kernels.compiler._hidden", "gvfield.model.composite._also"]
    assert private_imports("from . import _validate\n", ["gvfield"], is_package=True) == ["gvfield._validate"]


def test_long_modules_say_why() -> None:
    long = {}
    for path in _modules():
        lines = path.read_text("utf-8").splitlines()
        if len(lines) > MAX_LINES and not any(line.lstrip().startswith("Long: ") for line in lines[:40]):
            long[path.relative_to(PACKAGE).as_posix()] = len(lines)
    assert long == {}


def test_every_subpackage_says_what_it_holds_and_may_import() -> None:
    for init in sorted(PACKAGE.glob("*/__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text("utf-8"))) or ""
        assert len(doc.split()) >= 12 and "import" in doc.lower(), init.parent.name

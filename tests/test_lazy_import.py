"""``import gvfield`` is lazy (PEP 562): it loads no numerical library, and each public name imports its
defining module on first use and is that module's object. Fresh interpreters (``sys.executable -c``) show
what an import loads; nothing here measures a time."""

from __future__ import annotations

import ast
import importlib
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import gvfield

#: What ``import gvfield`` and the command line's help must not load.
HEAVY = ("numpy", "numba", "sympy", "scipy", "matplotlib", "yaml", "jsonschema")
_PROBE = """
import json, sys
{code}
print(json.dumps({{"heavy": [m for m in {heavy!r} if m in sys.modules],
                   "gvfield": sorted(m for m in sys.modules if m.split(".")[0] == "gvfield"),
                   "result": result}}))
"""


def _probe(code: str) -> dict:
    """Run ``code`` (which sets ``result``) in a fresh interpreter: the heavy libraries and the gvfield
    modules loaded at its end, and ``result``."""
    source = _PROBE.format(code=code, heavy=HEAVY)
    done = subprocess.run([sys.executable, "-c", source], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def _type_checking_imports() -> list[tuple[str, str]]:
    """(module, name) of each ``from .MODULE import NAME as NAME`` in the ``TYPE_CHECKING`` block of
    gvfield/__init__.py (``from . import X`` gives module ``""``)."""
    tree = ast.parse(Path(gvfield.__file__).read_text("utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING")
    found = []
    for node in block.body:
        assert isinstance(node, ast.ImportFrom) and node.level == 1, ast.unparse(node)
        for alias in node.names:
            assert alias.asname == alias.name, ast.unparse(node)  # an explicit re-export
            found.append((node.module or "", alias.name))
    return found


def test_import_loads_only_the_package_module() -> None:
    probe = _probe("import gvfield\nresult = sorted(vars(gvfield).keys() & set(gvfield.__all__))")
    assert probe == {"heavy": [], "gvfield": ["gvfield"], "result": []}


def test_a_name_imports_its_module_on_first_use_and_is_kept() -> None:
    code = """
import gvfield
before = "circle" in vars(gvfield)
circle = gvfield.circle
from gvfield.model.primitives import circle as defined
result = [before, vars(gvfield)["circle"] is circle, circle is defined]
"""
    probe = _probe(code)
    assert probe["result"] == [False, True, True]
    assert "sympy" in probe["heavy"]  # the probe sees what the primitives load
    assert "gvfield.scenario.files" not in probe["gvfield"]  # and nothing that circle does not need


def test_an_error_class_loads_only_the_errors_module() -> None:
    probe = _probe("from gvfield import ParameterError\nresult = issubclass(ParameterError, ValueError)")
    assert probe == {"heavy": [], "gvfield": ["gvfield", "gvfield.errors"], "result": True}


def test_dir_lists_every_name_without_loading_it() -> None:
    probe = _probe("import gvfield\nnames = dir(gvfield)\nresult = [gvfield.__all__, names]")
    public, names = probe["result"]
    assert set(public) | {"primitives", "scenario", "model", "__version__"} <= set(names)
    assert probe["gvfield"] == ["gvfield"]


def test_the_table_is_the_type_checking_imports() -> None:
    imports = _type_checking_imports()
    names = [(name, module) for module, name in imports if module]
    assert dict(names) == gvfield._EXPORTS and list(gvfield._EXPORTS.items()) == names
    assert sorted(gvfield.__all__) == sorted(gvfield._EXPORTS)
    assert len(gvfield.__all__) == len(set(gvfield.__all__)) == 73
    assert [name for module, name in imports if not module] == list(gvfield._SUBMODULES)


def test_every_public_name_is_the_object_of_its_defining_module() -> None:
    reference: dict = {}  # the TYPE_CHECKING imports, run as Python runs them
    for module, name in _type_checking_imports():
        exec(f"from gvfield.{module} import {name}" if module else f"import gvfield.{name}", reference)
    for name in gvfield.__all__:
        assert getattr(gvfield, name) is reference[name], name
        assert vars(gvfield)[name] is reference[name], name  # kept: the next access is a plain lookup
    assert gvfield.circle is importlib.import_module("gvfield.model.primitives").circle
    assert gvfield.primitives is importlib.import_module("gvfield.model.primitives")
    star: dict = {}
    exec("from gvfield import *", star)
    assert [name for name in gvfield.__all__ if star.get(name) is not reference[name]] == []


def test_every_submodule_is_reachable_from_the_package() -> None:
    # every module but the entry point of `python -m gvfield` (which runs the command line on import)
    on_disk = sorted(info.name for info in pkgutil.iter_modules(gvfield.__path__) if info.name != "__main__")
    assert sorted(gvfield._SUBMODULES) == on_disk
    for name in on_disk:
        assert getattr(gvfield, name) is importlib.import_module(f"gvfield.{name}"), name
    probe = _probe("import gvfield\nresult = gvfield.scenario.load_scenario.__module__")
    assert probe["result"] == "gvfield.scenario.files"


def test_an_unknown_name_raises_the_standard_attribute_error() -> None:
    with pytest.raises(AttributeError, match=r"^module 'gvfield' has no attribute 'no_such_name'$") as info:
        gvfield.no_such_name  # noqa: B018 - the access is the test
    assert info.value.name == "no_such_name" and info.value.obj is gvfield
    assert not hasattr(gvfield, "no_such_name")
    with pytest.raises(ImportError, match="cannot import name 'no_such_name' from 'gvfield'"):
        exec("from gvfield import no_such_name", {})


def test_the_command_line_help_loads_no_numerical_library() -> None:
    code = """
import contextlib, io
from gvfield.cli import main
result = []
for command in ([], ["demo"], ["run"], ["check"], ["show"], ["bench"]):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main([*command, "--help"])
    result.append([code, out.getvalue().startswith(" ".join(["usage: gvfield", *command]))])
"""
    probe = _probe(code)
    assert probe["result"] == [[0, True]] * 6
    assert probe["heavy"] == []
    # gvfield.bench's package holds constants only (the benchmark names the parser offers)
    assert set(probe["gvfield"]) == {"gvfield", "gvfield.bench", "gvfield.cli", "gvfield.errors"}


def test_checking_the_paper_scenarios_needs_no_scipy() -> None:
    """``gvfield check`` of Simulations I and II (level sets, equilibria, insets, C.3's simulations) runs
    on numpy and the compiled kernels: scipy.optimize and scipy.integrate (0.5 s to import) stay unloaded."""
    code = """
import contextlib, io
from gvfield.cli import main
codes = []
for name in ("simulation1", "simulation2"):
    with contextlib.redirect_stdout(io.StringIO()):
        codes.append(main(["check", name]))
result = [codes, [m for m in ("scipy.optimize", "scipy.integrate") if m in sys.modules]]
"""
    assert _probe(code)["result"] == [[0, 0], []]

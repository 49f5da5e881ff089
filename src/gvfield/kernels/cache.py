"""Generated modules on disk: where they live, writing and importing them, memoized per process.

Every generated module (a composite's or a baseline's kernels, a batch loop) is imported through
:func:`load_module`: its file name is the hash of its source, in ``$GVFIELD_CACHE_DIR/kernels`` (default
``~/.cache/gvfield/kernels``), and numba caches the machine code beside it (``__pycache__``), so a second
run — or a second scenario of the same structure — compiles nothing. Writing the file and the first
compilation of each of its functions run under a file lock (:mod:`gvfield.kernels.locks`), so processes
that need one structure at once compile it once.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import threading
from pathlib import Path
from types import ModuleType

from .locks import module_lock, serialize_compilation
from .parts import structure_hash

__all__ = ["cache_dir", "cache_info", "load_module"]

_MODULES: dict[str, ModuleType] = {}
_STATS = {"written": 0, "imported": 0, "reused": 0}
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Where generated kernel modules (and numba's cache of them) live."""
    root = os.environ.get("GVFIELD_CACHE_DIR")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "gvfield"


def cache_info() -> dict[str, int]:
    """Counts since start-up: kernel files ``written``, modules ``imported``, in-process ``reused``."""
    return dict(_STATS)


def load_module(source: str) -> ModuleType:
    """Import the module with this source (writing it to the cache the first time).

    The module is named ``gvfield_kernels.gvk_<hash>`` (in :data:`sys.modules`, so that other generated
    modules import from it) and memoized: a second call with the same source returns the same module.
    The first compilation of each signature of its numba functions runs under the module's file lock
    ``gvk_<hash>.lock`` (:func:`~gvfield.kernels.locks.serialize_compilation`).
    """
    key = structure_hash(source)
    with _LOCK:
        if key in _MODULES:
            _STATS["reused"] += 1
            return _MODULES[key]
        directory = cache_dir() / "kernels"
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"gvk_{key}.py"
        lock = module_lock(path.with_suffix(".lock"))
        with lock:  # numba's cache index is keyed to the file's stamp: one writer, and only once
            if not path.exists() or path.read_text() != source:
                tmp = path.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_text(source)
                tmp.replace(path)
                _STATS["written"] += 1
        module = _import(f"gvfield_kernels.gvk_{key}", path)
        serialize_compilation(module, lock)
        _STATS["imported"] += 1
        _MODULES[key] = module
        return module


def _import(name: str, path: Path) -> ModuleType:
    """Execute the file ``path`` as the module ``name`` (registered in :data:`sys.modules`)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module

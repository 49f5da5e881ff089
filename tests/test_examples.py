"""The example scripts run and write their figures.

Each script runs as ``__main__`` in this interpreter (``runpy``), in a fresh working directory: the same
code a user runs with ``python examples/<name>.py``, without paying a new interpreter's imports per script.
"""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

EXAMPLES = Path(__file__).parent.parent / "examples"


@pytest.mark.parametrize("name", ["simulation1", "simulation2", "simulation3", "simulation4"])
def test_example_runs(name, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.argv", [str(EXAMPLES / f"{name}.py")])
    try:
        runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
    finally:
        plt.close("all")
    assert "completed" in capsys.readouterr().out
    assert (tmp_path / f"{name}.png").stat().st_size > 10_000

"""The Python examples of the README run as written (the docs stay true)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def test_readme_examples_run() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)  # our own documentation, not user text
        if "run" in namespace:
            assert namespace["run"].status == "completed"
            assert not namespace["run"].metrics.entered_repulsive

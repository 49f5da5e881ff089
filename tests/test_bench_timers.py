"""The bench's measured processes run as on a user's machine: with bytecode caching on."""

from __future__ import annotations

import subprocess
import sys

from gvfield.bench.interactive_timers import user_environment


def test_measured_processes_write_bytecode_even_where_the_parent_does_not() -> None:
    env = user_environment({"PYTHONDONTWRITEBYTECODE": "1", "PATH": "/bin", "GVFIELD_CACHE_DIR": "/tmp/x"})
    assert env == {"PATH": "/bin", "GVFIELD_CACHE_DIR": "/tmp/x"}
    code = "import sys; print(sys.dont_write_bytecode)"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"

"""Field-evaluation benchmark: ``python benchmarks/bench_field.py`` = ``gvfield bench field``."""

import sys

from gvfield.bench.field import main

if __name__ == "__main__":
    sys.exit(main())

"""Batch-simulation benchmark: ``python benchmarks/bench_simulate.py`` = ``gvfield bench simulate``."""

import sys

from gvfield.bench.simulate import main

if __name__ == "__main__":
    sys.exit(main())

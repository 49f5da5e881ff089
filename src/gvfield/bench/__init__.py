"""Benchmarks shipped with the package (``gvfield bench``): rates and ratios measured in one run.

- :mod:`gvfield.bench.field` — field evaluation: the compiled kernels against the NumPy reference, a
  naive loop and a hand-written ceiling; the single-point call; compile and cache-load times; ℝ³ and ℝ⁴.
- :mod:`gvfield.bench.simulate` — batch simulation against loops of ``simulate`` and ``solve_ivp``; 3D,
  switching fields and unicycles in the batch; the deployment controller's tick.

- :mod:`gvfield.bench.quality` — the guidance-quality benchmark: the paper's fields and the baselines on
  the random scenarios of :mod:`gvfield.bench.scenarios` (``gvfield bench quality``; not part of
  ``gvfield bench`` alone, which runs the speed benchmarks); its runner and command line in
  :mod:`gvfield.bench.quality_run`, its report in :mod:`gvfield.bench.quality_report`, its files and
  galleries in :mod:`gvfield.bench.quality_files`, the tuning of the baselines in
  :mod:`gvfield.bench.tuning`.
- :mod:`gvfield.bench.interactive` — what a user waits for (issue 14): ``gvfield check``, ``gvfield run``,
  exact simulation, a new structure's first evaluation, ``import gvfield``, the ℝ³ kernels and the batch at
  equal accuracy, old figure and new (``gvfield bench interactive``; not part of ``gvfield bench`` alone).
- :mod:`gvfield.bench.huber` — Huber et al.'s comparison protocol on Simulation I's world
  (``gvfield bench huber``).

They are measurements, not tests: nothing here asserts a time. Imports every layer below the command
line (:mod:`gvfield.paper` and below).
"""

#: The speed benchmarks that ``gvfield bench`` runs.
BENCHMARKS = ("field", "simulate")
#: Per ``gvfield bench NAME``, the module of this package whose ``main(argv)`` runs it.
COMMANDS = {
    "field": "field",
    "simulate": "simulate",
    "quality": "quality_run",
    "huber": "huber",
    "interactive": "interactive",
}

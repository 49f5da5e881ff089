"""Compiled kernels: code generation from the sympy model, the numba kernel library, generated point
functions and loops, compiled fields and the on-disk cache.

The lowest layer: it imports nothing of gvfield but :mod:`gvfield.errors` and :mod:`gvfield.validation`;
the model objects hand it their structure (duck-typed) and get compiled functions back. Its modules:
:mod:`~gvfield.kernels.parts` (what an implicit function contributes), :mod:`~gvfield.kernels.formulas`
(the guiding fields per dimension), :mod:`~gvfield.kernels.library` (the numba building blocks),
:mod:`~gvfield.kernels.shared` (the generated modules every structure shares: the library, the functions of
a dimension, each kernel part — compiled once per cache), :mod:`~gvfield.kernels.source` (small source
writers), :mod:`~gvfield.kernels.inline` (source-level inlining, for the field's loop),
:mod:`~gvfield.kernels.layout` (the parameter vector), :mod:`~gvfield.kernels.compiler` (a composite field's
kernel module, :class:`~gvfield.kernels.compiler.CompiledField`),
:mod:`~gvfield.kernels.cache` (writing, importing and memoizing generated modules) and
:mod:`~gvfield.kernels.locks` (one compilation per module across processes).
"""

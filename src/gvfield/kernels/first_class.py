"""A compiled function passed to compiled code as a numba *first-class function*, its address looked up once.

The compiled DOP853 integrator (:mod:`gvfield.simulation.dop853`) and the batch loops
(:mod:`gvfield.batch.functions`) are compiled once, for argument types ``numba.types.FunctionType(sig)``, and
take each structure's functions at run time. Passed as a dispatcher, a function would have its address
looked up, and its type built, by numba at every call of the compiled code (some 60 µs for each function);
:class:`FirstClass` does it once.
"""

from __future__ import annotations

from typing import Any

from numba.core.dispatcher import Dispatcher
from numba.core.types import FunctionType, WrapperAddressProtocol

__all__ = ["FirstClass"]


class FirstClass(WrapperAddressProtocol):
    """``function`` as a first-class function of the type ``kind``: compiled (or loaded from numba's cache)
    for that signature once, its address looked up once.

    Parameters
    ----------
    function
        A numba dispatcher (``numba.njit``); kept alive with its machine code.
    kind
        The ``FunctionType`` whose signature it is compiled for.
    """

    def __init__(self, function: Dispatcher, kind: FunctionType) -> None:
        self.function = function  # keeps the machine code alive
        self._numba_type_ = kind
        result = function.get_compile_result(kind.signature)
        self._address = result.library.get_pointer_to_function(result.fndesc.llvm_cfunc_wrapper_name)

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self) -> Any:
        return self._numba_type_.signature

"""The adaptive Dormand–Prince 8(5,3) scheme of the batch loops (``simulate_batch(method="dop853")``):
generated straight-line sources of its trial step, its initial step and its step-size control.

The loops of :mod:`gvfield.batch.loops`, :mod:`~gvfield.batch.switching` and :mod:`~gvfield.batch.cars`
are written for the scalars of the state (x0, …, x{n-1}, and θ for the cars); these sources are too. The
stage lines are generated from the tableau of :mod:`gvfield.simulation.dop853_tableau` (its nonzero
entries, with their float64 values), and the formulas are those of the compiled integrator of ``simulate``
(:mod:`gvfield.simulation.dop853_core`, scipy's ``DOP853``):

- the stages ``k_s = f(t + C_s h, x + h Σ_{j<s} A_sj k_j)``, s = 0 … 11, and ``y = x + h Σ B_s k_s``
  (:func:`trial_source`); the 13th stage f(t + h, y) has no weight in the error estimate and is not
  evaluated (the next step's first stage is evaluated again: a step costs 12 evaluations, as scipy's);
- the error norm ``‖e‖ = |h| ‖e₅‖² / √((‖e₅‖² + 0.01 ‖e₃‖²) n)``, ``e_k = Σ E_k,s k_s / scale``,
  ``scale = atol + max(|x|, |y|) rtol``;
- the step-size control (:func:`advance_source`): a step is accepted when ‖e‖ < 1 and every stage is finite,
  the next |h| is ``|h| min(10, 0.9 ‖e‖^(-1/8))`` (at most |h| after a rejection), a rejected step is
  retried with |h| times ``max(0.2, 0.9 ‖e‖^(-1/8))`` — 0.2 when a stage or the new state is not finite —
  |h| is clipped to ``max_step`` and to the end time, and a step below 10 · spacing(t) ends the trajectory
  (``diverged``); a stage at a singular point of the field ends it at once (``reached_singular_set``);
- the initial step of scipy's ``select_initial_step`` (:func:`first_step_source`).

Each source is a format of the call of the right-hand side (``call``: a format string of ``{state}`` and
``{t}``, returning the state's rates then ``outputs``), so the single integrator, the switching modes and
the cars share them. The loops' templates take the pieces that depend on the scheme from
:func:`scheme_pieces` (RK4's or :func:`adaptive_pieces`), their argument types from :func:`scheme_types`
and :func:`counts_type`.
"""

from __future__ import annotations

from ..kernels.source import joined, numbered
from ..simulation.dop853_tableau import E3, E5, N_STAGES, A, B, C
from .functions import INT_MATRIX

__all__ = [
    "DOP853_JIT",
    "METHODS",
    "adaptive_head",
    "adaptive_pieces",
    "advance_source",
    "counts_type",
    "first_step_source",
    "partial_source",
    "scheme_pieces",
    "scheme_types",
    "stage_lines",
    "trial_source",
]

#: The decorator of the scheme's functions: compiled once per loop module and called (not inlined: the
#: stages are long, and the bisections and the step control call them from several places).
DOP853_JIT = '@numba.njit(cache=True, error_model="numpy")'


def _weighted(row, stages: range, i: int) -> str:
    """``c_0 * k0_i + c_1 * k1_i + …`` over the nonzero coefficients of ``row`` (``0.0`` if none)."""
    terms = [f"{float(row[j])!r} * k{j}_{i}" for j in stages if row[j] != 0.0]
    return " + ".join(terms) if terms else "0.0"


def stage_lines(state: list[str], call: str, outputs: str) -> list[str]:
    """The lines of the 12 stages ``k{s}_0, …, <outputs> = call(x + h Σ_{j<s} A_sj k_j, t + C_s h)``.

    ``call`` formats ``{state}`` and ``{t}``; ``outputs`` formats the stage number ``{k}`` (e.g.
    ``"f{k}"``: the flags of stage k)."""
    lines = []
    for s in range(N_STAGES):
        shifted = [f"{v} + ({_weighted(A[s], range(s), i)}) * h" for i, v in enumerate(state)] if s else state
        at = f"t + {float(C[s])!r} * h" if s else "t"
        lhs = joined([*numbered(f"k{s}_", len(state)), outputs.format(k=s)])
        lines.append(f"    {lhs} = {call.format(state=joined(shifted), t=at)}")
    return lines


def _error_lines(state: list[str]) -> list[str]:
    """``err``: scipy's DOP853 error norm of the step x → y (``rtol``, ``atol``, ``h`` in scope; the names
    ``sc{i}``, ``e5_{i}``, ``e3_{i}``, ``err5``, ``err3``, which no stage output may take)."""
    n = len(state)
    lines = []
    for i, v in enumerate(state):
        lines.append(f"    sc{i} = atol + max(abs({v}), abs(y{i})) * rtol")
        lines.append(f"    e5_{i} = ({_weighted(E5, range(N_STAGES + 1), i)}) / sc{i}")
        lines.append(f"    e3_{i} = ({_weighted(E3, range(N_STAGES + 1), i)}) / sc{i}")
    lines.append(f"    err5 = {' + '.join(f'e5_{i} * e5_{i}' for i in range(n))}")
    lines.append(f"    err3 = {' + '.join(f'e3_{i} * e3_{i}' for i in range(n))}")
    zero = "err5 == 0.0 and err3 == 0.0"
    lines.append(f"    err = 0.0 if {zero} else abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * {n})")
    return lines


def trial_source(
    name: str, functions: str, state: list[str], args: str, call: str, outputs: str, returns: str,
    checks: tuple[str, ...] = (),
) -> str:  # fmt: skip
    """``name(functions, state…, t, h, args, rtol, atol) -> (y…, flags, returns…, err)``: one DOP853 trial
    step of length h, its flags (the stages' ``f{k}`` ORed; FLAG_NONFINITE if y is not finite) and its
    error norm ``err``. ``returns`` are expressions of the stages (e.g. the speed |k0|), ``checks`` lines
    run before the return (they may raise ``fl`` or ``err``)."""
    y = numbered("y", len(state))
    lines = [DOP853_JIT, f"def {name}({functions}, {joined(state)}, t, h, {args}, rtol, atol):"]
    lines += stage_lines(state, call, outputs)
    lines += [f"    y{i} = {v} + ({_weighted(B, range(N_STAGES), i)}) * h" for i, v in enumerate(state)]
    flags = " | ".join(outputs.split(",")[0].format(k=s) for s in range(N_STAGES))
    finite = " + ".join(f"({v} - {v})" for v in y)
    lines.append(f"    fl = {flags} | (0 if {finite} == 0.0 else 2)  # FLAG_NONFINITE")
    lines += _error_lines(state)
    lines += [f"    {line}" for line in checks]
    lines.append(f"    return {joined(y)}, fl, {returns}, err")
    return "\n".join(lines) + "\n"


def partial_source(name: str, trial: str, functions: str, state: list[str], args: str, extras: int) -> str:
    """``name(functions, state…, t, h, args) -> (y…, flags, extras…)``: the trial step without its error
    (the bisections' partial steps of the same scheme)."""
    y = joined([*numbered("y", len(state)), "fl", *numbered("r", extras)])
    return (
        f"{DOP853_JIT}\ndef {name}({functions}, {joined(state)}, t, h, {args}):\n"
        f"    {y}, _err = {trial}({functions}, {joined(state)}, t, h, {args}, 1.0, 1.0)\n"
        f"    return {y}\n"
    )


def first_step_source(name: str, functions: str, state: list[str], args: str, call: str, outputs: str) -> str:
    """``name(functions, state…, t, t_end, args, tol) -> |h|``: scipy's ``select_initial_step`` for an
    error estimator of order 7 (``tol`` = [rtol, atol, max_step]); ``max_step`` where it is not a positive
    number (a non-finite start: the first trial step decides)."""
    n = len(state)
    a, b = numbered("a", n), numbered("b", n)
    rms = "math.sqrt(({}) / {})".format
    moved = joined([f"{v} + h0 * a{i}" for i, v in enumerate(state)])
    lines = [DOP853_JIT, f"def {name}({functions}, {joined(state)}, t, t_end, {args}, tol):"]
    lines.append(f"    {joined([*a, outputs.format(k='a')])} = {call.format(state=joined(state), t='t')}")
    lines += [f"    sc{i} = tol[1] + abs({v}) * tol[0]" for i, v in enumerate(state)]
    lines.append(f"    d0 = {rms(' + '.join(f'({v} / sc{i}) ** 2' for i, v in enumerate(state)), n)}")
    lines.append(f"    d1 = {rms(' + '.join(f'(a{i} / sc{i}) ** 2' for i in range(n)), n)}")
    lines.append("    h0 = min(1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1, t_end - t)")
    lines.append(f"    {joined([*b, outputs.format(k='b')])} = {call.format(state=moved, t='t + h0')}")
    lines.append(f"    d2 = {rms(' + '.join(f'((b{i} - a{i}) / sc{i}) ** 2' for i in range(n)), n)} / h0")
    lines.append("    small = d1 <= 1e-15 and d2 <= 1e-15")
    lines.append("    h1 = max(1e-6, h0 * 1e-3) if small else (0.01 / max(d1, d2)) ** 0.125")
    lines.append("    h = min(100.0 * h0, h1, t_end - t, tol[2])")
    lines.append("    return h if h > 0.0 else tol[2]")
    return "\n".join(lines) + "\n"


_ADVANCE = '''{jit}
def {name}({functions}, {x}, t, h_abs, t_end, {args}, tol):
    """One accepted DOP853 step from (t, x) under scipy's step-size control (tol = [rtol, atol, max_step]):
    (y…, flags, {extras}, h, the next |h|, the rejected trials). Flags 0: accepted; FLAG_SINGULAR: a stage
    reached the singular set; FLAG_NONFINITE: the step fell below 10 spacing(t) (y is x then)."""
    min_step = 10.0 * (np.nextafter(t, np.inf) - t)
    if h_abs > tol[2]:
        h_abs = tol[2]
    elif h_abs < min_step:
        h_abs = min_step
    rejected = 0
    while True:
        if h_abs < min_step:
            return {x}, 2, {zeros}, 0.0, h_abs, rejected
        t_new = t + h_abs
        if t_new > t_end:
            t_new = t_end
        h = t_new - t
        {y}, fl, {extras}, err = {trial}({functions}, {x}, t, h, {args}, tol[0], tol[1])
        if fl & 1:
            return {y}, 1, {extras}, h, h_abs, rejected
        if fl == 0 and err < 1.0:
            factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err**-0.125)
            if rejected > 0:
                factor = min(1.0, factor)
            return {y}, 0, {extras}, h, abs(h) * factor, rejected
        h_abs = abs(h) * (0.2 if fl != 0 or err != err else max(0.2, 0.9 * err**-0.125))
        rejected += 1
'''


def advance_source(
    name: str, trial: str, functions: str, state: list[str], args: str, extras: list[str]
) -> str:
    """``name(functions, state…, t, h_abs, t_end, args, tol) -> (y…, flags, extras…, h, next |h|,
    rejected)``: the accepted step of the trial step ``trial`` (:func:`trial_source`) under scipy's
    step-size control (the module docstring)."""
    names = {
        "jit": DOP853_JIT, "name": name, "functions": functions, "x": joined(state), "args": args,
        "y": joined(numbered("y", len(state))), "extras": joined(extras), "trial": trial,
        "zeros": joined(["0.0"] * len(extras)),
    }  # fmt: skip
    return _ADVANCE.format(**names)


#: The methods of ``simulate_batch``: the loops' schemes.
METHODS = ("rk4", "dop853")


_RK4_PIECES = {
    "scheme_args": "t0, h, steps", "stall": "stall_steps", "counts": "", "scheme": "RK4",
    "still": "still = still + 1 if speed < stall_speed else 0", "stalled": "still >= stall_steps",
    "finish": "",
}  # fmt: skip


def scheme_pieces(method: str, step: str = "h") -> dict[str, str]:
    """The pieces of the loop templates that depend on the scheme (``method``: ``"rk4"``, ``"dop853"``;
    ``step``: the name of the loop's step), but for its head."""
    return dict(_RK4_PIECES) if method == "rk4" else adaptive_pieces(step)


def scheme_types(method: str, rk4: tuple, adaptive: tuple) -> tuple:
    """The argument types of a loop after its starts: ``rk4`` or (DOP853) ``adaptive``."""
    return rk4 if method == "rk4" else adaptive


def counts_type(method: str) -> tuple:
    """The types of the outputs after ``track``: none with RK4, ``counts`` with DOP853."""
    return () if method == "rk4" else (INT_MATRIX,)


def adaptive_pieces(step: str) -> dict[str, str]:
    """The pieces of a loop template that the adaptive scheme changes, besides its head: the arguments
    after the starts (``t0, t_end, tol``), the stall by time (the accepted step is named ``step``), the
    ``counts`` output ``(N, 2)`` of the accepted and rejected steps, written at the end."""
    return {
        "scheme_args": "t0, t_end, tol", "stall": "stall_time", "counts": "    counts,\n", "scheme": "DOP853",
        "still": f"still = still + {step} if speed < stall_speed else 0.0", "stalled": "still >= stall_time",
        "finish": "\n        counts[i, 0], counts[i, 1] = accepted, rejected",
    }  # fmt: skip


def adaptive_head(first: str, advance: str, outputs: str, step: str, indent: int = 8) -> str:
    """The head of an adaptive loop: the counters, the initial step (``first``: the call of
    :func:`first_step_source`), ``while t < t_end`` and the accepted step (``advance``: the call of
    :func:`advance_source`, returning ``outputs``, then the step ``step``, the next |h| and the rejected
    trials)."""
    pad = " " * indent
    return (
        f"{pad}accepted, rejected, h_abs = 0, 0, {first}\n"
        f"{pad}while t < t_end:\n"
        f"{pad}    {outputs}, {step}, h_abs, retried = {advance}\n"
        f"{pad}    accepted, rejected = accepted + (1 if fl == 0 else 0), rejected + retried"
    )

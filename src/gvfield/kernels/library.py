"""Scalar numba building blocks of the compiled kernels (internal).

Below its imports the file has two sections, each starting at a marker line ``# --- <section> library
---``: the *kernel library* (``bump``, ``_sign``) and the *baseline library* (the exact QP of the barrier
filter, ``qp_solve`` and ``qp_jacobian``). Each becomes a shared generated module
(:mod:`gvfield.kernels.shared`, which writes the imports and the same ``_jit`` decorator), compiled once per
kernel cache and imported by the structures' modules; their file names are hashes of this code, so a change
here gives new modules and never a stale cache. This module itself is importable so that these functions can
be tested against the NumPy reference directly. Formulas: see :mod:`gvfield.model.blending`. The
dimension-specific functions (guiding fields, normalization, ϖ) are generated per dimension by
:mod:`gvfield.kernels.formulas`.
"""

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, error_model="numpy", nogil=True)

# --- kernel library ---


@_jit
def _sign(x):
    return 0.0 if x == 0.0 else math.copysign(1.0, x)


@_jit
def bump(f, c, l1, l2):
    """(S, Z, dS/dφ) of the zero-in/zero-out functions, as logistics of l1/(c-φ) - l2/φ."""
    if f <= c:
        return 0.0, 1.0, 0.0
    if f >= 0.0:
        return 1.0, 0.0, 0.0
    if f != f:
        return f, f, f
    level = l2 * c / (l1 + l2)
    if f == level:
        u = 0.0
    else:
        u = l1 / (c - f) - l2 / f
        if u != u:
            u = math.inf if f > level else -math.inf
    e = math.exp(-abs(u))
    small = e / (1.0 + e)
    big = 1.0 - small
    if u >= 0.0:
        s, z = big, small
    else:
        s, z = small, big
    w = s * z
    if w == 0.0:
        return s, z, 0.0
    return s, z, w * (l1 / ((c - f) * (c - f)) + l2 / (f * f))


# --- baseline library ---
# The exact QP of gvfield.baselines.BarrierFilter, imported only by the baselines' kernels. A problem of m
# constraints in ℝⁿ lives in one flat work array (one allocation per point), at the offsets of qp_offsets:
# A row-major (m·n), b (m), u_ref (n) set by the caller; u (n) and λ (m) written by qp_solve; then the
# scratch: ‖aⱼ‖ (m), aⱼᵀu_ref (m), the right-hand side (K = min(n, m)), the Gram matrix (K²), the active
# set's indices (K), the candidate (n + m) and the best candidate of a size (n + m).
KKT_TOLERANCE = 1e-10
INDEPENDENT = 1e-12


@_jit
def qp_offsets(m, n):
    """(b, u_ref, u, λ, ‖a‖, rhs, Gram, indices, candidate, best, length) of the work array (aⱼᵀu_ref
    follows ‖a‖)."""
    k = min(n, m)
    b = m * n
    ref = b + m
    u = ref + n
    lam = u + n
    norms = lam + m
    rhs = norms + 2 * m
    gram = rhs + k
    index = gram + k * k
    trial = index + k
    best = trial + n + m
    return b, ref, u, lam, norms, rhs, gram, index, trial, best, best + n + m


@_jit
def qp_size(m, n):
    """The length of the work array of :func:`qp_solve` for m constraints in ℝⁿ."""
    return qp_offsets(m, n)[10]


@_jit
def _lu_solve(G, g, R, r, k, cols):
    """G X = R in place (R ← X, G ← its LU factors) for the k × k matrix G[g:g + k²] and the k × cols
    matrix R[r:r + k·cols] (both row-major), by Gaussian elimination with partial pivoting as LAPACK's
    gesv; returns det G (0 where a pivot vanishes)."""
    det = 1.0
    for c in range(k):
        pivot = c
        for i in range(c + 1, k):
            if abs(G[g + i * k + c]) > abs(G[g + pivot * k + c]):
                pivot = i
        diagonal = G[g + pivot * k + c]
        if diagonal == 0.0:
            return 0.0
        if pivot != c:
            det = -det
            for j in range(k):
                G[g + c * k + j], G[g + pivot * k + j] = G[g + pivot * k + j], G[g + c * k + j]
            for j in range(cols):
                R[r + c * cols + j], R[r + pivot * cols + j] = R[r + pivot * cols + j], R[r + c * cols + j]
        det *= diagonal
        for i in range(c + 1, k):
            factor = G[g + i * k + c] / diagonal
            for j in range(c, k):
                G[g + i * k + j] -= factor * G[g + c * k + j]
            for j in range(cols):
                R[r + i * cols + j] -= factor * R[r + c * cols + j]
    for c in range(k - 1, -1, -1):
        for j in range(cols):
            s = R[r + c * cols + j]
            for q in range(c + 1, k):
                s -= G[g + c * k + q] * R[r + q * cols + j]
            R[r + c * cols + j] = s / G[g + c * k + c]
    return det


@_jit
def _next_subset(w, index, k, m):
    """The next k-subset of range(m) after ``w[index:index + k]`` in lexicographic order
    (itertools.combinations'), in place; False after the last."""
    j = k - 1
    while j >= 0 and w[index + j] == m - k + j:
        j -= 1
    if j < 0:
        return False
    w[index + j] += 1.0
    for q in range(j + 1, k):
        w[index + q] = w[index + q - 1] + 1.0
    return True


@_jit
def _dot(w, i, j, n):
    """Σ_q w[i + q] w[j + q]."""
    s = 0.0
    for q in range(n):
        s += w[i + q] * w[j + q]
    return s


@_jit
def _copy(w, target, source, count):
    """w[target:target + count] = w[source:source + count]."""
    for q in range(count):
        w[target + q] = w[source + q]


@_jit
def _qp_candidate(w, m, n, k, out, ref_norm, size_best):
    """The KKT candidate of the active set S (the k indices in the work array): λ_S = G_S⁻¹(b_S − A_S u_ref),
    u = u_ref + A_Sᵀλ_S, into ``w[out:out + n + m]`` (u, then λ with zeros off S); returns its scaled KKT
    residual, the larger of max (bⱼ − aⱼᵀu)/(1 + |bⱼ| + ‖aⱼ‖‖u‖) and max −λⱼ‖aⱼ‖/(1 + ‖u_ref‖) (∞ for
    dependent normals: det G_S ≤ 10⁻¹² ∏(G_S)ᵢᵢ). Once the residual is known to exceed both 10⁻¹⁰ and
    ``size_best`` the candidate can be neither the answer nor kept: a lower bound of it is returned then
    (and u is not computed when λ_S alone shows it)."""
    b, ref, _, _, norms, rhs, gram, index, _, _, _ = qp_offsets(m, n)
    diagonal = 1.0
    for a in range(k):
        ja = int(w[index + a])
        for c in range(k):
            w[gram + a * k + c] = _dot(w, ja * n, int(w[index + c]) * n, n)
        diagonal *= w[gram + a * k + a]
        w[rhs + a] = w[b + ja] - _dot(w, ja * n, ref, n)
    if not diagonal > 0.0:
        return math.inf
    if k == 1:
        w[rhs] = w[rhs] / w[gram]
    elif not _lu_solve(w, gram, w, rhs, k, 1) > INDEPENDENT * diagonal:
        return math.inf
    score = 0.0 if k < m else -math.inf  # the duals off S: −0·‖aⱼ‖/(1 + ‖u_ref‖)
    for a in range(k):
        score = max(score, -w[rhs + a] * w[norms + int(w[index + a])] / (1.0 + ref_norm))
    if score > KKT_TOLERANCE and score >= size_best:
        return score
    for j in range(m):
        w[out + n + j] = 0.0
    for a in range(k):
        w[out + n + int(w[index + a])] = w[rhs + a]
    for q in range(n):
        s = 0.0
        for a in range(k):
            s += w[int(w[index + a]) * n + q] * w[rhs + a]
        w[out + q] = w[ref + q] + s
    u_norm = math.sqrt(_dot(w, out, out, n))
    for j in range(m):
        slack = (w[b + j] - _dot(w, j * n, out, n)) / (1.0 + abs(w[b + j]) + w[norms + j] * u_norm)
        score = max(score, slack)
        if score > KKT_TOLERANCE and score >= size_best:
            return score
    return score


@_jit
def qp_solve(w, m, n):
    """min ‖u − u_ref‖² s.t. aⱼᵀu ≥ bⱼ (j < m), exactly, at one point (gvfield.baselines.solve_qp's method).

    ``w`` is the work array (A, b, u_ref set by the caller); u and λ are written into it. Where u_ref is
    feasible u = u_ref, λ = 0; else the active sets of 1, 2, …, min(n, m) constraints are tried in
    lexicographic order, and the first whose KKT candidate has a residual ≤ 10⁻¹⁰ is the answer; where
    none passes (infeasible constraints), the best candidate of each size in turn replaces the kept one if
    its residual is smaller (second passes: the first gives up on a candidate as soon as it fails).
    Returns the number of active constraints (λⱼ > 0).
    """
    b, ref, u, _, norms, _, _, _, _, _, _ = qp_offsets(m, n)
    feasible = True
    for j in range(m):
        w[norms + j] = math.sqrt(_dot(w, j * n, j * n, n))
        w[norms + m + j] = _dot(w, j * n, ref, n)
        feasible = feasible and w[norms + m + j] >= w[b + j]
    _copy(w, u, ref, n)
    for j in range(m):
        w[u + n + j] = 0.0
    if feasible:
        return 0
    kept, ref_norm = math.inf, math.sqrt(_dot(w, ref, ref, n))
    if _qp_single(w, m, n, ref_norm):
        return 1
    for k in range(2, min(n, m) + 1):
        if _qp_size_pass(w, m, n, k, ref_norm, -math.inf) <= KKT_TOLERANCE:
            return qp_active(w, m, n)
    for k in range(1, min(n, m) + 1):  # infeasible (no KKT point): the candidate of smallest residual
        kept = _qp_size_pass(w, m, n, k, ref_norm, kept)
    return qp_active(w, m, n)


@_jit
def _qp_single(w, m, n, ref_norm):
    """The first pass over the sets S = {j} (as :func:`_qp_size_pass`, with the closed form
    λⱼ = (bⱼ − aⱼᵀu_ref)/‖aⱼ‖², u = u_ref + λⱼaⱼ from the dot products already at hand): whether one
    passes (its u, λ written)."""
    b, ref, u, _, norms, _, _, _, trial, _, _ = qp_offsets(m, n)
    for j in range(m):
        gram = _dot(w, j * n, j * n, n)
        if not gram > 0.0:
            continue
        lam = (w[b + j] - w[norms + m + j]) / gram
        if -lam * w[norms + j] / (1.0 + ref_norm) > KKT_TOLERANCE:
            continue
        for q in range(n):
            w[trial + q] = w[ref + q] + w[j * n + q] * lam
        u_norm = math.sqrt(_dot(w, trial, trial, n))
        passed = True
        for i in range(m):
            slack = (w[b + i] - _dot(w, i * n, trial, n)) / (1.0 + abs(w[b + i]) + w[norms + i] * u_norm)
            if not slack <= KKT_TOLERANCE:
                passed = False
                break
        if passed:
            _copy(w, u, trial, n)
            w[u + n + j] = lam
            return True
    return False


@_jit
def _qp_size_pass(w, m, n, k, ref_norm, kept):
    """One pass over the active sets of size k. ``kept`` = −∞: look for the first passing candidate (into
    u, λ; returns its residual, else ∞); else keep the best candidate of the size in u, λ if its residual
    is below ``kept``, and return the residual kept."""
    _, _, u, _, _, _, _, index, trial, best, _ = qp_offsets(m, n)
    for j in range(k):
        w[index + j] = j
    size_best = math.inf
    while True:
        score = _qp_candidate(w, m, n, k, trial, ref_norm, size_best if kept > -math.inf else -math.inf)
        if score <= KKT_TOLERANCE:
            _copy(w, u, trial, n + m)
            return score
        if kept > -math.inf and score < size_best:
            size_best = score
            _copy(w, best, trial, n + m)
        if not _next_subset(w, index, k, m):
            break
    if kept == -math.inf or not size_best < kept:
        return math.inf if kept == -math.inf else kept
    _copy(w, u, best, n + m)
    return size_best


@_jit
def qp_active(w, m, n):
    """The number of active constraints λⱼ > 0 of a solved work array."""
    lam, count = qp_offsets(m, n)[3], 0
    for j in range(m):
        if w[lam + j] > 0.0:
            count += 1
    return count


@_jit
def qp_jacobian(w, m, n, H, B, alpha, J):
    """∂u*/∂ξ of the CBF filter at one point, in place: J (n × n, holding J_ref = ∂u_ref/∂ξ on entry)
    becomes J_ref + M + A_Sᵀ G_S⁻¹ R for the active set S = {λⱼ > 0} of the solved work array ``w``, with
    M = Σ_S λⱼ∇²φⱼ, R = −αA_S − [∂∇φⱼ/∂t]_S − [∇²φⱼ u*]_S − A_S(J_ref + M), G_S = A_S A_Sᵀ; ``H``
    ``(m, n, n)`` the Hessians ∇²φⱼ, ``B`` ``(m, n)`` the ∂∇φⱼ/∂t (zeros for static obstacles)."""
    _, _, u, lam, _, _, _, _, _, _, _ = qp_offsets(m, n)
    k = qp_active(w, m, n)
    if k == 0:
        return
    S = np.empty(k, dtype=np.int64)
    a = 0
    for j in range(m):
        if w[lam + j] > 0.0:
            S[a] = j
            a += 1
    for j in S:
        for r in range(n):
            for c in range(n):
                J[r, c] += w[lam + j] * H[j, r, c]
    G, R = np.empty(k * k), np.empty(k * n)
    for a in range(k):
        ja = S[a]
        for c in range(k):
            G[a * k + c] = _dot(w, ja * n, S[c] * n, n)
        for c in range(n):
            hu, aj = 0.0, 0.0
            for q in range(n):
                hu += H[ja, c, q] * w[u + q]
                aj += w[ja * n + q] * J[q, c]
            R[a * n + c] = -alpha * w[ja * n + c] - B[ja, c] - hu - aj
    _lu_solve(G, 0, R, 0, k, n)
    for r in range(n):
        for c in range(n):
            s = 0.0
            for a in range(k):
                s += w[S[a] * n + r] * R[a * n + c]
            J[r, c] += s

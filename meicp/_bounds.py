"""Proven upper bounds on every λ of an MEiCP (formulations/largest.md §2–§3).

Every solution has xᵀw = 0 (w_F = 0 and x_Cᵀw_C = 0), so λ·xᵀB_s x = xᵀA_s x with the symmetric
parts A_s, B_s: when B_s is positive definite, every λ is a Rayleigh quotient of (A_s, B_s) at a
point of the cone K = {x : x_C ≥ 0}, symmetric or not. A number U is then an upper bound as soon
as U·B_s − A_s − N is positive semidefinite for some symmetric N ≥ 0 supported on C×C
(xᵀNx ≥ 0 on K): N = 0 gives the top eigenvalue of the pencil, the best N the doubly nonnegative
(DNN) relaxation's value. Whatever proposes U and N (an eigensolver, SCS) is only a candidate:
the bound is accepted when meicp._proofs.prove_psd proves the matrix ⪰ 0 despite rounding, with
the rounding of forming it (symmetric parts, U·B_s − A_s − N) in its margin.

The pencil is held in units of 2^e and congruent by a power-of-two diagonal D (D·B_s·D with unit
diagonal): both exact, the same λ, and x = D·y for its vectors y (:class:`Pencil`).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ._inputs import exponent, max_abs
from ._linalg import dense, largest_eigpair
from ._problem import QuadraticMEiCP
from ._proofs import (
    DENSE_MAX,
    UNDERFLOW,
    UNIT_ROUNDOFF,
    cholesky_rows,
    gamma,
    lower_bound_min_eig,
    prove_psd,
    row_sums,
    two_power_scaling,
)

#: the DNN relaxation (an n×n PSD cone) is formed up to this size; above it, with a solution at
#: hand, the copositivity of the Schur complement on C (a |C|×|C| cone) up to DNN_MAX_C
DNN_MAX_N = 160
DNN_MAX_C = 160
#: the rounding of forming U·B_s − A_s − N: B_s and A_s (one each), the product, two differences
FORMING = gamma(5)


@dataclass
class Pencil:
    """D·(A_s, B_s)·D in units of 2^e (exact), B_s proven positive definite; x = d·y."""
    A: object
    B: object
    comp_idx: np.ndarray
    n: int
    d: np.ndarray
    norm_A: float      # ‖A‖₁, ‖B‖₁ of the scaled pencil
    norm_B: float
    hints: dict = field(default_factory=dict)     # Cholesky error estimates, by matrix kind

    @property
    def sparse(self) -> bool:
        return sp.issparse(self.A)

    def to_pencil(self, x):
        return np.asarray(x, dtype=np.float64) / self.d

    def to_problem(self, y):
        return np.asarray(y, dtype=np.float64) * self.d

    def min_eig_B(self) -> float:
        """A proven lower bound on λ_min(B) (0.0 when none could be proven); computed once."""
        if "beta" not in self.hints:
            self.hints["beta"] = lower_bound_min_eig(self.B)
        return self.hints["beta"]


def symmetric_part(M, e: int):
    """(M + Mᵀ)/2 · 2^−e (the scaling exact), sparse stays sparse."""
    if sp.issparse(M):
        M = sp.csr_matrix(M, copy=True)
        M.data = np.ldexp(M.data, -e)
        return sp.csr_matrix((M + M.T) * 0.5)
    M = np.ldexp(np.asarray(M, dtype=np.float64), -e)
    return (M + M.T) * 0.5


def make_pencil(A, B, comp_idx) -> Pencil | None:
    """The Pencil of symmetric (A, B) already in units of 2^e, or None unless B is proven positive
    definite (then no λ is a Rayleigh quotient, and nothing here is proven)."""
    if sp.issparse(A) != sp.issparse(B):
        A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    diag = B.diagonal()
    if not np.all(diag > 0):
        return None
    d = two_power_scaling(diag)
    if sp.issparse(A):
        Dg = sp.diags_array(d)
        A, B = sp.csr_matrix(Dg @ A @ Dg), sp.csr_matrix(Dg @ B @ Dg)
        norm = lambda M: float(abs(M).sum(axis=0).max())          # noqa: E731
    else:
        A, B = d[:, None] * A * d, d[:, None] * B * d
        norm = lambda M: float(np.abs(M).sum(axis=0).max())       # noqa: E731
    n = B.shape[0]
    P = Pencil(A, B, np.asarray(comp_idx), n, d, norm(A), norm(B))
    if is_diagonal(B):      # positive diagonal (checked above), exact: nothing to factor
        return P
    # B_exact ⪰ n·2^−1000·I > 0: strictly positive definite, the entries' rounding included
    ok, _ = prove_psd(B, UNIT_ROUNDOFF * row_sums(abs(B)), margin=n * UNDERFLOW)
    return P if ok else None


def pencil(problem) -> Pencil | None:
    """The Pencil of an MEiCP's symmetric parts, or None when B_s is not proven positive
    definite."""
    e = problem.scale_exponent
    return make_pencil(symmetric_part(problem.A, e), symmetric_part(problem.B, e), problem.comp_idx)


def is_diagonal(M) -> bool:
    if sp.issparse(M):
        coo = sp.coo_matrix(M)
        return bool(np.all((coo.row == coo.col) | (coo.data == 0)))
    return bool(np.count_nonzero(M - np.diag(np.diagonal(M))) == 0)


def proves_psd(P: Pencil, U: float, N=None, kind: str = "bound", a_priori: bool = False) -> bool:
    """True only if U·B_s − A_s − N is proven positive semidefinite (N ≥ 0 on C×C, dense, or None;
    A_s, B_s the exact symmetric parts). False also when the matrix is too large to factor here."""
    if P.sparse:
        M = sp.csr_matrix(U * P.B - P.A)
        T = abs(U) * abs(P.B) + abs(P.A)
        if N is not None:
            C = P.comp_idx
            rows, cols = np.meshgrid(C, C, indexing="ij")
            Ns = sp.csr_matrix((N.ravel(), (rows.ravel(), cols.ravel())), shape=(P.n, P.n))
            M, T = sp.csr_matrix(M - Ns), T + Ns
    else:
        if P.n > DENSE_MAX:
            return False
        M = U * P.B - P.A
        T = abs(U) * np.abs(P.B) + np.abs(P.A)
        if N is not None:
            C = P.comp_idx
            M[np.ix_(C, C)] -= N
            T[np.ix_(C, C)] += N
    ok, hint = prove_psd(M, FORMING * row_sums(T),
                         hint="a priori" if a_priori else P.hints.get(kind))
    if hint is not None:
        P.hints[kind] = hint
    return ok


def proven_bound(P: Pencil, estimate: float, N=None, attempts: int = 20, kind: str = "bound",
                 vector=None, target: float | None = None) -> float:
    """The smallest U ≥ estimate found (estimate, then estimate plus growing pads) for which
    :func:`proves_psd` succeeds; inf if none does. With the top eigenvector (``vector``, problem
    coordinates) the pad the rounding needs is predicted, vᵀ(forming + Cholesky)v / vᵀB_s v,
    and tried first with the a-priori Cholesky bound (one factorisation, no verification); that
    U is returned at once when it is within ``target``/2 of the estimate (the gap that matters to
    the caller), else it caps the search."""
    if not np.isfinite(estimate):
        return math.inf
    scale = P.norm_A / P.norm_B + abs(estimate)
    found = math.inf
    if vector is not None and N is None:
        U = estimate + predicted_pad(P, estimate, P.to_pencil(vector)) + 8 * UNIT_ROUNDOFF * scale
        if proves_psd(P, U, None, kind, a_priori=True):
            if target is not None and U - estimate <= 0.5 * target:
                return U
            found = U
    # pads from the round-off of λ upwards, ×4 each: the margin a proof needs depends on how
    # the eigenvector meets B's small directions, which no cheap a-priori estimate knows
    pad = 4.0 * UNIT_ROUNDOFF * scale
    U = estimate
    for _ in range(attempts):
        if U >= found:
            break
        if proves_psd(P, U, N, kind):
            return U
        U = estimate + pad
        pad *= 4.0
    return found


def predicted_pad(P: Pencil, U: float, y) -> float:
    """2·yᵀ diag(f + q) y / yᵀB y: what a proof at U needs above λ in the direction y (f the
    forming and q the a-priori Cholesky row bounds, meicp._proofs)."""
    M = sp.csr_matrix(U * P.B - P.A) if P.sparse else U * P.B - P.A
    T = abs(U) * abs(P.B) + abs(P.A)
    rows = FORMING * row_sums(T) + cholesky_rows(M)
    y = np.asarray(y, dtype=np.float64)
    yBy = float(y @ (P.B @ y))
    return 2.0 * float(rows @ (y * y)) / yBy if yBy > 0 else 0.0


# -- the bounds ---------------------------------------------------------------------------
def eigen_bound(P: Pencil, target: float | None = None) -> float:
    """λ_max(A_s, B_s), proven (the unconstrained bound); ``target`` as in :func:`proven_bound`."""
    lam, y, _ = largest_eigpair(P.A, P.B)
    return proven_bound(P, lam, vector=P.to_problem(y), target=target)


def _top(A, B, N=None, C=None):
    if N is not None:
        A = A.copy()
        A[np.ix_(C, C)] += N
    n = A.shape[0]
    return float(sla.eigh(A, B, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0])


def dnn_bound(P: Pencil, lam=None, x=None, multiplier=None, time_limit=None) -> tuple[float, dict]:
    """The DNN relaxation max ⟨A_s, X⟩ s.t. ⟨B_s, X⟩ = 1, X ⪰ 0, X_CC ≥ 0 (SCS through CVXPY), its
    dual multiplier N ≥ 0 of X_CC ≥ 0 turned into a proven bound. With a solution (λ, x) at hand
    (x in the problem's coordinates), N is first made complementary to it (N_SS = 0 and
    N_ZS·x_S = w_Z on the support S and its complement Z in C): then (A_s + N)x = λB_s x exactly
    and, when the relaxation is tight, the proven bound is λ itself to round-off (SCS:
    time_limit)."""
    import cvxpy as cp
    n, C = P.n, P.comp_idx
    if n > DNN_MAX_N or C.size < 2:
        return math.inf, dict(dnn="skipped")
    t = time.perf_counter()
    A, B = dense(P.A), dense(P.B)
    y = None if x is None else P.to_pencil(x)
    if multiplier is not None:      # the relaxation solved before: only a new (λ, x) to fit
        Nc = complementary(P, multiplier, lam, y)
        bound = proven_bound(P, max(_top(A, B, Nc, C), lam), Nc, kind="dnn")
        return bound, dict(dnn="SCS", multiplier=multiplier)
    X = cp.Variable((n, n), PSD=True)
    cone = X[np.ix_(C, C)] >= 0 if C.size < n else X >= 0
    prob = cp.Problem(cp.Maximize(cp.trace(A @ X)), [cp.trace(B @ X) == 1, cone])
    try:
        with warnings.catch_warnings():     # "may be inaccurate": its output is only a candidate
            warnings.simplefilter("ignore")
            limit = {} if time_limit is None else dict(time_limit_secs=max(time_limit, 1e-2))
            prob.solve(solver="SCS", eps_abs=1e-8, eps_rel=1e-8, max_iters=20000, **limit)
    except Exception as exc:  # noqa: BLE001  (a solver failure only means no DNN bound)
        return math.inf, dict(dnn=f"SCS failed: {type(exc).__name__}")
    dual = cone.dual_value
    info = dict(dnn_value=float(prob.value) if prob.value is not None else math.nan,
                dnn_seconds=time.perf_counter() - t)
    if dual is None:
        return math.inf, dict(info, dnn=f"SCS: {prob.status}")
    N = np.maximum((np.asarray(dual) + np.asarray(dual).T) * 0.5, 0.0)
    np.fill_diagonal(N, 0.0)
    info["multiplier"] = N
    if X.value is not None:         # X's top eigenvector: a start near the relaxation's maximiser
        info["start"] = P.to_problem(sla.eigh(X.value, subset_by_index=[n - 1, n - 1])[1][:, 0])
    best = math.inf
    if lam is not None and y is not None:
        Nc = complementary(P, N, lam, y)
        best = proven_bound(P, max(_top(A, B, Nc, C), lam), Nc, kind="dnn")
    if not best <= (info["dnn_value"] if np.isfinite(info["dnn_value"]) else math.inf):
        best = min(best, proven_bound(P, _top(A, B, N, C), N, kind="dnn"))
    return best, dict(info, dnn="SCS")


def schur_dnn_bound(P: Pencil, lam: float, x, target: float, time_limit=None) -> tuple[float, dict]:
    """The DNN bound at a fixed U for many free and few cone dofs (|C| ≤ DNN_MAX_C): with
    H = U·B_s − A_s, H_FF ≻ 0 (U above the face x_C = 0), H − N ⪰ 0 iff its Schur complement
    S = H_CC − H_CF H_FF⁻¹ H_FC satisfies S − N ⪰ 0. The small SDP max t s.t. S − N ⪰ tI, N ≥ 0
    (SCS to 1e-10: Clarabel stopped "inaccurate" at t ≈ −1e-7 on the lattice scene, where SCS
    reached t = +2e-8) is solved at U = λ + target/2 (target: the gap that certifies), where a
    tight relaxation leaves t > 0 for the rounding; the proof is then the usual Cholesky of the
    whole U·B_s − A_s − N, so nothing of the Schur step has to be trusted. Without a margin
    there, N is made complementary to (λ, x) at U = λ instead."""
    n, C = P.n, P.comp_idx
    if C.size > DNN_MAX_C or C.size < 2 or n > DENSE_MAX:
        return math.inf, dict(dnn="skipped")
    t = time.perf_counter()
    A, B = dense(P.A), dense(P.B)
    best = math.inf
    limit = {} if time_limit is None else dict(time_limit_secs=max(time_limit / 2, 1e-2))
    for U in (lam + 0.5 * target, lam):     # two SCS solves at most: half the time limit each
        N = _schur_multiplier(A, B, C, U, limit)
        if N is None:
            continue
        if U > lam:
            best = min(best, proven_bound(P, U, N, kind="dnn"))
        else:
            Nc = complementary(P, N, lam, P.to_pencil(x))
            best = min(best, proven_bound(P, max(_top(A, B, Nc, C), lam), Nc, kind="dnn"))
        if best <= lam + target:
            break
    return best, dict(dnn="Schur, SCS", dnn_seconds=time.perf_counter() - t)


def _schur_multiplier(A, B, C, U, limit=None):
    """N ≥ 0 maximising λ_min(S − N), S the Schur complement of U·B − A on C (None if H_FF is
    not positive definite or SCS fails)."""
    import cvxpy as cp
    n = A.shape[0]
    F = np.setdiff1d(np.arange(n), C)
    H = U * B - A
    S = H[np.ix_(C, C)]
    if F.size:
        try:
            cf = sla.cho_factor(H[np.ix_(F, F)])
        except sla.LinAlgError:
            return None
        S = S - H[np.ix_(C, F)] @ sla.cho_solve(cf, H[np.ix_(F, C)])
    S = (S + S.T) * 0.5
    m = C.size
    N = cp.Variable((m, m), symmetric=True)
    tt = cp.Variable()
    prob = cp.Problem(cp.Maximize(tt), [S - N - tt * np.eye(m) >> 0, N >= 0])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver="SCS", eps_abs=1e-10, eps_rel=1e-10, max_iters=100_000,
                       **(limit or {}))
    except Exception:  # noqa: BLE001  (a solver failure only means no bound)
        return None
    if N.value is None:
        return None
    Nv = np.maximum((N.value + N.value.T) * 0.5, 0.0)
    np.fill_diagonal(Nv, 0.0)
    return Nv


def complementary(P: Pencil, N, lam: float, y) -> np.ndarray:
    """N (on C×C) adjusted to the solution (λ, y) (pencil coordinates): zero on S×S, rows Z×S
    rescaled (kept ≥ 0) so that N_ZS·y_S = w_Z = (λB_s y − A_s y)_Z ≥ 0, Z×Z kept;
    S = {i ∈ C : y_i > 0}. Only a candidate: the bound it gives is proven afterwards."""
    C = P.comp_idx
    y = np.asarray(y, dtype=np.float64)
    w = lam * (P.B @ y) - P.A @ y
    yc, wc = y[C], np.maximum(w[C], 0.0)
    S = yc > 1e-12 * np.abs(y).max()
    Z = ~S
    N = N.copy()
    N[np.ix_(S, S)] = 0.0
    R = N[np.ix_(Z, S)]
    rows = R @ yc[S]
    ok = rows > 0
    R[ok] *= (wc[Z][ok] / rows[ok])[:, None]
    R[~ok] = np.outer(wc[Z][~ok], yc[S]) / max(float(yc[S] @ yc[S]), 1e-300)
    N[np.ix_(Z, S)] = R
    N[np.ix_(S, Z)] = R.T
    return N


def face_pencil(P: Pencil, zero) -> Pencil:
    """The principal subpencil with y_i = 0 for i in ``zero`` (a subset of C); its B is a principal
    submatrix of a proven positive definite one, so it is positive definite too."""
    keep = np.setdiff1d(np.arange(P.n), zero)
    A = P.A[keep][:, keep] if P.sparse else P.A[np.ix_(keep, keep)]
    B = P.B[keep][:, keep] if P.sparse else P.B[np.ix_(keep, keep)]
    comp = np.searchsorted(keep, np.setdiff1d(P.comp_idx, zero))
    return Pencil(A, B, comp, keep.size, P.d[keep], P.norm_A, P.norm_B,
                  hints={"beta": P.min_eig_B()} if "beta" in P.hints else {})


# -- quadratic problems -----------------------------------------------------------------------
def quadratic_bound(quadratic, iterations: int = 60) -> float:
    """A proven U with no λ > U for (λ²M + λC + K)v = w, 0 ≤ v_C ⟂ w_C ≥ 0 (inf when none is
    found). Every solution has vᵀw = 0: λ²vᵀM_s v + λvᵀC_s v + vᵀK_s v = 0 with v ≠ 0. For
    λ > U ≥ U₁, Q(λ) − Q(U) = (λ − U)((λ + U)M_s + C_s) ≻ 0 once 2U₁M_s + C_s ⪰ 0 (M_s ≻ 0), so
    Q(U) = U²M_s + UC_s + K_s ⪰ 0 leaves no root above U; U is bisected down to where the
    Cholesky proof still holds."""
    e = max(exponent(max_abs(X)) for X in (quadratic.M, quadratic.C, quadratic.K))
    M, C, K = (symmetric_part(X, e) for X in (quadratic.M, quadratic.C, quadratic.K))
    # λ in the scaled units: Q(λ) scales as 2^−e throughout, so λ itself is unchanged
    mono = make_pencil(-C, M, np.arange(0))         # M_s ≻ 0 proven, and D applied to −C, M
    if mono is None or (not mono.sparse and mono.n > DENSE_MAX):
        return math.inf
    d = mono.d
    if sp.issparse(K):
        Dg = sp.diags_array(d)
        K = sp.csr_matrix(Dg @ sp.csr_matrix(K) @ Dg)
    else:
        K = d[:, None] * dense(K) * d
    Md, Cd = mono.B, -mono.A
    lo = proven_bound(mono, largest_eigpair(mono.A, mono.B)[0]) / 2.0   # 2·lo·M_s + C_s ⪰ 0
    if not np.isfinite(lo):
        return math.inf
    absM, absC, absK = abs(Md), abs(Cd), abs(K)
    hint = [None]

    def proven(U):
        Q = U * U * Md + U * Cd + K
        forming = gamma(6) * row_sums(U * U * absM + abs(U) * absC + absK)
        ok, h = prove_psd(Q, forming, hint=hint[0])
        hint[0] = h if h is not None else hint[0]
        return ok
    if proven(lo):
        return lo
    nM, nC, nK = mono.norm_B, mono.norm_A, float(absK.sum(axis=0).max())
    step = max(math.sqrt(nK / max(nM, 1e-300)), nC / max(nM, 1e-300), abs(lo), 1.0)
    hi = lo + step
    for _ in range(60):
        if proven(hi):
            break
        lo, hi, step = hi, hi + 2 * step, 2 * step
    else:
        return math.inf
    for _ in range(iterations):        # invariant: Q(hi) proven ⪰ 0, hi ≥ the monotone start
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if proven(mid):
            hi = mid
        else:
            lo = mid
    return hi


def certify_gap(problem, lam: float, tol: float) -> float:
    """δ = tol·(‖A‖₁/‖B‖₁ + |λ|): the residual's tol in units of λ (scale-free)."""
    if isinstance(problem, QuadraticMEiCP):
        problem = problem.linearized()
    norm_a, norm_b = problem.scaled_norms
    return tol * (norm_a / norm_b + abs(lam)) if norm_b > 0 else math.inf

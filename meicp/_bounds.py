"""Proven upper bounds on every λ of an MEiCP (formulations/largest.md §2–§3).

Every solution has xᵀw = 0 (w_F = 0 and x_Cᵀw_C = 0), so λ·xᵀB_s x = xᵀA_s x with the symmetric
parts A_s, B_s: when B_s is positive definite, every λ is a Rayleigh quotient of (A_s, B_s) at a
point of the cone K = {x : x_C ≥ 0}, symmetric or not. A number U is then an upper bound as soon
as U·B_s − A_s − N is positive semidefinite for some symmetric N ≥ 0 supported on C×C
(xᵀNx ≥ 0 on K): N = 0 gives the top eigenvalue of the pencil, the best N the doubly nonnegative
(DNN) relaxation's value (meicp._dnn). Whatever proposes U and N (an eigensolver, SCS) is only a
candidate:
the bound is accepted when meicp._proofs.prove_psd proves the matrix ⪰ 0 despite rounding, with
the rounding of forming it (symmetric parts, U·B_s − A_s − N) in its margin.

The pencil is held in units of 2^e and congruent by a power-of-two diagonal D (D·B_s·D with unit
diagonal): both exact, the same λ, and x = D·y for its vectors y (:class:`Pencil`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._deadline import Deadline, OutOfTime
from ._inputs import exponent, max_abs
from ._linalg import dense, largest_eigpair
from ._problem import MEiCP, QuadraticMEiCP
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

#: the rounding of forming U·B_s − A_s − N: B_s and A_s (one each), the product, two differences
FORMING = gamma(5)


@dataclass
class Pencil:
    """D·(A_s, B_s)·D in units of 2^e (exact), B_s proven positive definite; x = d·y."""
    A: Any             # ndarray, or a scipy.sparse matrix when the problem is sparse
    B: Any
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


def make_pencil(A, B, comp_idx, deadline: Deadline | None = None) -> Pencil | None:
    """The Pencil of symmetric (A, B) already in units of 2^e, or None unless B is proven positive
    definite (then no λ is a Rayleigh quotient, and nothing here is proven). With ``deadline``,
    the proof's factorisation starts only when it fits (else OutOfTime)."""
    if sp.issparse(A) != sp.issparse(B):
        A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    diag = B.diagonal()
    if not np.all(diag > 0):
        return None
    d = two_power_scaling(diag)
    if sp.issparse(A):
        A, B = scaled_both_sides(A, d), scaled_both_sides(B, d)
        norm = lambda M: float(abs(M).sum(axis=0).max())          # noqa: E731
    else:
        A, B = d[:, None] * A * d, d[:, None] * B * d
        norm = lambda M: float(np.abs(M).sum(axis=0).max())       # noqa: E731
    n = B.shape[0]
    P = Pencil(A, B, np.asarray(comp_idx), n, d, norm(A), norm(B))
    if is_diagonal(B):      # positive diagonal (checked above), exact: nothing to factor
        return P
    # B_exact ⪰ n·2^−1000·I > 0: strictly positive definite, the entries' rounding included
    ok, _ = prove_psd(B, UNIT_ROUNDOFF * row_sums(abs(B)), margin=n * UNDERFLOW,
                      deadline=deadline)
    return P if ok else None


def scaled_both_sides(M, d: np.ndarray):
    """D·M·D for a sparse M and D = diag(d) of powers of two (exact): each stored entry times
    d_i·d_j, without the two sparse products (1.3 s of a 1 s time limit at n = 10⁵ here)."""
    M = sp.csr_matrix(M, copy=True)
    rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
    M.data *= d[rows] * d[M.indices]
    return M


def pencil(problem, deadline: Deadline | None = None) -> Pencil | None:
    """The Pencil of an MEiCP's symmetric parts, or None when B_s is not proven positive
    definite (``deadline`` as in :func:`make_pencil`)."""
    e = problem.scale_exponent
    return make_pencil(symmetric_part(problem.A, e), symmetric_part(problem.B, e), problem.comp_idx,
                       deadline)


def is_diagonal(M) -> bool:
    if sp.issparse(M):
        coo = sp.coo_matrix(M)
        return bool(np.all((coo.row == coo.col) | (coo.data == 0)))
    return bool(np.count_nonzero(M - np.diag(np.diagonal(M))) == 0)


def proves_psd(P: Pencil, U: float, N=None, kind: str = "bound", a_priori: bool = False,
               N_error=None, deadline: Deadline | None = None) -> bool:
    """True only if U·B_s − A_s − N is proven positive semidefinite (N on C×C, dense, or None;
    A_s, B_s the exact symmetric parts). ``N_error``: row sums (on C) of a bound on how far the
    given N is from the exact one it stands for (a certificate formed in floating point, as in
    meicp._copositive), added to the shift. False also when the matrix is too large to factor
    here; OutOfTime when its factorisation does not fit ``deadline``."""
    if not np.isfinite(U) or (N is not None and not np.all(np.isfinite(N))):
        return False
    if P.sparse:
        M = sp.csr_matrix(U * P.B - P.A)
        T = abs(U) * abs(P.B) + abs(P.A)
        if N is not None:
            C = P.comp_idx
            rows, cols = np.meshgrid(C, C, indexing="ij")
            Ns = sp.csr_matrix((N.ravel(), (rows.ravel(), cols.ravel())), shape=(P.n, P.n))
            M, T = sp.csr_matrix(M - Ns), T + abs(Ns)
    else:
        if P.n > DENSE_MAX:
            return False
        M = U * P.B - P.A
        T = abs(U) * np.abs(P.B) + np.abs(P.A)
        if N is not None:
            C = P.comp_idx
            M[np.ix_(C, C)] -= N
            T[np.ix_(C, C)] += np.abs(N)
    forming = FORMING * row_sums(T)
    if N_error is not None:
        forming[P.comp_idx] += np.asarray(N_error, dtype=np.float64)
    ok, hint = prove_psd(M, forming, hint="a priori" if a_priori else P.hints.get(kind),
                         deadline=deadline)
    if hint is not None:
        P.hints[kind] = hint
    return ok


def proven_bound(P: Pencil, estimate: float, N=None, attempts: int = 20, kind: str = "bound",
                 vector=None, target: float | None = None,
                 deadline: Deadline | None = None) -> float:
    """The smallest U ≥ estimate found (estimate, then estimate plus growing pads) for which
    :func:`proves_psd` succeeds; inf if none does. With the top eigenvector (``vector``, problem
    coordinates) the pad the rounding needs is predicted, vᵀ(forming + Cholesky)v / vᵀB_s v,
    and tried first with the a-priori Cholesky bound (one factorisation, no verification); that
    U is returned at once when it is within ``target``/2 of the estimate (the gap that matters to
    the caller), else it caps the search. With ``deadline`` every factorisation is predicted
    first: one that does not fit ends the search with the bound proven so far, or raises
    OutOfTime when there is none (a bound is skipped, never weakened)."""
    if not np.isfinite(estimate):
        return math.inf
    scale = P.norm_A / P.norm_B + abs(estimate)
    found = math.inf
    if vector is not None and N is None:
        U = estimate + predicted_pad(P, estimate, P.to_pencil(vector)) + 8 * UNIT_ROUNDOFF * scale
        if proves_psd(P, U, None, kind, a_priori=True, deadline=deadline):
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
        try:
            if proves_psd(P, U, N, kind, deadline=deadline):
                return U
        except OutOfTime:
            if np.isfinite(found):
                return found        # proven already: the search stops with it
            raise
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
def eigen_bound(P: Pencil, target: float | None = None, deadline: Deadline | None = None) -> float:
    """λ_max(A_s, B_s), proven (the unconstrained bound); ``target`` as in :func:`proven_bound`.
    With ``deadline`` the eigensolve and every factorisation of the proof start only when they
    fit (else OutOfTime: the bound is skipped)."""
    lam, y, _ = largest_eigpair(P.A, P.B, deadline=deadline, label="eigen bound's eigensolve")
    return proven_bound(P, lam, vector=P.to_problem(y), target=target, deadline=deadline)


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
def quadratic_bound(quadratic, iterations: int = 60, deadline: Deadline | None = None) -> float:
    """A proven U with no λ > U for (λ²M + λC + K)v = w, 0 ≤ v_C ⟂ w_C ≥ 0 (inf when none is
    found). Every solution has vᵀw = 0: λ²vᵀM_s v + λvᵀC_s v + vᵀK_s v = 0 with v ≠ 0. For
    λ > U ≥ U₁, Q(λ) − Q(U) = (λ − U)((λ + U)M_s + C_s) ≻ 0 once 2U₁M_s + C_s ⪰ 0 (M_s ≻ 0), so
    Q(U) = U²M_s + UC_s + K_s ⪰ 0 leaves no root above U; U is bisected down to where the
    Cholesky proof still holds. With ``deadline`` its eigensolve and factorisations start only
    when they fit: OutOfTime before a first bound is proven, else the bisection stops at the
    proven one."""
    e = max(exponent(max_abs(X)) for X in (quadratic.M, quadratic.C, quadratic.K))
    M, C, K = (symmetric_part(X, e) for X in (quadratic.M, quadratic.C, quadratic.K))
    # λ in the scaled units: Q(λ) scales as 2^−e throughout, so λ itself is unchanged
    mono = make_pencil(-C, M, np.arange(0), deadline)   # M_s ≻ 0 proven, D applied to −C, M
    if mono is None or (not mono.sparse and mono.n > DENSE_MAX):
        return math.inf
    d = mono.d
    if sp.issparse(K):
        Dg = sp.diags_array(d)
        K = sp.csr_matrix(Dg @ sp.csr_matrix(K) @ Dg)
    else:
        K = d[:, None] * dense(K) * d
    Md, Cd = mono.B, -mono.A
    top = largest_eigpair(mono.A, mono.B, deadline=deadline, label="quadratic bound's eigensolve")
    lo = proven_bound(mono, top[0], deadline=deadline) / 2.0      # 2·lo·M_s + C_s ⪰ 0
    if not np.isfinite(lo):
        return math.inf
    absM, absC, absK = abs(Md), abs(Cd), abs(K)
    hint = [None]

    def proven(U):
        Q = U * U * Md + U * Cd + K
        forming = gamma(6) * row_sums(U * U * absM + abs(U) * absC + absK)
        ok, h = prove_psd(Q, forming, hint=hint[0], deadline=deadline)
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
        try:
            if proven(mid):
                hi = mid
            else:
                lo = mid
        except OutOfTime:
            break                      # hi is proven: the bisection stops there
    return hi


def certify_gap(problem: MEiCP | QuadraticMEiCP, lam: float, tol: float) -> float:
    """δ = tol·(‖A‖₁/‖B‖₁ + |λ|): the residual's tol in units of λ (scale-free).

    A λ found within δ of a proven upper bound is certified the largest.

    Parameters
    ----------
    problem : MEiCP or QuadraticMEiCP
        A QuadraticMEiCP is measured on its linearization.
    lam : float
        The λ found.
    tol : float
        The residual's tolerance.

    Returns
    -------
    float
        δ >= 0; inf when B = 0.
    """
    if isinstance(problem, QuadraticMEiCP):
        problem = problem.linearized()
    norm_a, norm_b = problem.scaled_norms
    return tol * (norm_a / norm_b + abs(lam)) if norm_b > 0 else math.inf


def reaches(problem: MEiCP | QuadraticMEiCP, lam: float, bound: float, tol: float) -> bool:
    """λ reaches the proven ``bound`` to within certify_gap: certified the largest (with a
    solution at λ)."""
    return bool(lam >= bound - certify_gap(problem, lam, tol))


#: solve() tries its cheap certificate (one Cholesky of λB − A) up to this many unknowns
CERTIFY_MAX_N = 4000


def cheap_certificate(problem: MEiCP | QuadraticMEiCP, lam: float, top: float,
                      vector: np.ndarray | None, tol: float,
                      work: MEiCP | None = None) -> float | None:
    """solve()'s cheap certificate: the proven bound when λ is the top eigenvalue of (A, B) to
    within tol (then one Cholesky proves it), else None; anything more costs more (largest).

    ``work``: the problem solve() worked on when it is an equivalent one (rescaled or
    equilibrated: the same eigenvalues), whose pencil the proof is made on; default
    ``problem``. The gap is the user's problem's."""
    gap = certify_gap(problem, lam, tol)
    if problem.n > CERTIFY_MAX_N or lam < top - gap:
        return None
    P = pencil(problem if work is None else work)
    if P is None:
        return None
    return proven_bound(P, max(top, lam), vector=vector, target=gap)


def top_certificate(problem: MEiCP | QuadraticMEiCP, lam: float, top: float,
                    vector: np.ndarray | None, tol: float,
                    work: MEiCP | None = None) -> tuple[float, bool, str]:
    """The cheap certificate as solve()'s answer takes it: (upper_bound, certified, the note for
    its message); (inf, False, "") when λ is not the top eigenvalue or the proof fails."""
    bound = cheap_certificate(problem, lam, top, vector, tol, work=work)
    if bound is None:
        return math.inf, False, ""
    certified = reaches(problem, lam, bound, tol)
    return bound, certified, "; certified: λ is the proven top eigenvalue of (A, B)" * certified

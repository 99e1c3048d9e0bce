"""Rounding-safe proofs in floating point (formulations/largest.md §3).

:func:`prove_psd` proves that the exact symmetric matrix a computed M stands for is positive
semidefinite (plus a margin), by one or two floating-point Cholesky factorisations;
:func:`top_eigenvector_has_both_signs` proves that the top eigenvector of a symmetric pencil is
simple and has a strictly negative and a strictly positive component on given indices
(Davis–Kahan). Nothing computed here is trusted without its error bound; the only assumption is
IEEE double arithmetic with round-to-nearest and a conventional (non-Strassen) BLAS.

The Cholesky argument (Higham, *Accuracy and Stability*, Thm 10.3; Rump, BIT 46, 2006): when a
floating-point Cholesky of H completes, H + ΔH = R̂ᵀR̂ with |ΔH_ij| ≤ γ_{t+1}(|R̂ᵀ||R̂|)_ij, t the
number of nonzero terms in that entry's inner product (zero terms are exact). Any symmetric E
with |E|·1 ≤ q is ⪰ −diag(q) (diagonal dominance), so H ⪰ −diag(γ·|R̂ᵀ||R̂|·1): a shift by
those row sums — not by ‖R̂‖_F², which grows with n — is what a proof needs. The row sums are
bounded a priori (Cauchy–Schwarz over the columns whose envelopes overlap, ‖r̂_j‖² ≤ H_jj/(1−γ))
or measured on the completed factor (a posteriori, then verified); t comes from the envelope of
the ordering (reverse Cuthill–McKee for sparse matrices), so a banded matrix pays γ of its band,
not of n. γ_{t+3} is used, one rounding more than Higham's count, for BLAS kernels that divide
by multiplying with a computed reciprocal.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ._deadline import Deadline, cholesky_seconds

UNIT_ROUNDOFF = 2.0 ** -53
#: dense Cholesky proofs up to this size; banded (after reverse Cuthill–McKee) while the band
#: holds at most BANDED_MAX_ENTRIES numbers (~400 MB)
DENSE_MAX = 4000
BANDED_MAX_ENTRIES = 5e7
#: absolute allowance per row for gradual underflow (Rump's 6n(n + max a_ii)·2^−1074 and more,
#: for matrices scaled to entries of order one)
UNDERFLOW = 2.0 ** -1000
#: the sums of nonnegative terms below (row sums, norms) are computed in floating point; with
#: n·u ≤ 1e-3 their relative error is far below this factor
SUM_SLACK = 1.01


def gamma(k) -> np.ndarray | float:
    """γ_k = k·u/(1 − k·u) (Higham §3.1), elementwise for arrays."""
    k = np.asarray(k, dtype=np.float64)
    out = k * UNIT_ROUNDOFF / (1.0 - k * UNIT_ROUNDOFF)
    return float(out) if out.ndim == 0 else out


def two_power_scaling(diag) -> np.ndarray:
    """d_i = 2^−round(log₂(diag_i)/2): D·M·D has diagonal in [1/2, 2], and scaling by d is exact."""
    diag = np.asarray(diag, dtype=np.float64)
    return np.ldexp(1.0, -np.round(np.log2(np.where(diag > 0, diag, 1.0)) / 2).astype(int))


def row_sums(T) -> np.ndarray:
    """Upper bounds on the row sums of a nonnegative matrix (dense or sparse)."""
    s = np.asarray(T.sum(axis=1)).ravel()
    return s * SUM_SLACK


# -- the structure a factorisation works on -------------------------------------------------------
class _Layout:
    """M permuted for a small envelope, how it will be factored, and each row's term count t_i."""

    def __init__(self, M):
        n = M.shape[0]
        self.n = n
        if sp.issparse(M):
            M = sp.csr_matrix(M)
            perm = reverse_cuthill_mckee(M, symmetric_mode=True)
            Mp = M[perm][:, perm].tocoo()
            low = Mp.col <= Mp.row
            first = np.arange(n)
            np.minimum.at(first, Mp.row[low], Mp.col[low])
            band = int(np.max(np.arange(n) - first, initial=0))
            self.banded = ((band + 1) * n <= BANDED_MAX_ENTRIES
                           and (n > DENSE_MAX or 3 * band * band < n * n))
            self.feasible = self.banded or n <= DENSE_MAX
            self.perm, self.first, self.band = perm, first, band
            self.matrix = Mp
        else:
            self.banded, self.feasible = False, n <= DENSE_MAX
            self.perm, self.first, self.band = None, np.zeros(n, dtype=np.int64), n - 1
            self.matrix = np.asarray(M, dtype=np.float64)
        self.terms = np.arange(n) - self.first            # t_i: nonzero terms in row i's products
        self.g = gamma(self.terms + 3)

    def diagonal(self) -> np.ndarray:
        return self.matrix.diagonal() if not sp.issparse(self.matrix) else \
            np.asarray(sp.csr_matrix(self.matrix).diagonal())

    def shifted(self, s: np.ndarray):
        """The permuted M − diag(s), each diagonal entry rounded down, in the factor's storage."""
        M = self.matrix
        n = self.n
        diag = np.nextafter(self.diagonal() - s, -np.inf)
        if self.banded:
            b = self.band
            ab = np.zeros((b + 1, n))
            up = M.col > M.row
            ab[b + M.row[up] - M.col[up], M.col[up]] = M.data[up]
            ab[b] = diag
            return ab
        H = M.toarray() if sp.issparse(M) else M.copy()
        H[np.arange(n), np.arange(n)] = diag
        return H

    def check(self, deadline: Deadline | None) -> None:
        """Raise OutOfTime unless one factorisation of this layout fits ``deadline``."""
        if deadline is not None and deadline.limited:
            seconds, what = cholesky_seconds(self.n, self.band, self.banded)
            deadline.require_seconds(seconds * deadline.speed, "Cholesky proof", self.n, what)

    def factor(self, H):
        try:
            if self.banded:
                R = sla.cholesky_banded(H, lower=False, check_finite=False)
            else:
                R = sla.cholesky(H, lower=False, check_finite=False)
        except (sla.LinAlgError, ValueError):
            return None
        return R if np.all(np.isfinite(R)) else None

    def measured(self, R) -> np.ndarray:
        """γ_{t_i+3}·(|R̂ᵀ||R̂|·1)_i, rounded up: the backward error's row sums, a posteriori."""
        if self.banded:
            b = self.band
            Rabs = sp.dia_matrix((np.abs(R[::-1]), np.arange(b + 1)),
                                 shape=(self.n, self.n)).tocsr()
        else:
            Rabs = np.abs(R)
        rows = np.asarray(Rabs @ np.ones(self.n)).ravel()
        return self.g * np.asarray(Rabs.T @ rows).ravel() * SUM_SLACK ** 2

    def a_priori(self) -> np.ndarray:
        """Σ_j γ(|R̂ᵀ||R̂|)_ij ≤ γ_i/(1−γ)·√H_ii·Σ_{j overlapping i} √H_jj for any completed factor:
        column j of R̂ lives on rows first_j…j, so columns i and j meet iff their ranges do."""
        d = np.sqrt(np.maximum(self.diagonal(), 0.0))
        n = self.n
        cs = np.concatenate([[0.0], np.cumsum(d)])
        below = cs[np.arange(n) + 1] - cs[self.first]             # j in first_i…i
        above = np.zeros(n + 1)                                     # j > i with first_j <= i
        np.add.at(above, self.first, d)
        np.add.at(above, np.arange(n), -d)
        above = np.maximum(np.cumsum(above)[:n], 0.0)
        gmax = float(self.g.max(initial=0.0))
        return self.g / (1.0 - gmax) * d * (below + above) * SUM_SLACK


def prove_psd(M, forming, *, margin: float = 0.0, hint=None,
              deadline: Deadline | None = None) -> tuple[bool, np.ndarray | None]:
    """Prove M_exact ⪰ margin·I, where M_exact is any symmetric matrix whose difference from the
    computed symmetric M has row sums of |·| at most ``forming`` (a vector, the rounding of
    forming M). Returns (proved, hint): ``hint`` is the measured Cholesky error of this matrix,
    a good shift for the next proof of a nearby matrix (pass it back as ``hint``).

    M − diag(forming + q + margin) is factored (diagonal rounded down), with q the Cholesky error
    bound: the hint or one measured on a first factorisation (then verified on the factor that
    proves), else the a-priori bound (which needs no verification); ``hint="a priori"`` goes to
    the a-priori bound at once (one factorisation). With ``deadline``, each factorisation starts
    only when its predicted cost (meicp._deadline.cholesky_seconds) fits: else OutOfTime, and
    nothing is proven."""
    L = _Layout(M)
    if not L.feasible:
        return False, None
    L.check(deadline)
    n = L.n
    f = np.asarray(forming, dtype=np.float64)
    if L.perm is not None:
        f = f[L.perm]
    base = f + margin + n * UNDERFLOW
    if isinstance(hint, str):                 # "a priori": one factorisation, nothing to verify
        R = L.factor(L.shifted(base + L.a_priori()))
        return (True, _unpermute(L, 1.25 * L.measured(R))) if R is not None else (False, None)
    if hint is None:
        R0 = L.factor(L.shifted(base))           # the error a factor of this matrix has
        if R0 is None:
            return False, None
        hint = 1.25 * L.measured(R0)
    elif L.perm is not None:
        hint = np.asarray(hint)[L.perm]
    # the hint (verified), once more with what that factor measured, then the a-priori bound
    candidates = [hint, "retry", None]
    measured = None
    for q in candidates:
        if isinstance(q, str):
            if measured is None:
                continue
            q = 1.25 * measured
        verify = q is not None
        if q is None:
            q = L.a_priori()
        L.check(deadline)
        R = L.factor(L.shifted(base + q))
        if R is None:
            measured = None
            continue
        measured = L.measured(R)
        if not verify or np.all(q >= measured):
            return True, _unpermute(L, 1.25 * measured)
    return False, None


def cholesky_rows(M) -> np.ndarray:
    """The a-priori bound on the row sums of a Cholesky factorisation's backward error of M
    (in M's own order), without factoring: what :func:`prove_psd` subtracts at most."""
    L = _Layout(M)
    return _unpermute(L, L.a_priori())


def _unpermute(L: _Layout, v):
    if L.perm is None:
        return v
    out = np.empty_like(v)
    out[L.perm] = v
    return out


# -- the top eigenvector of a pencil ---------------------------------------------------------------
def lower_bound_min_eig(B, estimate: float | None = None) -> float:
    """β > 0 with B_exact ⪰ β·I proven, or 0.0; B_exact any symmetric matrix within one rounding
    of B off its diagonal (a symmetric part (B + Bᵀ)/2 computed in floating point)."""
    if sp.issparse(B):
        coo = sp.coo_matrix(B)
        if np.all((coo.row == coo.col) | (coo.data == 0)):
            return float(max(B.diagonal().min(), 0.0))
    elif np.count_nonzero(B - np.diag(np.diagonal(B))) == 0:
        return float(max(np.diagonal(B).min(), 0.0))
    if estimate is None:
        Bd = B.toarray() if sp.issparse(B) else B
        if Bd.shape[0] > DENSE_MAX:
            return 0.0
        estimate = float(sla.eigvalsh(Bd, subset_by_index=[0, 0])[0])
    beta = 0.5 * estimate
    # the pencil's off-diagonal entries of B_s carry the rounding of (B + Bᵀ)/2
    forming = UNIT_ROUNDOFF * row_sums(abs(B))
    hint = None
    for _ in range(8):
        if not beta > 0:
            return 0.0
        ok, hint = prove_psd(B, forming, margin=beta, hint=hint)
        if ok:
            return beta
        beta *= 0.25
    return 0.0


def top_eigenvector_has_both_signs(A, B, theta: float, v, second: float, rest, beta: float,
                                   scale: float) -> bool:
    """True only if the pencil (A, B) (symmetric, dense, exact as given, B ⪰ β·I) has a simple top
    eigenvalue whose eigenvector x₁ has x₁_i < 0 < x₁_j for some i, j in ``rest``: then no top
    eigenvector lies in the cone {x_rest ≥ 0} or its negative.

    From the computed pair (θ, v) and second eigenvalue estimate: (1) λ₂ ≤ μ proven by
    Courant–Fischer, μB − A + ρ(Bv)(Bv)ᵀ ⪰ 0 (any vector Bv, any ρ ≥ 0); (2) with r = Av − θBv
    and θ > μ, the angle φ between v and x₁ in the B-inner product has
    sin φ ≤ ‖r‖_{B⁻¹}/((θ − μ)‖v‖_B) (Davis–Kahan), ‖r‖_{B⁻¹} ≤ ‖r‖₂/√β; (3) then
    ‖v/‖v‖_B − ±x₁‖₂ ≤ √2·sin φ/√β, and components of v larger than that keep their sign."""
    if not beta > 0 or rest.size < 2:
        return False
    n = A.shape[0]
    v = np.asarray(v, dtype=np.float64)
    absA, absB, absv = np.abs(A), np.abs(B), np.abs(v)
    Bv = B @ v
    # ‖v‖_B² of the exact B from below (the pencil's entries carry one rounding each: γ_{n+2})
    nu_err = gamma(n + 2) * float(absv @ (absB @ absv)) * SUM_SLACK
    nu, nu_hi = float(v @ Bv) - nu_err, float(v @ Bv) + nu_err
    if not nu > 0:
        return False
    # μ: the second eigenvalue, padded a little at a time from round-off upwards
    pad = 8 * n * UNIT_ROUNDOFF * (scale + abs(second))
    absBv = np.abs(Bv)
    hint = None
    mu = None
    while pad < 0.5 * (theta - second):
        m = second + pad
        rho = 2.0 * (theta - m) / nu
        H = m * B - A + rho * np.outer(Bv, Bv)
        forming = gamma(6) * row_sums(abs(m) * absB + absA + rho * np.outer(absBv, absBv))
        ok, hint = prove_psd(H, forming, hint=hint)
        if ok:
            mu = m
            break
        pad *= 16.0
    if mu is None or not theta > mu:
        return False
    r = A @ v - theta * Bv
    # r of the exact pencil: the products' rounding and the entries' own (γ_{n+4})
    r_err = gamma(n + 4) * (absA @ absv + abs(theta) * (absB @ absv)) + n * UNDERFLOW
    r_norm = (float(np.linalg.norm(r)) + float(np.linalg.norm(r_err))) * SUM_SLACK
    sin_phi = r_norm / math.sqrt(beta) / ((theta - mu) * math.sqrt(nu))
    if not sin_phi < 0.5:
        return False
    err = math.sqrt(2.0) * sin_phi / math.sqrt(beta) * SUM_SLACK
    vr = v[rest] / math.sqrt(nu_hi)          # |v_i|/‖v‖_B from below
    return bool(vr.min() < -err and vr.max() > err)

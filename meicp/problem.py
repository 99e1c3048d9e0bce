"""The canonical problem MEiCP(A, B, free), its Solution and the one residual (DESIGN.md §1).

    w = λ·B·x − A·x,   w_F = 0,   x_C ≥ 0,   w_C ≥ 0,   x_Cᵀ w_C = 0,   x ≠ 0.

Every method returns a :class:`Solution` made by :func:`judge`, which recomputes the residual
from (λ, x) alone: a back-end's own report never decides ``success``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp


class MEiCPError(ValueError):
    """Bad input. The message names what is wrong and how to fix it."""


def _as_matrix(M, name: str):
    """Float64 CSR for sparse input, C-contiguous float64 ndarray for dense input."""
    if sp.issparse(M):
        if M.ndim != 2:
            raise MEiCPError(f"{name} must be 2-D, got {M.ndim}-D.")
        M = sp.csr_matrix(M, dtype=np.float64)
        M.sum_duplicates()
        M.sort_indices()
        values = M.data
    else:
        try:
            M = np.array(M, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise MEiCPError(f"{name} must be a real matrix (numpy array or scipy.sparse): {exc}") from None
        if M.ndim != 2:
            raise MEiCPError(f"{name} must be a 2-D matrix, got shape {M.shape}.")
        values = M
    if M.shape[0] != M.shape[1]:
        raise MEiCPError(f"{name} must be square, got shape {M.shape}.")
    if M.shape[0] == 0:
        raise MEiCPError(f"{name} is empty (0×0): a problem needs at least one unknown.")
    bad = ~np.isfinite(values)
    if bad.any():
        raise MEiCPError(f"{name} has {int(bad.sum())} NaN or Inf entries: every entry must be finite.")
    return M


def _free_mask(free, n: int) -> np.ndarray:
    """Boolean mask of length n from None, a boolean mask or an index array."""
    if free is None:
        return np.zeros(n, dtype=bool)
    arr = np.asarray(free)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise MEiCPError(f"free as a boolean mask must have length n = {n}, got shape {arr.shape}.")
        return arr.copy()
    arr = arr.ravel()
    if arr.size == 0:
        return np.zeros(n, dtype=bool)
    if not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise MEiCPError(f"free must be a boolean mask or integer indices, got dtype {arr.dtype}.")
    if arr.min() < 0 or arr.max() >= n:
        raise MEiCPError(
            f"free indices must lie in [0, {n - 1}], got range [{arr.min()}, {arr.max()}]: "
            "indices are 0-based positions in x.")
    mask = np.zeros(n, dtype=bool)
    mask[arr] = True
    return mask


def matrix_norm1(M) -> float:
    """‖M‖₁, the largest column sum of |M|."""
    if sp.issparse(M):
        return float(abs(M).sum(axis=0).max())
    return float(np.abs(M).sum(axis=0).max())


def _is_symmetric(M, norm1: float) -> bool:
    if sp.issparse(M):
        D = M - M.T
        asym = float(abs(D).max()) if D.nnz else 0.0
    else:
        asym = float(np.abs(M - M.T).max())
    return asym <= 1e-12 * max(norm1, np.finfo(float).tiny)


def is_symmetric(M) -> bool:
    """M symmetric to 1e-12 relative to ‖M‖₁ (the test MEiCP.is_symmetric applies to A and B)."""
    return _is_symmetric(M, matrix_norm1(M))


class MEiCP:
    """MEiCP(A, B, free): find λ and x ≠ 0 with w = λBx − Ax, w_F = 0, 0 ≤ x_C ⟂ w_C ≥ 0.

    ``A``, ``B``: real n×n matrices, dense or scipy.sparse. ``free``: the index set F as an index
    array or a boolean mask (default: empty, the classical EiCP). C is every other index.
    Validation happens here, before any back-end sees the data.
    """

    def __init__(self, A, B, free=None, name: str | None = None):
        self.A = _as_matrix(A, "A")
        self.B = _as_matrix(B, "B")
        if self.A.shape != self.B.shape:
            raise MEiCPError(f"A and B must have the same shape, got {self.A.shape} and {self.B.shape}.")
        self.n = self.A.shape[0]
        self.free = _free_mask(free, self.n)
        self.free_idx = np.flatnonzero(self.free)
        self.comp_idx = np.flatnonzero(~self.free)
        self.name = name or f"MEiCP(n={self.n}, |F|={self.free_idx.size})"
        #: the QuadraticMEiCP this is the 2n linearization of (set by QuadraticMEiCP.linear), so
        #: that solve() can hand the quadratic form to the methods that take it natively
        self.quadratic = None

    def __repr__(self) -> str:
        kind = "sparse" if self.is_sparse else "dense"
        return (f"MEiCP(n={self.n}, |F|={self.free_idx.size}, |C|={self.comp_idx.size}, {kind}, "
                f"symmetric={self.is_symmetric}, name={self.name!r})")

    @property
    def is_sparse(self) -> bool:
        return sp.issparse(self.A) or sp.issparse(self.B)

    @cached_property
    def norm_A(self) -> float:
        return matrix_norm1(self.A)

    @cached_property
    def norm_B(self) -> float:
        return matrix_norm1(self.B)

    @cached_property
    def is_symmetric(self) -> bool:
        """A and B both symmetric (to 1e-12 relative)."""
        return _is_symmetric(self.A, self.norm_A) and _is_symmetric(self.B, self.norm_B)

    @cached_property
    def B_is_spd(self) -> bool:
        from .linalg import is_spd
        return _is_symmetric(self.B, self.norm_B) and is_spd(self.B)

    def require_symmetric_spd(self, method: str, alternatives: str = "'ipopt' or 'enumerate'") -> None:
        """Raise MEiCPError unless A, B are symmetric and B is positive definite."""
        if not self.is_symmetric:
            which = "A" if not _is_symmetric(self.A, self.norm_A) else "B"
            raise MEiCPError(
                f"method {method!r} needs symmetric A and B, but {which} is not symmetric; "
                f"use {alternatives}, which accept nonsymmetric problems.")
        if not self.B_is_spd:
            raise MEiCPError(
                f"method {method!r} needs B symmetric positive definite, and B is not; "
                f"use {alternatives}, or check the model (enough fixed dofs, positive masses).")

    def w(self, lam: float, x: np.ndarray) -> np.ndarray:
        return lam * (self.B @ x) - self.A @ x

    def project(self, x) -> np.ndarray:
        """x projected on the cone {x_C >= 0} (a copy)."""
        y = np.array(x, dtype=np.float64)
        y[self.comp_idx] = np.maximum(y[self.comp_idx], 0.0)
        return y

    def rayleigh(self, x) -> float:
        """xᵀAx / xᵀBx (−inf when xᵀBx <= 0)."""
        q = float(x @ (self.B @ x))
        return float(x @ (self.A @ x)) / q if q > 0 else -np.inf

    def start_on_cone(self, x0, v) -> tuple[np.ndarray | None, str]:
        """The start of a method on the cone: x0 projected when that is nonzero, else the better
        (larger Rayleigh quotient) of ±v projected, v typically the top eigenvector of (A, B);
        (None, "") when all of those vanish."""
        if x0 is not None:
            x = self.project(x0)
            if np.any(x):
                return x, "x0"
        cands = [c for c in (self.project(v), self.project(-v)) if np.any(c)] if v is not None else []
        if not cands:
            return None, ""
        return max(cands, key=self.rayleigh), "projected top eigenvector"

    def face(self, support: np.ndarray):
        """(A_JJ, B_JJ, J) on J = F ∪ support, support a subset of C."""
        J = np.union1d(self.free_idx, np.asarray(support, dtype=np.int64))
        if sp.issparse(self.A):
            AJ = self.A[J][:, J]
        else:
            AJ = self.A[np.ix_(J, J)]
        if sp.issparse(self.B):
            BJ = self.B[J][:, J]
        else:
            BJ = self.B[np.ix_(J, J)]
        return AJ, BJ, J


class QuadraticMEiCP:
    """The quadratic (visco-elastic) problem (λ²M + λC + K)v = w, w_F = 0, 0 ≤ v_C ⟂ w_C ≥ 0.

    It is judged on its 2n linearization of DESIGN.md §1, z = (v, λv):
    Ã = [[−K, 0], [0, I]], B̃ = [[C, M], [I, 0]], complementarity on v_C only. A method that
    takes the quadratic form natively (flag ``quadratic`` in the registry) gets this object; every
    other method gets ``linearized()``. Solutions carry z (length 2n); ``v = z[:n]``.
    """

    def __init__(self, M, C, K, free=None, name: str | None = None):
        self.M = _as_matrix(M, "M")
        self.C = _as_matrix(C, "C (damping/viscosity)")
        self.K = _as_matrix(K, "K")
        if not (self.M.shape == self.C.shape == self.K.shape):
            raise MEiCPError(f"M, C and K must have the same shape, got {self.M.shape}, "
                             f"{self.C.shape} and {self.K.shape}.")
        self.n = self.M.shape[0]
        self.free = _free_mask(free, self.n)
        self.free_idx = np.flatnonzero(self.free)
        self.comp_idx = np.flatnonzero(~self.free)
        self.name = name or f"QuadraticMEiCP(n={self.n}, |F|={self.free_idx.size})"

    def __repr__(self) -> str:
        return (f"QuadraticMEiCP(n={self.n}, |F|={self.free_idx.size}, |C|={self.comp_idx.size}, "
                f"name={self.name!r})")

    @cached_property
    def linear(self) -> MEiCP:
        n = self.n
        if any(sp.issparse(M) for M in (self.M, self.C, self.K)):
            eye = sp.identity(n, format="csr")
            A2 = sp.block_array([[-sp.csr_matrix(self.K), None], [None, eye]], format="csr")
            B2 = sp.block_array([[sp.csr_matrix(self.C), sp.csr_matrix(self.M)], [eye, None]], format="csr")
        else:
            Z, eye = np.zeros((n, n)), np.eye(n)
            A2 = np.block([[-self.K, Z], [Z, eye]])
            B2 = np.block([[self.C, self.M], [eye, Z]])
        free2 = np.concatenate([self.free, np.ones(n, dtype=bool)])
        linear = MEiCP(A2, B2, free2, name=f"{self.name} (2n linearization)")
        linear.quadratic = self
        return linear

    def linearized(self) -> MEiCP:
        """The 2n MEiCP(Ã, B̃, F ∪ {n, …, 2n−1}) of DESIGN.md §1."""
        return self.linear

    def lift(self, lam: float, v) -> np.ndarray:
        """z = (v, λv) from a displacement vector v (length n); a length-2n z passes through."""
        v = np.asarray(v, dtype=np.float64).ravel()
        if v.size == 2 * self.n:
            return v
        if v.size != self.n:
            raise MEiCPError(f"v must have length n = {self.n} (or 2n for z), got {v.size}.")
        return np.concatenate([v, lam * v])


def residual(problem: MEiCP, lam: float, x) -> float:
    """The one accuracy figure of DESIGN.md §1, from (λ, x) alone.

    x̂ = x/‖x‖₂, ŵ = λBx̂ − Ax̂, residual = max(‖ŵ_F‖∞, ‖min(x̂_C, ŵ_C)‖∞) / (‖A‖₁ + |λ|·‖B‖₁).
    Returns inf for x = 0 or non-finite input. A QuadraticMEiCP is judged on its linearization
    (x may then be v, length n, or z = (v, λv), length 2n).
    """
    if isinstance(problem, QuadraticMEiCP):
        x = problem.lift(lam, x) if np.isfinite(lam) else np.full(2 * problem.n, np.nan)
        problem = problem.linearized()
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.shape != (problem.n,):
        raise MEiCPError(f"x must have length n = {problem.n}, got {x.shape[0]}.")
    lam = float(lam)
    nrm = np.linalg.norm(x)
    if not (np.isfinite(lam) and np.isfinite(nrm)) or nrm == 0.0:
        return float("inf")
    xh = x / nrm
    w = problem.w(lam, xh)
    r_free = np.abs(w[problem.free_idx]).max(initial=0.0)
    c = problem.comp_idx
    r_comp = np.abs(np.minimum(xh[c], w[c])).max(initial=0.0)
    scale = problem.norm_A + abs(lam) * problem.norm_B
    return float(max(r_free, r_comp) / (scale if scale > 0 else 1.0))


@dataclass
class Solution:
    """One eigenpair (λ, x) with ‖x‖₂ = 1 and w = λBx − Ax, judged by :func:`residual`."""
    lam: float
    x: np.ndarray
    w: np.ndarray
    success: bool
    residual: float
    nit: int
    time: float
    method: str
    message: str
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        return (f"Solution(method={self.method!r}, lam={self.lam:.12g}, residual={self.residual:.2e}, "
                f"success={self.success}, nit={self.nit}, time={self.time:.3g}s, message={self.message!r})")


def normalise(problem: MEiCP, x) -> np.ndarray:
    """x/‖x‖₂ with a fixed sign where the problem leaves it free: Σx_C ≥ 0 when x_C ≠ 0; with no
    complementarity dofs at all, the largest |x_i| positive. With C ≠ ∅ but x_C = 0 the sign is
    kept: it decides the sign of w_C, so flipping would break w_C ≥ 0."""
    x = np.asarray(x, dtype=np.float64).ravel()
    nrm = np.linalg.norm(x)
    if nrm == 0.0 or not np.isfinite(nrm):
        return x.copy()
    x = x / nrm
    xc = x[problem.comp_idx]
    if np.any(xc != 0.0):
        if xc.sum() < 0.0:
            x = -x
    elif problem.comp_idx.size == 0 and x[np.argmax(np.abs(x))] < 0.0:
        x = -x
    return x


def judge(problem: MEiCP, lam: float, x, *, tol: float, method: str, nit: int = 0,
          time: float = 0.0, message: str = "", info: dict | None = None) -> Solution:
    """Make the Solution of (λ, x): normalise x, recompute w and the residual, derive success."""
    x = normalise(problem, x)
    lam = float(lam)
    res = residual(problem, lam, x)
    w = problem.w(lam, x) if np.isfinite(res) else np.full(problem.n, np.nan)
    success = bool(res <= tol)
    verdict = f"residual {res:.2e} {'<=' if success else '>'} tol {tol:.0e}"
    message = f"{message}; {verdict}" if message else verdict
    return Solution(lam=lam, x=x, w=w, success=success, residual=res, nit=int(nit),
                    time=float(time), method=method, message=message, info=dict(info or {}))

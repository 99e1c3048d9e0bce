"""The problem as scaled polynomial coefficients, w = Σ_k λ^k P_k x, and the CasADi boundary.

IPOPT's tolerances are absolute, and the residual of formulations/conventions.md §2 is
relative to ‖A‖₁ + |λ|‖B‖₁: the NLP works on P_k scaled so that λ' = λ/s is of order one and the
largest ‖s^k P_k‖₁ is one. Every matrix handed to CasADi passes through :func:`sorted_csc`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..._errors import BackendUnavailable, SolverError
from ..._inputs import matrix_norm1
from ..._problem import QuadraticMEiCP


def import_casadi():
    try:
        import casadi
    except ImportError as exc:  # the package imports without CasADi; only this method needs it
        raise BackendUnavailable(
            f"method 'ipopt' needs CasADi (pip install casadi): {exc}") from None
    return casadi


def sorted_csc(M) -> sp.csc_matrix:
    """M as float64 CSC with duplicates summed and indices sorted, on a copy: CasADi aborts the
    whole process on a CSC matrix with unsorted indices (formulations/conventions.md §5)."""
    if sp.issparse(M):
        M = sp.csc_matrix(M, dtype=np.float64, copy=True)
    else:
        M = sp.csc_matrix(np.asarray(M, dtype=np.float64))
    M.sum_duplicates()
    M.sort_indices()
    return M


def sparsity(ca, M: sp.csc_matrix):
    if not M.has_sorted_indices:
        raise SolverError("internal: a CSC matrix with unsorted indices reached CasADi")
    return ca.Sparsity(M.shape[0], M.shape[1], M.indptr.tolist(), M.indices.tolist())


@dataclass
class Pieces:
    coeffs: list           # sorted CSC P_k of the scaled problem
    s: float               # λ = s·λ' (λ' is the NLP's variable)
    free_idx: np.ndarray
    comp_idx: np.ndarray
    quadratic: bool

    def w(self, lam_s, x):
        r = self.coeffs[0] @ x
        for k in range(1, len(self.coeffs)):
            r = r + lam_s**k * (self.coeffs[k] @ x)
        return r


def scaled(problem) -> Pieces:
    """P_k scaled so that λ' = λ/s is of order one and the largest ‖s^k P_k‖₁ is one: IPOPT's
    tolerances are absolute, and the residual of formulations/conventions.md §2 is relative to
    ‖A‖₁ + |λ|‖B‖₁."""
    if isinstance(problem, QuadraticMEiCP):
        raw, quadratic = [problem.K, problem.C, problem.M], True
    else:
        raw, quadratic = [-problem.A, problem.B], False
    norms = [matrix_norm1(P) for P in raw]
    d = len(raw) - 1
    s = (norms[0] / norms[d]) ** (1.0 / d) if norms[0] > 0 and norms[d] > 0 else 1.0
    sigma = max(nk * s**k for k, nk in enumerate(norms)) or 1.0
    coeffs = [sorted_csc(P * (s**k / sigma)) for k, P in enumerate(raw)]
    return Pieces(coeffs, s, problem.free_idx, problem.comp_idx, quadratic)

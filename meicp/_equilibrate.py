"""Diagonal equilibration of an MEiCP, as a reduction with ``apply`` and ``invert`` (the style of
cvxpy's reductions): formulations/conventions.md §6.

For E = diag(e), e > 0, the congruence MEiCP(EAE, EBE, F) has exactly the solutions of
MEiCP(A, B, F) with the same λ: x = E·x̃ (E keeps the cone x_C ≥ 0, and w = E⁻¹·w̃ keeps
w_C ≥ 0 and x_Cᵀw_C = x̃_Cᵀw̃_C). A problem built as D·A·D, D·B·D with D far from the identity
(units of very different size, say) is solved on EAE, EBE with E ≈ D⁻¹, where its residual
means what it says, and the answer is mapped back and judged in the user's units.

e is found by symmetric Ruiz sweeps on the pair: each sweep divides e_i by the square root of
row i's measure max(‖Ã_i‖∞ / max|Ã|, ‖B̃_i‖∞ / max|B̃|), so that both matrices' rows end near
unit size together. Every e_i is a power of two: the scaling, and the map back, are exact.
A problem whose row measures are within a factor SPREAD_MIN of each other is left as it is
(:func:`equilibration` returns None): the scenes' material contrasts (up to 1.5·10³ here) are
not touched, and nothing is copied.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._problem import MEiCP

#: row measures within this factor of each other: no equilibration (the identity)
SPREAD_MIN = 2.0 ** 12
#: where a problem may hold the spread of its row measures at e = 1, max m / min m, computed
#: by the same operations elsewhere (meicp._kernels.dense_properties, for solve_batch)
ROW_SPREAD = "_row_spread"
#: Ruiz sweeps at most, and the spread of the row measures at which they stop
SWEEPS, SPREAD_DONE = 20, 4.0


def _measure(A, B, e: np.ndarray) -> np.ndarray:
    """Each row's size in the pair (EAE, EBE), relative to the largest entry of each matrix;
    1 for a row that is zero in both."""
    ra = e * _scaled_row_max(A, e)      # row i of EAE is e_i·A_i·E: its max, without forming it
    rb = e * _scaled_row_max(B, e)
    top_a, top_b = ra.max(initial=0.0), rb.max(initial=0.0)
    m = np.maximum(ra / top_a if top_a > 0 else 0.0, rb / top_b if top_b > 0 else 0.0)
    return np.where(m > 0, m, 1.0)


def _scaled_row_max(M, e: np.ndarray) -> np.ndarray:
    """max_j |M_ij|·e_j for every row i."""
    if sp.issparse(M):
        M = sp.csr_matrix(M)
        out = np.zeros(M.shape[0])
        rows = np.flatnonzero(np.diff(M.indptr))          # rows with stored entries
        if rows.size:
            values = np.abs(M.data) * e[M.indices]
            out[rows] = np.maximum.reduceat(values, M.indptr[rows])
        return out
    return (np.abs(np.asarray(M, dtype=np.float64)) * e[None, :]).max(axis=1, initial=0.0)


class Equilibration:
    """The reduction MEiCP(A, B, F) → MEiCP(EAE, EBE, F), E = diag(e) (module docstring).

    ``apply(problem)`` is the equilibrated problem, ``invert(x̃)`` a pair's vector in the
    problem's own units (x = E·x̃), ``forward(x)`` the other way (x̃ = E⁻¹·x, for a start)."""

    def __init__(self, e: np.ndarray) -> None:
        self.e = np.asarray(e, dtype=np.float64)

    @property
    def spread(self) -> float:
        """max e / min e: how far from the identity the scaling is."""
        return float(self.e.max() / self.e.min())

    def apply(self, problem: MEiCP) -> MEiCP:
        e = self.e

        def congruence(M):
            if sp.issparse(M):
                M = sp.csr_matrix(M, copy=True)
                row = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
                M.data = M.data * e[row] * e[M.indices]
                return M
            return e[:, None] * np.asarray(M, dtype=np.float64) * e[None, :]

        near_null = problem.near_null_space
        if near_null is not None:
            near_null = np.asarray(near_null, dtype=np.float64) / e[:, None]
        return MEiCP(congruence(problem.A), congruence(problem.B), problem.free,
                     name=f"{problem.name} (equilibrated)", near_null_space=near_null)

    def invert(self, x: np.ndarray) -> np.ndarray:
        """x = E·x̃: a vector of the equilibrated problem in the problem's own units."""
        return self.e * np.asarray(x, dtype=np.float64)

    def forward(self, x: np.ndarray) -> np.ndarray:
        """x̃ = E⁻¹·x: a vector of the problem (a start) in the equilibrated units."""
        return np.asarray(x, dtype=np.float64) / self.e


def equilibration(problem: MEiCP) -> Equilibration | None:
    """The Ruiz equilibration of ``problem`` (module docstring), or None when its rows are
    balanced already (within SPREAD_MIN) or it has a quadratic form (whose methods take M, C, K
    themselves)."""
    if problem.quadratic is not None or problem.n < 2:
        return None
    spread = problem.__dict__.get(ROW_SPREAD)
    if spread is not None and spread <= SPREAD_MIN:
        return None
    e = np.ones(problem.n)
    m = _measure(problem.A, problem.B, e)
    # kept with the problem's other checks: a small problem solved again skips the measure
    # (40 us of a 1.4 ms solve at n = 50)
    problem.__dict__.setdefault(ROW_SPREAD, float(m.max() / m.min()))
    if m.max() / m.min() <= SPREAD_MIN:
        return None
    for _ in range(SWEEPS):
        e = e / np.sqrt(m)
        m = _measure(problem.A, problem.B, e)
        if m.max() / m.min() <= SPREAD_DONE:
            break
    e = np.ldexp(1.0, np.round(np.log2(e / np.sqrt(e.max() * e.min()))).astype(int))
    return Equilibration(e)


def equilibrated(problem: MEiCP, x0: np.ndarray | None = None
                 ) -> tuple[MEiCP, np.ndarray | None, Equilibration | None]:
    """(the problem solve() works on, its start x0 in those units, the Equilibration or None)."""
    scaling = equilibration(problem)
    if scaling is None:
        return problem, x0, None
    return scaling.apply(problem), None if x0 is None else scaling.forward(x0), scaling

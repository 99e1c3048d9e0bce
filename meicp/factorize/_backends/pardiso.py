"""MKL PARDISO (the `fast` extra): Cholesky (kind "spd") or Bunch–Kaufman LDLᵀ with the inertia
("symmetric"), METIS ordering. Its analysis (the ordering) is kept, so a refactorisation on the
same pattern skips it. It is chosen from PARDISO_MIN unknowns, where it beats SuperLU
(docs/sparse.md has the measurements). MKL itself is loaded only when a problem of that size
first asks whether PARDISO is there (meicp.factorize._backends._mkl).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..._deadline import Deadline
from .._core import Analysis, Factor, Prediction, SingularMatrix, register_backend
from . import _mkl

#: from this many unknowns PARDISO, when installed, is chosen over SuperLU (docs/sparse.md)
PARDISO_MIN = 5_000


@register_backend
class PardisoFactor(Factor):
    name = "pardiso"
    title = "MKL PARDISO"
    min_n = PARDISO_MIN
    proves_definiteness = True
    missing = ("pip install 'meicp[fast]' (Linux or Windows on x86_64) for the fast back-end: "
               "2-5x faster than SciPy's SuperLU from 10^5 unknowns, with half its memory")

    predicts = True
    #: seconds per flop, per factor entry, per row and fixed; of the analysis per stored entry
    #: and row; of a solve per factor entry and row (docs/time-limits.md: measured on random
    #: sparse, banded, arrow-head and lattice patterns, 2·10³…10⁵ unknowns, one thread, and
    #: kept above the slowest runs)
    cost = (2.5e-10, 8e-8, 4e-7, 0.02)
    analysis_cost = (1.5e-6, 1.5e-6)
    solve_cost = (8e-9, 2e-7)

    @classmethod
    def available(cls) -> bool:
        return _mkl.available()

    def __init__(self, M: Any, kind: str = "symmetric") -> None:
        self._analyse(M, kind)
        self._factor()

    def _analyse(self, M: Any, kind: str) -> None:
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._keep_pattern(M)
        # the upper triangle, and where its entries come from in M's data (for refactorisations)
        U, self._upper = _upper_triangle(M)
        mtype = _mkl.SPD if kind == "spd" else _mkl.SYMMETRIC_INDEFINITE
        self.handle = _mkl.Handle(U, mtype)       # phase 11: ordering and symbolic analysis

    @classmethod
    def analyse(cls, M: Any, kind: str = "symmetric", deadline: Deadline | None = None,
                label: str = "a sparse factorisation", grace: bool = False) -> Analysis:
        """PARDISO's phase 11 (METIS ordering, symbolic factorisation): it reports the factor's
        entries (iparm 18) and the factorisation's flops (iparm 19). It starts only when its
        own prediction (linear in the entries) fits in ``deadline``."""
        cls.require_analysis(M, deadline, label, grace)
        factor = cls.__new__(cls)
        factor._analyse(M, kind)
        h = factor.handle
        flops, entries = h.factor_flops, h.factor_entries
        prediction = Prediction(cls.title, factor.n, entries, flops,
                                cls.predicted_seconds(flops, entries, factor.n),
                                "its analysis (phase 11)")
        return Analysis(cls, M, kind, prediction, factor)

    @classmethod
    def _from_analysis(cls, analysis: Analysis) -> "PardisoFactor":
        factor = analysis.state
        factor._factor()
        return factor

    def _factor(self, values: np.ndarray | None = None) -> None:
        try:
            self.handle.factor(values)
        except _mkl.PardisoError as exc:
            if exc.code == -4:
                why = ("the matrix is not positive definite (PARDISO: zero or negative pivot)"
                       if self.kind == "spd" else str(exc))
                raise SingularMatrix(why) from None
            raise

    def refactorize(self, M: Any) -> None:
        M = self._same_pattern(M)
        values = np.zeros(self.handle.data.size)
        take = self._upper >= 0
        values[take] = M.data[self._upper[take]]
        self._factor(values)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.handle.solve(b)

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        if self.kind == "spd":
            return (self.n, 0, 0)     # the Cholesky factorisation succeeded
        return self.handle.inertia

    @property
    def factor_entries(self) -> int:
        return self.handle.factor_entries

    @property
    def perturbed(self) -> bool:
        return self.handle.perturbed_pivots > 0

    def refactor_less_perturbed(self) -> bool:
        if not self.perturbed or self.handle.perturbation >= _mkl.LEAST_PERTURBATION:
            return False
        self.handle.perturbation = _mkl.LEAST_PERTURBATION
        self._factor()
        return True


def _upper_triangle(M: sp.csr_matrix) -> tuple[sp.csr_matrix, np.ndarray]:
    """(U, positions): the upper triangle of M (sorted CSR) as PARDISO takes it, every diagonal
    entry stored, and for each entry of U its index in M.data (−1 for a diagonal entry M does
    not store)."""
    n = M.shape[0]
    row = np.repeat(np.arange(n, dtype=np.int32), np.diff(M.indptr))
    upper = M.indices >= row
    if np.count_nonzero(M.indices == row) == n:     # the diagonal is stored: a selection
        counts = np.bincount(row[upper], minlength=n)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        pos = np.flatnonzero(upper)
        return sp.csr_matrix((M.data[pos], M.indices[pos], indptr), shape=(n, n)), pos
    U = _mkl.upper_csr(M)
    keys_m = row.astype(np.int64) * n + M.indices
    row_u = np.repeat(np.arange(n), np.diff(U.indptr))
    keys_u = row_u.astype(np.int64) * n + U.indices
    pos = np.minimum(np.searchsorted(keys_m, keys_u), keys_m.size - 1)   # keys_m is sorted
    return U, np.where(keys_m[pos] == keys_u, pos, -1)

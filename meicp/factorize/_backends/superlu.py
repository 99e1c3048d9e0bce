"""SciPy's SuperLU in symmetric mode: always there, the back-end of small problems.

SuperLU orders by MMD on AᵀA + A with diagonal pivots: when it keeps the symmetric permutation
the LU is an LDLᵀ in disguise (U = D·Lᵀ) and the signs of U's diagonal give the inertia
(Sylvester). The inertia is read only when asked (reading U doubles the peak memory at 10⁶
unknowns). It does not check definiteness in "spd" mode, and keeps no symbolic analysis: a
refactorisation is a full factorisation (the pattern is still checked, so that every back-end
agrees on what it accepts).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._core import Factor, SingularMatrix, register_backend


@register_backend
class SuperLUFactor(Factor):
    name = "superlu"
    title = "SciPy's SuperLU"
    min_n = 0
    proves_definiteness = False
    missing = "pip install scipy (a core dependency of meicp: the installation is incomplete)"

    def __init__(self, M: Any, kind: str = "symmetric") -> None:
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._keep_pattern(M)
        self._factor(M)

    def _factor(self, M: sp.csr_matrix) -> None:
        try:
            self.lu = spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                options=dict(SymmetricMode=True))
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SingularMatrix(str(exc)) from None
        self._inertia: tuple[int, int, int] | None | bool = False        # not read yet

    def refactorize(self, M: Any) -> None:
        self._factor(self._same_pattern(M))

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(np.asarray(b, dtype=np.float64))

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        if self._inertia is False:
            self._inertia = None
            if np.array_equal(self.lu.perm_r, self.lu.perm_c):
                d = self.lu.U.diagonal()
                tiny = np.finfo(float).eps * max(float(np.abs(d).max(initial=0.0)), 1e-300)
                self._inertia = (int((d > tiny).sum()), int((d < -tiny).sum()),
                                 int((np.abs(d) <= tiny).sum()))
        return self._inertia if self._inertia is not False else None

    @property
    def factor_entries(self) -> int:
        return int(self.lu.L.nnz + self.lu.U.nnz - self.n)

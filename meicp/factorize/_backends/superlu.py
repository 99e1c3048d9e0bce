"""SciPy's SuperLU in symmetric mode: always there, the back-end of small problems.

SuperLU orders by MMD on AᵀA + A with diagonal pivots: when it keeps the symmetric permutation
the LU is an LDLᵀ in disguise (U = D·Lᵀ) and the signs of U's diagonal give the inertia
(Sylvester). The inertia is read only when asked (reading U doubles the peak memory at 10⁶
unknowns). It does not check definiteness in "spd" mode, and keeps no symbolic analysis: a
refactorisation is a full factorisation (the pattern is still checked, so that every back-end
agrees on what it accepts).

Prediction: :meth:`SuperLUFactor.analyse` asks SuperLU for its own column ordering (MMD on
AᵀA + A, the same call as its factorisation makes: an incomplete factorisation that keeps
nothing returns it) and counts the symbolic Cholesky factor of that ordering
(meicp.factorize._symbolic). With diagonal pivots kept, L and U have exactly that pattern
(measured: to the entry on random sparse, banded and lattice patterns); the factorisation then
runs on the permuted matrix in its natural order, so the ordering is not computed twice. The
ordering itself cannot be predicted (minimum degree on an arrow-head pattern of 10⁵ unknowns
took 32 s, on a band of the same size 0.7 s): under a time limit it runs in a forked worker
killed at the limit (meicp._stoppable), and only the permutation comes back.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ... import _stoppable
from ..._deadline import Deadline, OutOfTime
from .._core import Analysis, Factor, Prediction, SingularMatrix, register_backend
from .._symbolic import cholesky_figures, column_counts

_OPTIONS = dict(diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


@register_backend
class SuperLUFactor(Factor):
    name = "superlu"
    title = "SciPy's SuperLU"
    min_n = 0
    proves_definiteness = False
    missing = "pip install scipy (a core dependency of meicp: the installation is incomplete)"

    predicts = True
    #: seconds per flop (of the LU: twice the Cholesky's), per factor entry, per row and fixed;
    #: of a solve per factor entry and row (docs/time-limits.md, as PARDISO's)
    cost = (1.7e-10, 2.2e-7, 9e-7, 0.005)
    solve_cost = (4e-9, 8e-8)
    #: below this many stored entries the ordering runs in this process (a fork costs more)
    IN_PROCESS_MAX = 20_000

    def __init__(self, M: Any, kind: str = "symmetric") -> None:
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._keep_pattern(M)
        self._order: np.ndarray | None = None
        self._factor(M)

    @classmethod
    def analyse(cls, M: Any, kind: str = "symmetric", deadline: Deadline | None = None,
                label: str = "a sparse factorisation", grace: bool = False) -> Analysis:
        M = sp.csr_matrix(M)
        M.sort_indices()
        n = M.shape[0]
        if (deadline is not None and deadline.limited and M.nnz > cls.IN_PROCESS_MAX
                and _stoppable.available()):
            _, end, hard_at = deadline.ends()
            until = hard_at if grace else end
            done, perm = _stoppable.run(lambda: _ordering(M), until)
            if not done:
                raise OutOfTime(f"{label} (its ordering)", 0.0, n, deadline,
                                "SuperLU's minimum-degree ordering was stopped at the time limit")
            if isinstance(perm, _stoppable.ChildError):
                perm = None
        else:
            perm = _ordering(M)
        if perm is None:       # singular already here: the factorisation says so itself
            return Analysis(cls, M, kind)
        order = np.empty(n, dtype=np.int64)
        order[perm] = np.arange(n)                # order[k]: the k-th pivot
        counts = column_counts(M, order)
        if counts is None:
            return Analysis(cls, M, kind, None, order)
        entries, flops = cholesky_figures(counts)
        # L and U each have the Cholesky pattern; the LU does twice the Cholesky's flops
        prediction = Prediction(cls.title, n, 2 * entries - n, 2.0 * flops,
                                cls.predicted_seconds(2.0 * flops, 2 * entries - n, n),
                                "the symbolic Cholesky counts of its MMD ordering")
        return Analysis(cls, M, kind, prediction, order)

    @classmethod
    def _from_analysis(cls, analysis: Analysis) -> "SuperLUFactor":
        factor = cls.__new__(cls)
        M = sp.csr_matrix(analysis.M)
        M.sort_indices()
        factor.n, factor.kind = M.shape[0], analysis.kind
        factor._keep_pattern(M)
        factor._order = analysis.state
        factor._factor(M)
        return factor

    def _factor(self, M: sp.csr_matrix) -> None:
        try:
            if self._order is None:
                self.lu = spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", **_OPTIONS)
            else:   # the analysed ordering, applied once, in SuperLU's natural order
                q = self._order
                self.lu = spla.splu(M[q][:, q].tocsc(), permc_spec="NATURAL", **_OPTIONS)
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SingularMatrix(str(exc)) from None
        self._inertia: tuple[int, int, int] | None | bool = False        # not read yet

    def refactorize(self, M: Any) -> None:
        self._factor(self._same_pattern(M))

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=np.float64)
        if self._order is None:
            return self.lu.solve(b)
        q = self._order            # M[q][:, q] y = b[q], x[q] = y
        x = np.empty_like(b)
        x[q] = self.lu.solve(np.ascontiguousarray(b[q]))
        return x

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        if self._inertia is False:
            self._inertia = None
            if np.array_equal(self.lu.perm_r, self.lu.perm_c):
                d = self.lu.U.diagonal()
                tiny = np.finfo(float).eps * max(float(np.abs(d).max(initial=0.0)), 1e-300)
                self._inertia = (int((d > tiny).sum()), int((d < -tiny).sum()),
                                 int((np.abs(d) <= tiny).sum()))
        return None if isinstance(self._inertia, bool) else self._inertia

    @property
    def factor_entries(self) -> int:
        return int(self.lu.L.nnz + self.lu.U.nnz - self.n)


def _ordering(M: sp.csr_matrix) -> np.ndarray | None:
    """SuperLU's column permutation for M (perm_c: column j goes to position perm_c[j]), from an
    incomplete factorisation that keeps nothing; None when M is singular already there."""
    try:
        return spla.spilu(M.tocsc(), drop_tol=1e300, fill_factor=1.0,
                          permc_spec="MMD_AT_PLUS_A", **_OPTIONS).perm_c
    except RuntimeError:
        return None

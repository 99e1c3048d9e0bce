"""Exact enumeration: every support S ⊆ C, the eigenpairs of each face, the sign conditions.

A solution with support S (x_S > 0, x_{C∖S} = 0) is an eigenpair of (A_JJ, B_JJ), J = F ∪ S,
whose eigenvector is positive on S and whose w = λBx − Ax is nonnegative on C∖S. Visiting all
2^|C| faces finds every solution with simple eigenvalues on its face. Symmetric pencils with B
positive definite use LAPACK's eigh; others eig, real eigenvalues only. See formulations/enumerate.md.
"""
from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg as sla

from ..linalg import dense
from ..problem import MEiCP, MEiCPError, normalise, residual
from ..registry import Raw, register

MAX_C = 16
MAX_N = 1500


def _check(problem: MEiCP) -> None:
    nc = problem.comp_idx.size
    if nc > MAX_C:
        raise MEiCPError(f"enumerate visits 2^|C| faces and |C| = {nc} > {MAX_C}: "
                         "use 'spg' (symmetric) or 'ipopt' (any problem).")
    if problem.n > MAX_N:
        raise MEiCPError(f"enumerate solves dense face eigenproblems and n = {problem.n} > {MAX_N}: "
                         "use 'spg' or 'ipopt'.")


def all_solutions(problem: MEiCP, accept: float = 1e-9):
    """Every solution (λ, x), ‖x‖ = 1, found face by face; residual <= ``accept`` each."""
    _check(problem)
    A, B = dense(problem.A), dense(problem.B)
    F, C = problem.free_idx, problem.comp_idx
    symmetric = problem.is_symmetric and problem.B_is_spd
    out = []
    for size in range(C.size + 1):
        for S in itertools.combinations(C.tolist(), size):
            S = np.array(S, dtype=np.int64)
            J = np.union1d(F, S)
            if J.size == 0:
                continue
            AJ, BJ = A[np.ix_(J, J)], B[np.ix_(J, J)]
            if symmetric:
                vals, vecs = sla.eigh(AJ, BJ)
            else:
                vals, vecs = sla.eig(AJ, BJ)
                real = np.isfinite(vals) & (np.abs(vals.imag) <= 1e-9 * np.maximum(1.0, np.abs(vals)))
                vals, vecs = vals[real].real, vecs[:, real].real
            pos_S = np.searchsorted(J, S)
            for lam, v in zip(vals, vecs.T):
                v = v / np.abs(v).max()
                if S.size:
                    if v[pos_S].sum() < 0:
                        v = -v
                    if v[pos_S].min() <= 1e-12:  # not strictly inside this face
                        continue
                x = np.zeros(problem.n)
                x[J] = v
                x = normalise(problem, x)
                if residual(problem, lam, x) <= accept:
                    out.append((float(lam), x))
    return _unique(out)


def _unique(pairs):
    """Drop repeats (the same pair from round-off on two faces)."""
    kept = []
    for lam, x in sorted(pairs, key=lambda p: p[0]):
        if not any(abs(lam - l2) <= 1e-9 * max(1.0, abs(lam)) and np.abs(x - x2).max() <= 1e-7
                   for l2, x2 in kept):
            kept.append((lam, x))
    return kept


@register("enumerate", check=_check,
          accepts="any A, B (symmetric: eigh; else eig, real λ); |C| <= 16",
          cost="2^|C| dense face eigensolves, O(2^|C|·n³)",
          accuracy="exact to round-off (residual ~1e-16)", uses_start=False)
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False):
    sols = all_solutions(problem)
    if not sols:
        return Raw(np.nan, np.zeros(problem.n), 2 ** problem.comp_idx.size,
                   "no solution on any face: this MEiCP has none", dict(solutions=0))
    lam, x = sols[-1]
    return Raw(lam, x, 2 ** problem.comp_idx.size,
               f"largest of {len(sols)} solutions over 2^{problem.comp_idx.size} faces",
               dict(solutions=len(sols)))

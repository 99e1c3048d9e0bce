"""Exact enumeration: every support S ⊆ C, the eigenpairs of each face, the sign conditions.

A solution with support S (x_S > 0, x_{C∖S} = 0) is an eigenpair of (A_JJ, B_JJ), J = F ∪ S,
whose eigenvector is positive on S and whose w = λBx − Ax is nonnegative on C∖S. Visiting all
2^|C| faces finds every solution with simple eigenvalues on its face. Symmetric pencils with B
positive definite use LAPACK's eigh; others eig, real eigenvalues only. See
formulations/enumerate.md.
"""
from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg as sla

from .._errors import InputError
from .._linalg import dense, real_eigenvalues
from .._problem import MEiCP, normalise, residual_formula
from ..registry import AutoRule, Raw, register

MAX_C = 16
MAX_N = 1500
#: refuse when 2^|C| dense face eigensolves would cost more than this many flops (~10 s here)
MAX_FLOPS = 1e10
#: `auto` sends problems up to these sizes here (exact, and at this size as fast as any method)
AUTO_MAX_C, AUTO_MAX_N = 10, 60


def _small(problem: MEiCP, quadratic: bool) -> str | None:
    nc = problem.comp_idx.size
    if nc <= AUTO_MAX_C and problem.n <= AUTO_MAX_N:
        return f"small (n = {problem.n}, |C| = {nc}): exact enumeration of the 2^{nc} faces"
    return None


def _last_resort(problem: MEiCP, quadratic: bool) -> str | None:
    if problem.comp_idx.size <= MAX_C:
        return "no other registered method takes this problem: exact enumeration"
    return None


def _check(problem: MEiCP, max_flops: float = MAX_FLOPS) -> None:
    nc = problem.comp_idx.size
    if nc > MAX_C:
        raise InputError(f"enumerate visits 2^|C| faces and |C| = {nc} > {MAX_C}")
    if problem.n > MAX_N:
        raise InputError(f"enumerate solves dense face eigenproblems and n = {problem.n} > "
                         f"{MAX_N}")
    flops = 2.0 ** nc * 10.0 * problem.n ** 3
    if flops > max_flops:
        raise InputError(f"enumerate would solve 2^{nc} dense face eigenproblems of up to "
                         f"{problem.n} unknowns (about {flops:.0e} flops, over the "
                         f"{max_flops:.0e} budget)")


def all_solutions(problem: MEiCP, accept: float = 1e-9, max_flops: float = MAX_FLOPS):
    """Every solution (λ, x), ‖x‖ = 1, found face by face; residual <= ``accept`` each.

    All eigenpairs of a face are screened at once (dense products, no per-pair Python work).
    ``max_flops`` raises the work budget (the benchmarks' exact checks wait longer than solve)."""
    _check(problem, max_flops)
    return _unique(_faces(problem, accept))


def _faces(problem: MEiCP, accept: float):
    A, B = dense(problem.A), dense(problem.B)
    n = problem.n
    F, C = problem.free_idx, problem.comp_idx
    symmetric = problem.is_symmetric and problem.B_is_spd
    norm_A, norm_B = problem.norm_A, problem.norm_B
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
                real = real_eigenvalues(vals)
                vals, vecs = vals[real].real, vecs[:, real].real
            if vals.size == 0:
                continue
            V = vecs / np.linalg.norm(vecs, axis=0)          # unit columns
            pos_S = np.searchsorted(J, S)
            if S.size == 0:  # x_C = 0: the sign of x is the sign of w_C, so both are candidates
                vals, V = np.concatenate([vals, vals]), np.hstack([V, -V])
            else:
                V = V * np.where(V[pos_S].sum(axis=0) < 0, -1.0, 1.0)
                # strictly in the face
                inside = V[pos_S].min(axis=0) > 1e-12 * np.abs(V).max(axis=0)
                vals, V = vals[inside], V[:, inside]
                if vals.size == 0:
                    continue
            X = np.zeros((n, vals.size))
            X[J] = V
            W = (B @ X) * vals - A @ X                        # ŵ for every candidate
            res = residual_formula(W, norm_A + np.abs(vals) * norm_B, X, F, C)
            for k in np.flatnonzero(res <= accept):
                out.append((float(vals[k]), normalise(problem, X[:, k])))
    return out


def _unique(pairs):
    """Drop repeats: the same pair found on two faces through a vanishing component. Pairs are
    keyed by λ to 8 and x to 6 significant decimals (vectorised; no pairwise loop)."""
    if not pairs:
        return []
    lams = np.array([p[0] for p in pairs])
    X = np.array([p[1] for p in pairs])
    scale = max(1.0, float(np.abs(lams).max()))
    keys = np.column_stack([np.round(lams / scale, 8), np.round(X, 6)]) + 0.0  # + 0.0: no −0
    _, first = np.unique(keys, axis=0, return_index=True)
    first = first[np.argsort(lams[first], kind="stable")]
    return [pairs[i] for i in first]


@register("enumerate", check=_check,
          domain="any A, B (symmetric: eigh; else eig, real λ); |C| <= 16",
          cost="2^|C| dense face eigensolves, O(2^|C|·n³)",
          accuracy="exact to round-off (residual ~1e-16)", uses_start=False,
          # small problems first (before any iterative method); the last resort otherwise
          auto=(AutoRule(20, _small), AutoRule(70, _last_resort)))
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False):
    sols = all_solutions(problem)
    if not sols:
        return Raw(np.nan, np.zeros(problem.n), 2 ** problem.comp_idx.size,
                   "no solution on any face: this MEiCP has none", status="no_solution",
                   extras=dict(solutions=0))
    lam, x = sols[-1]
    return Raw(lam, x, 2 ** problem.comp_idx.size,
               f"largest of {len(sols)} solutions over 2^{problem.comp_idx.size} faces",
               extras=dict(solutions=len(sols)))

"""Eigensolver fast path: with no complementarity dofs (C = ∅) the MEiCP is A x = λ B x.

The answer is the largest real eigenvalue: dense LAPACK for small problems, shift-invert
Lanczos (eigsh) at a shift placed above the spectrum's top by an inertia count for large sparse
symmetric ones. See formulations/eig.md.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._errors import InputError
from .._linalg import dense, largest_eigpair, real_eigenvalues
from .._problem import MEiCP
from .._solution import Stats
from ..registry import AutoRule, Raw, register

DENSE_NONSYMMETRIC_MAX = 3000


def _check(problem: MEiCP) -> None:
    if problem.comp_idx.size:
        raise InputError(f"method 'eig' needs every dof free (C empty); this problem has "
                         f"|C| = {problem.comp_idx.size}")
    if not (problem.is_symmetric and problem.B_is_spd) and problem.n > DENSE_NONSYMMETRIC_MAX:
        raise InputError(f"'eig' solves nonsymmetric or indefinite pencils densely, up to n = "
                         f"{DENSE_NONSYMMETRIC_MAX}; this one has n = {problem.n}")


def _all_free(problem: MEiCP, quadratic: bool) -> str | None:
    if problem.comp_idx.size == 0:
        return "no complementarity dofs: a generalized eigenproblem"
    return None


def _all_free_linear(problem: MEiCP, quadratic: bool) -> str | None:
    return None if quadratic else _all_free(problem, quadratic)


@register("eig", check=_check,
          domain="C empty (all dofs free); symmetric with B SPD at any size, else dense",
          cost="one dense eigh, or one sparse factorisation + shift-invert Lanczos",
          accuracy="residual ~1e-15", uses_start=False, complementarity=False,
          # first for a linear problem; a quadratic one goes first to a method that takes it
          # natively, when there is one (its rule comes before the second one here)
          auto=(AutoRule(10, _all_free_linear), AutoRule(40, _all_free)))
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False):
    if problem.is_symmetric and problem.B_is_spd:
        lam, x, how = largest_eigpair(problem.A, problem.B)
        return Raw(lam, x, 1, f"largest eigenvalue by {how.how}",
                   stats=Stats(factorizations=how.factorizations), extras=dict(sigma=how.sigma))
    vals, vecs = sla.eig(dense(problem.A), dense(problem.B))
    real = real_eigenvalues(vals)
    if not real.any():
        return Raw(np.nan, np.zeros(problem.n), 1, "the pencil has no real eigenvalue",
                   status="no_solution")
    i = np.flatnonzero(real)[np.argmax(vals[real].real)]
    return Raw(float(vals[i].real), vecs[:, i].real, 1, "largest real eigenvalue by dense eig")

"""Eigensolver fast path: with no complementarity dofs (C = ∅) the MEiCP is A x = λ B x.

The answer is the largest real eigenvalue: dense LAPACK for small problems, shift-invert
Lanczos (eigsh) at a shift placed above the spectrum's top by an inertia count for large sparse
symmetric ones. See formulations/eig.md.
"""
from __future__ import annotations

import numpy as np

from .._deadline import Deadline, stored_entries
from .._enclosure import enclose, real_eigenpairs
from .._errors import InputError
from .._linalg import dense, largest_eigpair
from .._problem import MEiCP, residual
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
          accuracy="residual ~1e-15", uses_start=False, complementarity=False, time_limit=True,
          # first for a linear problem; a quadratic one goes first to a method that takes it
          # natively, when there is one (its rule comes before the second one here)
          auto=(AutoRule(10, _all_free_linear), AutoRule(40, _all_free)))
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False):
    # one eigensolve, which cannot be stopped once started: it starts only when it fits
    clock = Deadline.of(time_limit)
    clock.require("eigensolve", problem.n, stored_entries(problem))
    if problem.is_symmetric and problem.B_is_spd:
        with clock.timed("eigensolve", problem.n, stored_entries(problem)):
            lam, x, how = largest_eigpair(problem.A, problem.B)
        return Raw(lam, x, 1, f"largest eigenvalue by {how.how}",
                   stats=Stats(factorizations=how.factorizations), extras=dict(sigma=how.sigma))
    A, B = dense(problem.A), dense(problem.B)
    enc = enclose(A, B)
    vals, vecs = real_eigenpairs(A, B, enc.values, enc.vectors, enc.radius if enc.ok else None)
    if vals.size == 0:
        return Raw(np.nan, np.zeros(problem.n), 1, "the pencil has no real eigenvalue",
                   status="no_solution")
    # largest first among those the residual accepts (a split pair taken at its real part may
    # not be one: then the next)
    order = np.argsort(-vals)
    for i in order:
        x = vecs[:, i]
        if residual(problem, float(vals[i]), x) <= max(tol, 1e-9):
            return Raw(float(vals[i]), x, 1, "largest real eigenvalue by dense eig")
    i = order[0]
    return Raw(float(vals[i]), vecs[:, i], 1, "largest real eigenvalue by dense eig")

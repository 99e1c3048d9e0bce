"""The start of an IPOPT solve: x on the cone and λ' from xᵀP(λ')x = 0 (formulations/nlp.md)."""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..._deadline import Deadline, OutOfTime
from ..._linalg import dense, largest_eigpair, real_eigenvalues
from ..._problem import QuadraticMEiCP, residual_formula
from .scaling import Pieces

#: a start from a dense nonsymmetric eigensolve only up to this many unknowns
DENSE_GUESS_MAX = 400


def lam_from_x(pieces: Pieces, x, hint=None):
    """λ' with xᵀP(λ')x = 0, which every solution satisfies (x_F·w_F = 0 and x_C ⟂ w_C): a ratio
    for linear problems, a real root of a quadratic (nearest ``hint``, else the largest)."""
    a = [float(x @ (P @ x)) for P in pieces.coeffs]
    if len(a) == 2:
        return -a[0] / a[1] if abs(a[1]) > 1e-14 else hint
    if abs(a[2]) > 1e-14:
        roots = np.roots(a[::-1])
    else:
        roots = np.array([-a[0] / a[1]] if abs(a[1]) > 1e-14 else [])
    real = [float(r) for r in roots[real_eigenvalues(roots)].real]
    if not real:
        return hint
    return max(real) if hint is None else min(real, key=lambda r: abs(r - hint))


def eigen_guess(problem, deadline: Deadline | None = None):
    """(λ, x) of the largest real eigenvalue of the pencil without complementarity, or None.

    Symmetric with B positive definite (also: the symmetric part of A when only A is
    nonsymmetric): one largest_eigpair, dense or shift-invert. Otherwise a dense generalized
    eig, only up to DENSE_GUESS_MAX unknowns (LAPACK's ggev costs seconds beyond). The
    eigensolve's factorisation starts only when its prediction fits in ``deadline``; None when it
    does not (the start is then x_C = 1)."""
    linear = problem.linearized() if isinstance(problem, QuadraticMEiCP) else problem
    if not isinstance(problem, QuadraticMEiCP) and problem.B_is_spd:
        A = problem.A if problem.is_symmetric else (problem.A + problem.A.T) * 0.5
        try:
            lam, x, _ = largest_eigpair(A, problem.B, deadline=Deadline.of(deadline))
        except OutOfTime:       # no eigenvector start within the time limit: x_C = 1
            return None
        return lam, x
    if linear.n > DENSE_GUESS_MAX:
        return None
    vals, vecs = sla.eig(dense(linear.A), dense(linear.B))
    real = real_eigenvalues(vals)
    if not real.any():
        return None
    i = np.flatnonzero(real)[np.argmax(vals[real].real)]
    return float(vals[i].real), vecs[:problem.n, i].real


def starting_point(problem, pieces: Pieces, x0, lam_bounds, deadline: Deadline | None = None):
    """(λ', x): x on the cone with ‖x‖ = 1 and λ' from xᵀP(λ')x = 0, within its bounds.
    From x0 when given, else from the top eigenvector (the sign that violates complementarity
    least), else x_C = 1."""
    n = problem.n
    hint, cands = None, []
    if x0 is not None and not np.all(np.isfinite(x0)):
        x0 = None           # a failed run handed back by solve's refinement: start afresh
    if x0 is not None:
        x0 = np.asarray(x0, dtype=np.float64).ravel()
        if pieces.quadratic and x0.size == 2 * n:    # z = (v, y): λ = vᵀy/vᵀv when y ∥ v
            v, y = x0[:n], x0[n:]
            if np.any(v) and np.any(y):
                ratio = float(v @ y) / float(v @ v)
                if np.linalg.norm(y - ratio * v) <= 1e-6 * np.linalg.norm(y):
                    hint = ratio / pieces.s
            x0 = v
        cands.append(x0)
    else:
        guess = eigen_guess(problem, deadline)
        if guess is not None:
            hint = guess[0] / pieces.s
            cands += [guess[1], -guess[1]]
    C, F = pieces.comp_idx, pieces.free_idx
    best = None
    for c in cands:
        x = np.array(c, dtype=np.float64)
        x[C] = np.maximum(x[C], 0.0)
        if not np.any(x):
            continue
        x /= np.linalg.norm(x)
        lam = lam_from_x(pieces, x, hint)
        lam = float(np.clip(0.0 if lam is None else lam, *lam_bounds))
        w = pieces.w(lam, x)
        violation = residual_formula(w, 1.0, x, F, C)     # in the NLP's units: s = 1
        if best is None or violation < best[0]:
            best = (violation, lam, x)
    if best is None:
        x = np.zeros(n)
        x[C if C.size else F] = 1.0
        x /= np.linalg.norm(x)
        lam = lam_from_x(pieces, x)
        best = (None, float(np.clip(0.0 if lam is None else lam, *lam_bounds)), x)
    return best[1], best[2]

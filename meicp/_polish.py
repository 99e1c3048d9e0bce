"""Face polishing: from an approximate solution to one exact to working precision.

A solution with support S ⊆ C is an eigenpair of the face pencil (A_JJ, B_JJ), J = F ∪ S, with
x_S > 0 and w_{C∖S} ≥ 0. From an approximate (λ, x):
  1. guess S = {i ∈ C : x̂_i·s > ŵ_i}, s = ‖A‖₁ + |λ|‖B‖₁ (the larger of the two, in one unit);
  2. solve the face eigenproblem for the few eigenpairs nearest the input λ and take the nearest
     exact one (residual < EXACT) if there is one, else the nearest (dense LAPACK for small faces,
     shift-invert at λ for large ones: about the cost of one eigsh). Symmetric faces from
     FACE_KRYLOV_MIN unknowns take linalg.FaceEigensolver instead: the eigenpairs the iterate
     approximates, from Rayleigh–Ritz on the shift-invert Krylov space of x at a shift above the
     face's top (λ + |λ|: 0 for a stable body), one factorisation pattern for every face;
  3. if some x_S < 0, drop those indices; if some w_{C∖S} < 0, add them; repeat from 2.
For a multiple eigenvalue the projection of x onto its eigenspace is a candidate too (LAPACK's
basis of the eigenspace need not contain the nonnegative eigenvector x approximates).
The best pair found is kept if it lowers the residual. Finding the support is the hard part of
the MEiCP; once it is known, this costs one eigensolve.
"""
from __future__ import annotations

import time

import numpy as np

from ._deadline import Deadline, OutOfTime
from ._linalg import DENSE_MAX, FACE_KRYLOV_MIN, FaceEigensolver, eigpairs_near
from ._operators import stoppable
from ._problem import MEiCP, normalise, residual

#: a face eigenpair with a residual below this is taken as the solution
EXACT = 1e-13
#: relative size of a sign violation that changes the support
SIGN_TOL = 1e-14
#: eigenvalues within this of the nearest one (relative to ‖A‖₁/‖B‖₁ + |λ|) are its cluster
CLUSTER = 1e-8


def polish(problem: MEiCP, lam: float, x, *, max_rounds: int = 10, max_faces: int = 16,
           target: float = 1e-15, deadline: Deadline | None = None):
    """:func:`polish_pair`, under a time limit in a forked worker killed halfway through the
    slack of the promise when the problem is large (meicp._operators.stoppable): None when
    it was."""
    def run():
        return polish_pair(problem, lam, x, max_rounds=max_rounds, max_faces=max_faces,
                           target=target, deadline=deadline)
    try:
        return stoppable(run, deadline, "polish", problem.n, grace=True)
    except OutOfTime:
        return None


def polish_pair(problem: MEiCP, lam: float, x, *, max_rounds: int = 10, max_faces: int = 16,
                target: float = 1e-15, deadline: Deadline | None = None):
    """Polished (λ, x, info) if it lowers the residual of (λ, x), else None.

    The active-set rounds start from the support guess S = {x̂_i·s > ŵ_i}; when they do not end
    exact, they restart from the supports {x̂_i > t·max x̂_C} (t = 1e-3, 1e-6, 1e-9) and
    {ŵ_i < 1e-3·max ŵ_C}, read off the same iterate (on small faces only). At most ``max_faces``
    face eigensolves in all: a support that does not settle is left to a tighter iterate. With
    ``deadline`` (meicp._deadline) a face starts only before the end of the promise, and a sparse
    face's factorisation only when its predicted cost fits in what is left of the promise
    (meicp.factorize: the first one may not start either, and the pair then comes back
    unpolished)."""
    x = normalise(problem, x)
    best_res = residual(problem, lam, x)
    if not np.isfinite(best_res) or best_res <= target:
        return None
    C = problem.comp_idx
    w = problem.w(lam, x)
    scale = problem.norm_A + abs(lam) * problem.norm_B
    guesses = [C[x[C] * scale > w[C]]]
    if problem.n <= DENSE_MAX and C.size:
        xc, wc = x[C], w[C]
        guesses += [C[xc > t * xc.max()] for t in (1e-3, 1e-6, 1e-9)]
        guesses.append(C[wc < 1e-3 * max(wc.max(), 0.0)])
    best = None
    tried: set[bytes] = set()
    faces = None   # one FaceEigensolver for every large face of this polish
    if (problem.n >= FACE_KRYLOV_MIN and problem.is_sparse and problem.is_symmetric
            and problem.B_is_spd):
        faces = FaceEigensolver(problem.A, problem.B)
    for support in guesses:
        if support.tobytes() in tried:
            continue
        if len(tried) >= max_faces or not _fits(deadline, problem):
            break
        found = _active_set(problem, float(lam), x, support, scale,
                            min(max_rounds, max_faces - len(tried)), tried, deadline, faces)
        if found is not None and found[0] < best_res:
            best_res, best = found[0], found[1:]
        if best_res <= EXACT:
            break
    return best


def _fits(deadline, problem) -> bool:
    """Whether one more face may start: the promise has not passed (its factorisation is
    predicted where it is made, meicp._linalg)."""
    return deadline is None or deadline.hard_at is None or time.perf_counter() < deadline.hard_at


def _active_set(problem, lam0, x, support, scale, max_rounds, seen, deadline=None, faces=None):
    """Active-set rounds from one support guess: (residual, λ, x, info) of the best face pair."""
    symmetric = problem.is_symmetric and problem.B_is_spd
    C = problem.comp_idx
    best, best_res, stalled = None, np.inf, 0
    x_cur = x  # every face is solved near the input λ: no drift
    for rounds in range(1, max_rounds + 1):
        key = support.tobytes()
        if key in seen or not _fits(deadline, problem):
            break
        seen.add(key)
        if faces is not None:
            keep = problem.free.copy()
            keep[support] = True
            # the pairs x approximates, at a shift above the face's top (λ + |λ|)
            try:
                full = faces.pairs(keep, x_cur, lam0 + abs(lam0), deadline=deadline)
            except OutOfTime:          # its factorisation would not fit: the best so far
                break
        else:
            AJ, BJ, J = problem.face(support)
            if J.size == 0:
                break
            # the few face eigenpairs nearest λ: the nearest exact one if any (a wrong support or
            # a near-degenerate λ can put it second), else the nearest, to update the support from
            try:
                pairs = eigpairs_near(AJ, BJ, lam0, symmetric=symmetric, k=6, deadline=deadline)
            except OutOfTime:          # its factorisation would not fit: the best so far
                break
            full = []
            for lam_c, xJ in pairs + _cluster_projection(pairs, BJ, x_cur[J], problem):
                x_c = np.zeros(problem.n)
                x_c[J] = xJ
                full.append((lam_c, x_c))
        cands = []
        for lam_c, x_c in full:
            if support.size == 0 and x_c @ x_cur < 0:
                x_c = -x_c
            x_c = normalise(problem, x_c)
            cands.append((residual(problem, lam_c, x_c), lam_c, x_c))
        if not cands:
            break
        exact = [c for c in cands if c[0] <= EXACT]
        res, lam_new, x_new = exact[0] if exact else _closest(cands, problem)
        if res < best_res:
            best_res, best = res, (res, lam_new, x_new,
                                   dict(polish_rounds=rounds, support=int(support.size)))
            stalled = 0
        else:
            stalled += 1
            if stalled >= 3:  # three faces without progress: the support is not converging
                break
        if res <= EXACT:
            break
        w_new = problem.w(lam_new, x_new)
        # sign violations below SIGN_TOL do not move the support: on degenerate problems (x_i and
        # w_i both ~0) they are round-off, and chasing them makes the active set cycle
        negative = support[x_new[support] < -SIGN_TOL]
        rest = np.setdiff1d(C, support, assume_unique=True)
        violated = rest[w_new[rest] < -SIGN_TOL * scale]
        if negative.size == 0 and violated.size == 0:
            break
        support = np.union1d(np.setdiff1d(support, negative, assume_unique=True), violated)
        x_cur = x_new
    return best


def _closest(cands, problem):
    """Of the candidates (residual, λ, x), first the nearest λ, the one nearest to a solution
    (the smallest residual) among those in the first one's cluster (within CLUSTER·(‖A‖₁/‖B‖₁ +
    |λ|), as :func:`_cluster_projection` takes it). In a cluster tighter than the iterate's λ
    error (NEP_bfw782b's top eigenvalues agree to 1e-8) the nearest λ is an arbitrary member:
    the support read off it wandered (6 faces without an exact pair, where the smallest residual
    took 3). Outside the cluster the nearest stays: a smaller residual at another λ led the
    support off to another solution (RANDQEICP_0.10_100)."""
    lam1 = cands[0][1]
    tol = CLUSTER * (problem.norm_A / problem.norm_B + abs(lam1))
    return min((c for c in cands if abs(c[1] - lam1) <= tol), key=lambda c: c[0])


def _cluster_projection(pairs, BJ, xJ, problem):
    """For a multiple (or tightly clustered) eigenvalue nearest λ, the B-orthogonal projection of
    x onto its eigenspace: a basis returned by LAPACK need not contain the nonnegative vector
    that x approximates, but the projection of x does."""
    if len(pairs) < 2:
        return []
    lam1 = pairs[0][0]
    tol = CLUSTER * (problem.norm_A / problem.norm_B + abs(lam1))
    cluster = [v for lam_c, v in pairs if abs(lam_c - lam1) <= tol]
    if len(cluster) < 2:
        return []
    V = np.column_stack(cluster)
    BV = BJ @ V
    coef = np.linalg.lstsq(V.T @ BV, BV.T @ xJ, rcond=None)[0]
    x = V @ coef
    q = x @ (BJ @ x)
    if not q > 0:
        return []
    lam = float(np.mean([lam_c for lam_c, _ in pairs if abs(lam_c - lam1) <= tol]))
    return [(lam, x)]

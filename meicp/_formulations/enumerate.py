"""Exact enumeration: every support S ⊆ C, the eigenpairs of each face, the sign conditions.

A solution with support S (x_S > 0, x_{C∖S} = 0) is an eigenpair of (A_JJ, B_JJ), J = F ∪ S,
whose eigenvector is positive on S and whose w = λBx − Ax is nonnegative on C∖S. Visiting all
2^|C| faces finds every solution with simple eigenvalues on its face. Symmetric pencils with B
positive definite use LAPACK's eigh; others eig, real eigenvalues only — including those that
rounding splits into λ ± iε within their own error bound (a Jordan block: meicp._enclosure.
real_eigenpairs), each judged by the residual. :func:`exhaustive` also encloses every face's
eigenvalues (meicp._enclosure) and proves that no solution lies above a bound U: the answer is
then certified. See formulations/enumerate.md.
"""
from __future__ import annotations

import functools
import itertools
import time
from types import ModuleType

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

from .. import _compiled as compiled
from .._deadline import Deadline
from .._enclosure import enclose, real_eigenpairs
from .._errors import InputError
from .._linalg import dense
from .._problem import MEiCP, judge, normalise, residual_formula
from .._proofs import SUM_SLACK, gamma
from .._solution import Solution
from ..registry import AutoRule, Raw, register

MAX_C = 16
MAX_N = 1500
#: refuse when 2^|C| dense face eigensolves would cost more than this many flops (~10 s here)
MAX_FLOPS = 1e10
#: `auto` sends problems up to these sizes here (exact, and at this size as fast as any method)
AUTO_MAX_C, AUTO_MAX_N = 10, 60
#: load the compiled kernels for a search of this many faces (~1 s of the Python loop)
LOAD_FROM_FACES = 2048
#: work of the compiled faces between two looks at a limited clock (~10 ms)
CHUNK_FLOPS = 1e7


def _small(problem: MEiCP, quadratic: bool) -> str | None:
    nc = problem.comp_idx.size
    if nc <= AUTO_MAX_C and problem.n <= AUTO_MAX_N:
        return f"small (n = {problem.n}, |C| = {nc}): exact enumeration of the 2^{nc} faces"
    return None


def _last_resort(problem: MEiCP, quadratic: bool) -> str | None:
    if problem.comp_idx.size <= MAX_C:
        return "no other registered method takes this problem: exact enumeration"
    return None


def check(problem: MEiCP, max_flops: float = MAX_FLOPS) -> None:
    """InputError unless enumeration takes the problem within the ``max_flops`` budget."""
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
    check(problem, max_flops)
    return _unique(_faces(problem, accept, prove=False)[0])


def exhaustive(problem: MEiCP, accept: float = 1e-9, max_flops: float = MAX_FLOPS,
               deadline=None, prune: bool = False):
    """(solutions, U): every solution found face by face (as :func:`all_solutions`) and a
    proven U with no solution's λ above it (inf when a face could not be enclosed, or the
    ``deadline`` stopped the search). ``prune``: for a symmetric pencil through the compiled
    kernel, the subfaces of a face whose enclosure tops at most the best λ found are skipped
    (interlacing: none of their solutions lies above that top, which counts in U); the
    largest solution is still found, but not necessarily every smaller one.

    Every solution with support S is a real eigenpair of its face (A_JJ, B_JJ), J = F ∪ S,
    with x_S > 0 and w_{C∖S} >= 0. Each face's eigenvalues are enclosed rigorously
    (meicp._enclosure): an eigenvalue whose disc misses the real axis is not real; a simple real
    one is excluded when its eigenvector's enclosure proves a sign on S wrong or some w_j < 0
    outside; every other one (a solution, or a cluster whose eigenvectors are not enclosed)
    counts with the top of its enclosure."""
    check(problem, max_flops)
    pairs, U = _faces(problem, accept, prove=True, deadline=deadline, prune=prune)
    return _unique(pairs), U


def _faces(problem: MEiCP, accept: float, prove: bool, deadline=None,
           compiled_kernels: ModuleType | None | bool = True, prune: bool = False):
    """(solutions, bound) of every face: through meicp._kernels.enumerate_faces when the
    compiled kernels are loaded (``compiled_kernels`` True: whichever meicp._compiled gives,
    loading them once 2^|C| reaches LOAD_FROM_FACES; None or False: the Python loop of
    :func:`_python_faces`, the reference the kernel follows step for step). ``prune`` (with
    ``prove``, a symmetric pencil, the kernel): skip the subfaces of a face whose proven top is
    at most the best λ found, by interlacing (formulations/enumerate.md, Pruning): the largest
    solution and a proven bound, not every solution."""
    K = _kernels(problem) if compiled_kernels is True else compiled_kernels or None
    if K is not None:
        got = _compiled_faces(K, problem, accept, prove, deadline, prune and prove)
        if got is not None:
            return got
    return _python_faces(problem, accept, prove, deadline)


def _kernels(problem: MEiCP) -> ModuleType | None:
    """The compiled kernels when loaded, or when this search is long enough to pay for loading
    them (meicp._compiled's rule: numba's import and cache load cost ~1-2 s)."""
    K = compiled.kernels()
    if K is None and 2 ** problem.comp_idx.size >= LOAD_FROM_FACES:
        K = compiled.load(wait=False)
    return K


@functools.lru_cache(maxsize=None)
def _face_masks(nc: int) -> np.ndarray:
    """Every support as a bit mask over the positions in C (bit i: C[i] in S), in the order of
    :func:`_python_faces`: by size, then lexicographically."""
    return np.array([sum(1 << i for i in subset) for size in range(nc + 1)
                     for subset in itertools.combinations(range(nc), size)], dtype=np.int64)


def _compiled_faces(K: ModuleType, problem: MEiCP, accept: float, prove: bool, deadline,
                    prune: bool = False):
    """:func:`_python_faces` through the kernel, in chunks of about CHUNK_FLOPS between two
    looks at the ``deadline``; None when LAPACK failed on a face (the Python path then raises
    as it does). ``prune``: the faces largest first, their subfaces skipped where interlacing
    allows (:func:`_faces`)."""
    A = np.ascontiguousarray(dense(problem.A))
    B = np.ascontiguousarray(dense(problem.B))
    F = problem.free_idx.astype(np.int64)
    C = problem.comp_idx.astype(np.int64)
    symmetric = bool(problem.is_symmetric and problem.B_is_spd)
    prune = prune and symmetric
    masks = _face_masks(C.size)[::-1].copy() if prune else _face_masks(C.size)
    covered = np.zeros(masks.size if prune else 0, dtype=np.bool_)
    best = np.array([-np.inf])
    limited = deadline is not None and deadline.limited
    chunk = max(1, int(CHUNK_FLOPS / (10.0 * problem.n ** 3))) if limited else masks.size
    out: list[tuple[float, np.ndarray]] = []
    bound = -np.inf
    for start in range(0, masks.size, chunk):
        if deadline is not None and deadline.expired():
            return out, np.inf
        face_bound, lams, X, ok = K.enumerate_faces(
            K.lapack_addresses(), A, B, F, C, masks[start:start + chunk], symmetric, prove,
            float(accept), float(problem.norm_A), float(problem.norm_B), covered, best)
        if not ok:
            return None
        bound = max(bound, face_bound)
        out += [(float(lam), normalise(problem, X[:, k])) for k, lam in enumerate(lams)]
    return out, bound


def _python_faces(problem: MEiCP, accept: float, prove: bool, deadline=None):
    A, B = dense(problem.A), dense(problem.B)
    n = problem.n
    F, C = problem.free_idx, problem.comp_idx
    symmetric = problem.is_symmetric and problem.B_is_spd
    norm_A, norm_B = problem.norm_A, problem.norm_B
    out: list[tuple[float, np.ndarray]] = []
    bound = -np.inf
    for size in range(C.size + 1):
        for subset in itertools.combinations(C.tolist(), size):
            if deadline is not None and deadline.expired():
                return out, np.inf
            S = np.array(subset, dtype=np.int64)
            J = np.union1d(F, S)
            if J.size == 0:
                continue
            AJ, BJ = A[np.ix_(J, J)], B[np.ix_(J, J)]
            enc = enclose(AJ, BJ, symmetric) if (prove or not symmetric) else None
            if prove and enc is not None:
                bound = max(bound, _face_bound(A, B, J, S, C, enc))
            if symmetric:
                vals, vecs = sla.eigh(AJ, BJ)
            else:
                assert enc is not None
                vals, vecs = real_eigenpairs(AJ, BJ, enc.values, enc.vectors,
                                             enc.radius if enc.ok else None)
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
    return out, bound


def _face_bound(A, B, J, S, C, enc) -> float:
    """The largest λ a solution with support S could have on the face J (proven; −inf when the
    face holds none, inf when it could not be enclosed): module docstring of exhaustive()."""
    if not enc.ok:
        return np.inf
    bound, real, V, E, lam, r = _real_discs(enc)
    if real.size == 0:
        return bound
    O = np.setdiff1d(C, S)                    # cone dofs outside the support: w_O >= 0
    W = Werr = None
    if O.size:
        BO, AO = B[np.ix_(O, J)], A[np.ix_(O, J)]
        W = (BO @ V) * lam - AO @ V           # ŵ_O of each computed pair
        absV, absB, absA = np.abs(V), np.abs(BO), np.abs(AO)
        g = gamma(2 * J.size + 8)
        Werr = (r * (absB @ (absV + E)) + np.abs(lam) * (absB @ E) + absA @ E
                + g * (np.abs(lam) * (absB @ absV) + absA @ absV)) * SUM_SLACK ** 2
    kept = ~_excluded(V, E, np.searchsorted(J, S), W, Werr)
    return max(bound, float((lam[kept] + r[kept]).max(initial=-np.inf)))


def _real_discs(enc):
    """(bound of the clusters that may hold real eigenvalues, indices of the simple real ones,
    their vectors, vector radii, centres and radii)."""
    top = enc.component_top()
    clusters = enc.component_meets_axis() & ~enc.real
    bound = float(top[clusters].max(initial=-np.inf))
    real = np.flatnonzero(enc.real)
    return (bound, real, enc.vectors[:, real].real, enc.vector_radius[:, real],
            enc.values[real].real, enc.radius[real])


def _excluded(V, E, pos_S, W, Werr) -> np.ndarray:
    """Per column: the exact eigenvector x ∈ V ± E (entrywise) is proven no solution of the
    face with support at positions ``pos_S``: both signs on S, or, with x_S > 0 (x times its
    sign), some w_O < 0, w ∈ W ± Werr (None: no cone dofs outside S); with S empty, w_O of
    both signs (neither x nor −x has w_O >= 0)."""
    out = np.zeros(V.shape[1], dtype=bool)
    sign = np.ones(V.shape[1])
    if pos_S.size:
        lo, hi = V[pos_S] - E[pos_S], V[pos_S] + E[pos_S]
        pos, neg = (lo > 0).any(axis=0), (hi < 0).any(axis=0)
        out |= pos & neg
        sign = np.where(pos, 1.0, np.where(neg, -1.0, 0.0))
    if W is not None:
        below, above = (W + Werr < 0).any(axis=0), (W - Werr > 0).any(axis=0)
        if pos_S.size:
            out |= ((sign > 0) & below) | ((sign < 0) & above)
        else:
            out |= below & above
    return out


def exhaustive_quadratic(quadratic, deadline=None) -> float:
    """A proven U with no solution of the QuadraticMEiCP above it (inf when a face could not be
    enclosed): every solution with support S is a real eigenpair of its face's quadratic
    (λ²M_JJ + λC_JJ + K_JJ)v = 0, J = F ∪ S, with v_S > 0 and w_O = (λ²M + λC + K)_OJ·v_J >= 0 on
    the cone dofs O outside S. Each face is enclosed through its companion pencil
    ([[−C, −K], [I, 0]], [[M, 0], [0, I]]) in z = (λv, v) (nonsingular while M_JJ is), whose
    second block is v; the linearized MEiCP's own faces keep the velocities of the dofs off the
    face free, a singular B."""
    M, Cq, K = (dense(X) for X in (quadratic.M, quadratic.C, quadratic.K))
    F, C = quadratic.free_idx, quadratic.comp_idx
    bound = -np.inf
    for size in range(C.size + 1):
        for subset in itertools.combinations(C.tolist(), size):
            if deadline is not None and deadline.expired():
                return np.inf
            S = np.array(subset, dtype=np.int64)
            J = np.union1d(F, S)
            m = J.size
            if m == 0:
                continue
            MJ, CJ, KJ = (X[np.ix_(J, J)] for X in (M, Cq, K))
            I, Z = np.eye(m), np.zeros((m, m))
            enc = enclose(np.block([[-CJ, -KJ], [I, Z]]), np.block([[MJ, Z], [Z, I]]))
            if not enc.ok:
                return np.inf
            face, real, Vz, Ez, lam, r = _real_discs(enc)
            bound = max(bound, face)
            if real.size == 0:
                continue
            V, E = Vz[m:], Ez[m:]
            O = np.setdiff1d(C, S)
            W = Werr = None
            if O.size:
                MO, CO, KO = (X[np.ix_(O, J)] for X in (M, Cq, K))
                W = (MO @ V) * lam ** 2 + (CO @ V) * lam + KO @ V
                absV, aM, aC, aK = np.abs(V), np.abs(MO), np.abs(CO), np.abs(KO)
                l2 = (np.abs(lam) + r) ** 2
                g = gamma(2 * m + 10)
                Werr = ((r * (2 * np.abs(lam) + r)) * (aM @ (absV + E)) + r * (aC @ (absV + E))
                        + l2 * (aM @ E) + (np.abs(lam) + r) * (aC @ E) + aK @ E
                        + g * (lam ** 2 * (aM @ absV) + np.abs(lam) * (aC @ absV) + aK @ absV)
                        ) * SUM_SLACK ** 2
            kept = ~_excluded(V, E, np.searchsorted(J, S), W, Werr)
            bound = max(bound, float((lam[kept] + r[kept]).max(initial=-np.inf)))
    return bound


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


@register("enumerate", check=check,
          domain="any A, B (symmetric: eigh; else eig, real λ); |C| <= 16",
          cost="2^|C| dense face eigensolves, O(2^|C|·n³)",
          accuracy="exact to round-off (residual ~1e-16); the answer proven the largest when "
                   "every face's eigenvalues are enclosed",
          uses_start=False, time_limit=True,
          # small problems first (before any iterative method); the last resort otherwise
          auto=(AutoRule(20, _small), AutoRule(70, _last_resort)))
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False):
    clock = Deadline.of(time_limit)
    sols, bound = exhaustive(problem, deadline=clock, prune=True)
    stopped = clock.expired()
    extras = dict(solutions=len(sols), proven_bound=bound)
    if not sols:
        if stopped:
            return Raw(np.nan, np.zeros(problem.n), 0, "stopped at the time limit before any "
                       "solution was found", status="time_limit", extras=extras)
        return Raw(np.nan, np.zeros(problem.n), 2 ** problem.comp_idx.size,
                   "no solution on any face: this MEiCP has none", status="no_solution",
                   extras=extras)
    lam, x = sols[-1]
    proof = (f"; no solution above {bound:.12g} (every face enclosed, or bounded through a "
             "larger one by interlacing)") if np.isfinite(bound) else ""
    if stopped:
        return Raw(lam, x, 0, f"largest of {len(sols)} solutions on the faces visited before "
                   "the time limit", status="time_limit", extras=extras)
    return Raw(lam, x, 2 ** problem.comp_idx.size,
               f"the largest solution over 2^{problem.comp_idx.size} faces{proof}",
               extras=extras)


def spectrum(problem: MEiCP, tol: float = 1e-9) -> list[Solution]:
    """Every solution, by exact enumeration of the faces.

    Parameters
    ----------
    problem : MEiCP
        With |C| small enough to visit its 2^|C| faces (the ``enumerate`` method's limits).
    tol : float
        The residual each returned solution reaches.

    Returns
    -------
    list of Solution
        Sorted by λ, ascending.
    """
    t = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):  # many small dense eigensolves
        pairs = all_solutions(problem)
    elapsed = time.perf_counter() - t
    sols = [judge(problem, lam, x, tol=tol, method="enumerate", time=elapsed,
                  message="exact face enumeration") for lam, x in pairs]
    return sorted(sols, key=lambda s: s.lam)

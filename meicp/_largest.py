"""largest(problem): the largest λ, with a proven upper bound and, when they meet, a certificate.

    sol = meicp.largest(problem)
    sol.lam, sol.upper_bound, sol.certified

The returned pair is a solution like any other, judged by the one residual. ``upper_bound`` is
proven (meicp._bounds: every bound is a Cholesky factorisation that survives rounding): no
solution has λ above it. ``certified`` means success and λ ≥ upper_bound − δ with
δ = tol·(‖A‖₁/‖B‖₁ + |λ|), the eigenvalue-scale tolerance of the residual (``certify_gap``).

How (formulations/largest.md, measured there):
1. candidates: solve() with its default start set plus a few random starts;
2. the unconstrained bound λ_max(A_s, B_s) (symmetric parts; B_s positive definite);
3. every face enclosed (|C| <= 16 within enumerate's budget): each face's eigenvalues enclosed
   rigorously (meicp._enclosure), each real one above the answer excluded by the signs of its
   enclosed eigenvector, a proof for symmetric and nonsymmetric pencils alike (quadratic
   problems: their faces through the companion pencil);
4. the DNN relaxation (n <= meicp._dnn.COARSE_MAX_N; certifying up to DNN_MAX_N), its multiplier
   made complementary to the best candidate: when the relaxation is tight the bound is λ to
   round-off;
5. branch and bound over the faces x_Z = 0 (|C| <= BNB_MAX_C): a face's top eigenvalue bounds
   every solution on it and on its subfaces (interlacing), a face whose top eigenvector lies in
   the cone is closed, the rest branch into their subfaces (the enumerative method of Júdice,
   Sherali, Ribeiro), a face's relative interior dropped only when it is proven to hold no top
   eigenvector (meicp._proofs);
6. quadratic problems: the bound of bounds.quadratic_bound, and when M_s and −K_s are positive
   definite the bounds of the 2n reduction (meicp._reduction) for the positive λ;
7. symmetric problems whose DNN relaxation is seen not to be tight (n <= DNN_MAX_N): the cone
   split on the best solution's zero set, each part proven (meicp._zero_set).
Nonsymmetric problems get the bounds of their symmetric parts, branch and bound included (valid:
λ = xᵀA_s x / xᵀB_s x at every solution), and step 3, which certifies them.

Under a time limit every bound runs on the caller's clock: a stage predicted not to fit (an
eigensolve, a Cholesky proof, the DNN's set-up) is not started and its bound is skipped, with a
note saying so (:func:`in_time`); a bound is never weakened to fit.

Over 400 lines: one room, the order of the bounds above and the search over faces that ends it;
each step is a short function, and the steps share the best solution and the clock.
"""
from __future__ import annotations

import heapq
import logging
import math
import time
from dataclasses import replace

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

from . import _bounds as bounds
from . import _dnn as dnn_bounds
from . import _proofs as proofs
from . import _reduction as reduction
from . import _zero_set as zero_set
from ._bounds import certify_gap
from ._deadline import Deadline, OutOfTime
from ._errors import InputError, MEiCPError, SolverError
from ._formulations import enumerate as enumeration
from ._linalg import dense
from ._problem import MEiCP, QuadraticMEiCP, judge
from ._solution import Solution
from ._solve import solve

log = logging.getLogger("meicp")

#: branch and bound over faces up to this many complementarity dofs, dense faces up to BNB_MAX_N
BNB_MAX_C = 40
BNB_MAX_C_NONSYMMETRIC = 12
BNB_MAX_N = 2000
MAX_NODES = 20_000
#: what a numerical back-end raises on input it cannot take (NaN or inf reached from a badly
#: scaled problem, a factorisation that fails): the bound it was computing is skipped
NUMERICAL_FAILURES = (ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError)


def guarded(compute, default, what: str):
    """compute(), or ``default`` when a numerical back-end fails inside it (NUMERICAL_FAILURES,
    logged): a bound that cannot be computed is skipped and the search goes on."""
    try:
        return compute()
    except MEiCPError:
        raise
    except NUMERICAL_FAILURES as exc:
        log.info("largest: the %s was skipped: %s: %s", what, type(exc).__name__, exc)
        return default


def check_call(name: str, problem: object, time_limit: object) -> None:
    """InputError unless ``problem`` is an MEiCP or QuadraticMEiCP and ``time_limit`` positive
    seconds, a Deadline or None: what largest() and stability() check before any work."""
    if not isinstance(problem, MEiCP | QuadraticMEiCP):
        raise InputError(f"{name} takes an MEiCP or a QuadraticMEiCP, got "
                         f"{type(problem).__name__}.")
    if (time_limit is not None and not isinstance(time_limit, Deadline)
            and not (isinstance(time_limit, int | float) and time_limit > 0)):
        raise InputError(f"time_limit must be positive seconds, a Deadline or None, got "
                         f"{time_limit!r}.")


def in_time(compute, default, what: str, notes: list[str]):
    """compute(), or ``default`` (with a note saying why) when a stage of it does not fit in
    the time limit (OutOfTime, raised before that stage starts): the bound is skipped, never
    weakened."""
    try:
        return compute()
    except OutOfTime as exc:
        log.info("largest: the %s was skipped: %s", what, exc)
        notes.append(f"{what} skipped: {exc}")
        return default


def largest(problem: MEiCP | QuadraticMEiCP, *, time_limit: float | Deadline | None = None,
            tol: float = 1e-10, starts: int = 4, seed: int = 0, dnn: bool = True,
            branch: bool = True, max_nodes: int = MAX_NODES, verbose: bool = False,
            blas_threads: int | None = 1) -> Solution:
    """The largest λ found, with ``upper_bound`` (proven) and ``certified``.

    Parameters
    ----------
    problem : MEiCP or QuadraticMEiCP
    time_limit : float or Deadline, optional
        Seconds, or a ``meicp.Deadline`` shared with a caller (nested calls share one clock):
        the solve, the eigen bound (skipped when its eigensolve cannot fit), the DNN step (SCS
        gets the seconds left: an inaccurate multiplier still gives a proven bound, or none) and
        the branch and bound all run on it, so that largest() ends within max(1.5·T, T + 1 s)
        like solve(); the bound then reported is the one proven so far.
    tol : float
        The residual's tolerance; certified means λ >= upper_bound − tol·(‖A‖₁/‖B‖₁ + |λ|).
    starts, seed : int
        Random starts after the default start set, and their seed.
    dnn, branch : bool
        Switch the DNN bound, and the searches over faces (branch and bound, every face
        enclosed), off.
    max_nodes : int
        Faces visited by the branch and bound at most.
    verbose : bool
        Log each better λ the branch and bound finds.
    blas_threads : int or None
        BLAS threads while it runs (None: leave them).

    Returns
    -------
    Solution
        Judged by the one residual, with ``upper_bound`` (proven: no solution has λ above it)
        and ``certified``; ``extras["bounds"]`` says which bounds were proven.

    Raises
    ------
    InputError
        Not an MEiCP or QuadraticMEiCP, or a time_limit that is not positive.
    MEiCPError
        Every failure inside is one: a bound whose back-end fails is skipped, and anything
        else raises SolverError.
    """
    check_call("largest()", problem, time_limit)
    # one BLAS thread, as in solve(): dense eigensolves and Cholesky factorisations of a few
    # hundred unknowns ran 10–100× slower with OpenBLAS threads on this shared machine
    try:
        with threadpool_limits(limits=blas_threads, user_api="blas"):
            return _largest(problem, time_limit, tol, starts, seed, dnn, branch, max_nodes,
                            verbose)
    except MEiCPError:
        raise
    except Exception as exc:  # noqa: BLE001  (the error family is the promise: say what failed)
        raise SolverError(f"largest() failed inside: {type(exc).__name__}: {exc}") from exc


def _largest(problem, time_limit, tol, starts, seed, dnn, branch, max_nodes, verbose):
    deadline = Deadline.of(time_limit)
    t0 = time.perf_counter()
    quadratic = problem if isinstance(problem, QuadraticMEiCP) else problem.quadratic
    linear = quadratic.linearized() if quadratic is not None else problem
    best = solve(problem, tol=tol, starts=starts, seed=seed, time_limit=deadline)
    notes = []
    if quadratic is not None:
        U = _quadratic_bounds(quadratic, best, tol, notes, dnn, branch, max_nodes, deadline,
                              verbose)
    else:
        U, best = _linear_bounds(linear, best, tol, notes, dnn, branch, max_nodes, deadline,
                                 verbose)
    certified = best.success and bounds.reaches(linear, best.lam, U, tol)
    gap = U - best.lam if best.success else math.nan
    message = (f"{best.message}; largest: upper bound {U:.12g} "
               f"({', '.join(notes) or 'none proven'}), "
               f"{'certified' if certified else f'gap {gap:.3g}, not certified'}")
    return replace(best, upper_bound=U, certified=certified, time=time.perf_counter() - t0,
                   message=message, extras={**best.extras, "bounds": notes})


# -- MEiCP(A, B) ---------------------------------------------------------------------------
def _linear_bounds(problem: MEiCP, best: Solution, tol, notes, dnn, branch, max_nodes, deadline,
                   verbose):
    faces_proof = best.extras.get("proven_bound") is not None   # enumerate's: every face enclosed
    if (best.success and best.certified and math.isfinite(best.upper_bound)
            and (branch or not faces_proof)):
        # solve() proved it already (λ is the proven top eigenvalue, or every face enclosed):
        # the same proof again would cost a second eigensolve and Cholesky
        notes.append(f"solve()'s certificate {best.upper_bound:.12g}")
        return best.upper_bound, best
    if deadline.expired():
        notes.append("no bound: the time limit had passed")
        return math.inf, best
    P = in_time(lambda: guarded(lambda: bounds.pencil(problem, deadline), None, "pencil"),
                False, "proof that B_s is positive definite", notes)
    if P is None:
        notes.append("B_s not proven positive definite: no Rayleigh bound")
    if not P:
        return math.inf, best
    lam = best.lam if best.success else -math.inf
    U = in_time(lambda: guarded(lambda: bounds.eigen_bound(
        P, certify_gap(problem, lam, tol) if best.success else None, deadline), math.inf,
        "eigen bound"), None, "eigen bound", notes)
    if U is None:
        return math.inf, best
    notes.append(f"eigen {U:.12g}")

    def done(U):
        return best.success and bounds.reaches(problem, lam, U, tol)
    if done(U):
        return U, best
    # every face, each eigenvalue enclosed: a proof for any pencil, symmetric or not, while
    # 2^|C| dense face eigensolves fit in enumerate's budget (meicp._formulations.enumerate)
    if branch and exhaustive_fits(problem) and not deadline.expired():
        Ue, best = _exhaustive(problem, best, tol, deadline)
        lam = best.lam if best.success else -math.inf
        notes.append(f"every face enclosed {Ue:.12g}")
        U = min(U, Ue)
        if done(U):
            return U, best
    # the DNN relaxation, two ways: over the whole n×n cone (its multiplier fitted to the best
    # solution), and at a fixed U = λ + δ/2 on the Schur complement of the free dofs (|C|×|C|);
    # the smaller SDP first (formulations/largest.md §4 measures both)
    nc, nf = problem.comp_idx.size, problem.free_idx.size
    ways = []
    root: dict = {}         # the full DNN's info: its maximiser ranks the zero set's indices
    branching = bool(dnn and zero_set.applies(problem) and P.n <= dnn_bounds.DNN_MAX_N
                     and best.success and zero_set.can_branch(P, best.x))
    if dnn and P.n <= dnn_bounds.COARSE_MAX_N and nc >= 2:
        ways.append("full")
    if dnn and best.success and 2 <= nc <= dnn_bounds.DNN_MAX_C:
        ways.insert(0 if nf >= nc else len(ways), "schur")
    for way in ways:
        if deadline.expired() or root.get("not_tight"):     # the same relaxation: not tight
            break
        if way == "full":
            Ud, root, best = in_time(lambda: guarded(
                lambda: _full_dnn(problem, P, best, tol, deadline, branching),
                (math.inf, dict(dnn="failed inside"), best), "DNN bound"),
                (math.inf, dict(dnn="not started"), best), "DNN bound", notes)
            lam = best.lam if best.success else -math.inf
            notes.append(f"DNN {Ud:.12g} ({root.get('dnn')})")
        else:
            Ud, info = in_time(lambda: guarded(lambda: dnn_bounds.schur_dnn_bound(
                P, lam, best.x, certify_gap(problem, lam, tol), deadline=deadline),
                (math.inf, dict(dnn="failed inside")), "DNN bound on the Schur complement"),
                (math.inf, dict(dnn="not started")), "DNN bound on the Schur complement", notes)
            notes.append(f"DNN at a fixed U on the Schur complement {Ud:.12g} ({info.get('dnn')})")
        U = min(U, Ud)
        if done(U):
            return U, best
    # nonsymmetric: a bound only (the maximum of the symmetric part's Rayleigh quotient is rarely a
    # solution), so only while the faces are few
    max_c = BNB_MAX_C if (problem.is_symmetric and problem.B_is_spd) else BNB_MAX_C_NONSYMMETRIC
    if branch and nc <= max_c and problem.n <= BNB_MAX_N and not deadline.expired():
        Ub, best, stats = guarded(
            lambda: _branch_and_bound(problem, P, best, tol, max_nodes, deadline, verbose),
            (math.inf, best, dict(faces=0, complete=False, unproven=0)), "branch and bound")
        early = "" if stats["complete"] else ", stopped early"
        unproven = f", {stats['unproven']} exclusions unproven" if stats["unproven"] else ""
        notes.append(f"branch and bound {Ub:.12g} ({stats['faces']} faces{early}{unproven})")
        U = min(U, Ub)
    # the relaxation not tight at λ: branch on the solution's zero set (meicp._zero_set)
    if (branching and root.get("not_tight") and best.success and not done(U)
            and not deadline.expired()):
        Uz, found = guarded(lambda: zero_set.zero_set_bound(
            problem, P, lam, best.x, certify_gap(problem, lam, tol), U,
            root.get("maximiser_diagonal"), deadline), (U, None), "zero-set branching")
        if found is not None:
            notes.append(zero_set.describe(Uz, found))
            U = min(U, Uz)
    return U, best


def exhaustive_fits(problem: MEiCP) -> bool:
    """Whether the exhaustive proof (every face enclosed) fits enumerate's work budget."""
    try:
        enumeration.check(problem)
    except InputError:
        return False
    return True


def _exhaustive(problem: MEiCP, best: Solution, tol, deadline):
    """(U, best): the bound of every face enclosed (meicp._formulations.enumerate.exhaustive)
    and the best of its solutions and ``best`` (its pairs are judged by the residual here); an
    answer of the enumerate method itself carries that bound already."""
    proven = best.extras.get("proven_bound")      # the enumeration that found it proved it
    if proven is not None and best.status != "time_limit":
        return float(proven), best
    pairs, U = guarded(lambda: enumeration.exhaustive(problem, deadline=deadline),
                       ([], math.inf), "exhaustive proof")
    for lam, x in reversed(pairs):
        if best.success and lam <= best.lam:
            break
        sol = judge(problem, lam, x, tol=tol, method="enumerate")
        if sol.success:
            best = sol
            break
    return U, best


def _full_dnn(problem, P, best, tol, deadline, give_up=False):
    """The DNN bound over the whole cone; the relaxation's maximiser also serves as a start.
    ``give_up``: stop once it is seen not to be tight (a branching stage follows)."""
    lam = best.lam if best.success else -math.inf
    at_hand = (lam, best.x) if best.success else (None, None)
    Ud, info = dnn_bounds.dnn_bound(P, *at_hand, target=certify_gap(problem, lam, tol)
                                    if best.success else None, deadline=deadline,
                                    give_up=give_up)
    start = info.get("start")
    if start is not None and problem.is_symmetric and Ud > lam + certify_gap(problem, lam, tol):
        # the relaxation's maximiser as a start (both signs): when it is rank one, its
        # eigenvector is the largest solution's, and the bound fits that solution exactly
        for x0 in (start, -start):
            if np.any(problem.project(x0)) and not deadline.expired():
                sol = solve(problem, tol=tol, x0=x0, time_limit=deadline)
                if sol.success and sol.lam > lam:
                    best, lam = sol, sol.lam
        if best.success:
            Ud = min(Ud, in_time(lambda: dnn_bounds.dnn_bound(
                P, lam, best.x, multiplier=info["multiplier"], deadline=deadline)[0], math.inf,
                "DNN bound refitted to a better solution", []))
    return Ud, info, best


def _face_top(P: bounds.Pencil, zero: np.ndarray):
    """The face x_zero = 0: its top two eigenvalues, top eigenvector (embedded in ℝⁿ, pencil
    coordinates), the face pencil (dense) and its proven bound."""
    F = bounds.face_pencil(P, zero)
    keep = np.setdiff1d(np.arange(P.n), zero)
    if keep.size == 0:
        return -math.inf, -math.inf, np.zeros(P.n), None, -math.inf
    A, B = dense(F.A), dense(F.B)
    k = min(2, F.n)
    lams, vecs = sla.eigh(A, B, subset_by_index=[F.n - k, F.n - 1])
    lam, second, vec = float(lams[-1]), (float(lams[0]) if k == 2 else -math.inf), vecs[:, -1]
    y = np.zeros(P.n)
    y[keep] = vec
    Fd = bounds.Pencil(A, B, F.comp_idx, F.n, F.d, F.norm_A, F.norm_B, F.hints)
    return lam, second, y, Fd, bounds.proven_bound(Fd, lam)


def _branch_and_bound(problem: MEiCP, P, best: Solution, tol, max_nodes, deadline, verbose):
    """Best-first over faces Z ⊆ C (y_Z = 0), each subset once (children add indices later in a
    fixed order). The maximum of the Rayleigh quotient over the cone is attained at the top
    eigenvector of the face of its support (formulations/largest.md §2): a face is closed when
    its top eigenvector lies in the cone, pruned when its proven bound is within the gap of the
    best λ, and branched otherwise; branching drops the face's relative interior only when
    proofs.top_eigenvector_has_both_signs proves that no top eigenvector lies there, else the
    face's bound stays in the result. Returns (proven bound, best solution, stats)."""
    C = problem.comp_idx
    symmetric = problem.is_symmetric and problem.B_is_spd
    P.min_eig_B()                # once: every face's B has λ_min at least this (interlacing)
    # indices that vanish in the best candidate first: they are the likely zero set
    order = C[np.argsort(best.x[C] > 0, kind="stable")] if best.success else C
    lam_best = best.lam if best.success else -math.inf
    settled = -math.inf          # the largest bound of a face pruned, closed or not excluded
    # (−parent bound, tie, positions in `order` of Z)
    heap: list[tuple[float, int, tuple[int, ...]]] = [(-math.inf, 0, ())]
    tie = nodes = unproven = 0
    while heap:
        if nodes >= max_nodes or deadline.expired():
            break
        neg_parent, _, zpos = heapq.heappop(heap)
        if -neg_parent <= lam_best + certify_gap(problem, lam_best, tol) and nodes:
            settled = max(settled, -neg_parent)
            continue
        zero = np.sort(order[list(zpos)])
        lam_f, second, y, F, U_f = _face_top(P, zero)
        nodes += 1
        gap = certify_gap(problem, max(lam_best, lam_f), tol)
        if U_f <= lam_best + gap or F is None:
            settled = max(settled, U_f)
            continue
        yc = y[C]
        if yc.sum() < 0:
            y, yc = -y, -yc
        rest = np.setdiff1d(C, zero)
        if np.all(y[rest] >= -1e-14 * np.abs(y).max()):
            # closed: the face and its subfaces are bounded by U_f (interlacing), whether or not
            # y lies in the cone exactly. A solution at least as large: y itself, or spg from it
            settled = max(settled, U_f)
            x = problem.project(P.to_problem(y))
            if not symmetric or not np.any(x):
                continue
            sol = judge(problem, lam_f, x, tol=tol, method="branch and bound")
            if not sol.success:
                sol = solve(problem, method="spg", tol=tol, x0=x, time_limit=deadline)
            if sol.success and sol.lam > lam_best:
                best, lam_best = sol, sol.lam
                if verbose:
                    log.info("largest: face %d: λ = %.12g", nodes, lam_best)
            continue
        keep = np.setdiff1d(np.arange(P.n), zero)
        rest_local = np.searchsorted(keep, rest)
        if not proofs.top_eigenvector_has_both_signs(F.A, F.B, lam_f, y[keep], second, rest_local,
                                                     F.min_eig_B(), F.norm_A / F.norm_B):
            settled = max(settled, U_f)     # the relative interior is not excluded: keep its bound
            unproven += 1
        last = zpos[-1] if zpos else -1
        for k in range(last + 1, order.size):
            tie += 1
            heapq.heappush(heap, (-U_f, tie, zpos + (k,)))
    open_bound = max((-h[0] for h in heap), default=-math.inf)
    U = max(settled, open_bound, lam_best)
    return U, best, dict(faces=nodes, complete=not heap, unproven=unproven)


# -- quadratic problems ---------------------------------------------------------------------
def _quadratic_bounds(quadratic: QuadraticMEiCP, best: Solution, tol, notes, dnn, branch, max_nodes,
                      deadline, verbose):
    U = in_time(lambda: guarded(lambda: bounds.quadratic_bound(quadratic, deadline=deadline),
                                math.inf, "quadratic bound"), math.inf, "quadratic bound", notes)
    notes.append(f"quadratic {U:.12g}")
    linear = quadratic.linearized()
    if best.success and bounds.reaches(linear, best.lam, U, tol):
        return U
    # every face of the quadratic, each enclosed through its companion pencil
    if branch and exhaustive_fits(linear) and not deadline.expired():
        Ue = guarded(lambda: enumeration.exhaustive_quadratic(quadratic, deadline=deadline),
                     math.inf, "exhaustive proof")
        notes.append(f"every face enclosed {Ue:.12g}")
        U = min(U, Ue)
        if best.success and bounds.reaches(linear, best.lam, U, tol):
            return U
    if deadline.expired():
        return U
    # every solution with λ > 0 solves the 2n reduction (no symmetry needed, meicp._reduction): its
    # bounds (all of the linear ones) hold for them, and the others lie at or below 0
    red = reduction.symmetric_reduction(quadratic)
    if best.success and best.lam > 0:
        z = reduction.to_reduction(quadratic, best.lam, best.x)
        red_best = judge(red, best.lam, z, tol=tol, method=best.method)
        # the reduction's gap no wider than the quadratic's, so that its bound certifies here too
        ratio = certify_gap(linear, best.lam, 1.0) / certify_gap(red, best.lam, 1.0)
        red_tol = tol * min(1.0, ratio)
    else:
        red_best = judge(red, math.nan, np.ones(red.n), tol=tol, method="none")
        red_tol = tol
    red_notes: list[str] = []
    Ur, _ = _linear_bounds(red, red_best, red_tol, red_notes, dnn, branch, max_nodes, deadline,
                           verbose)
    notes.append(f"reduction {Ur:.12g} ({', '.join(red_notes)})")
    return min(U, max(Ur, 0.0))

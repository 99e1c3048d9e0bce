"""The lean path of solve() for small problems: the same answer without the machinery.

At a few dozen unknowns a solve's arithmetic takes microseconds and its Python path around it
milliseconds (the issue's table: 8–18 ms against a 0.06–0.6 ms dense eigh at n = 5…50). For the
methods listed in ``LEAN`` (keyed by their ``run``), a call that fits the lean path is answered
here with the same steps as meicp._solve and meicp._stages, in fewer and cheaper calls:

- spg (symmetric A, B positive definite, dense with n ≤ SMALL_N or sparse with n ≤
  SPARSE_MIN, where the ordinary path's eigensolves are dense LAPACK too): the default start
  set, every start's run, polish and judgement in one compiled call (meicp._kernels.spg_solve,
  decision for decision as the numpy code), then the cheap certificate as in
  meicp._solve._final. It needs the compiled kernels (meicp._compiled says when they load); a
  start that would need a refinement stage hands the call back to the ordinary path.
- eig (no complementarity dofs, symmetric, B positive definite, dense, n ≤ DENSE_MAX): one
  LAPACK call, the same one meicp._linalg.largest_eigpair makes (so the same bits), judged.

What the lean path does not take (a time limit, several random starts, ``verbose``, options
other than the defaults, rescaled or quadratic problems, larger n) goes the ordinary way, as
does any call when the method has no lean path: :func:`attempt` returns None then. The Solution
is the ordinary one: the same λ, x, residual, certificate and status to round-off (tests/
test_lean.py compares them), and a message of the same form.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

from . import _compiled as compiled
from ._accuracy import TRUST, Accuracy, judged_accuracy, noted
from ._bounds import top_certificate
from ._equilibrate import ROW_SPREAD
from ._formulations import eig, spg
from ._inputs import is_symmetric_to, symmetric_within
from ._linalg import DENSE_MAX, SPARSE_MIN, sparse_path
from ._polish import EXACT, SIGN_TOL
from ._problem import MEiCP, normalise, residual, scaled_w
from ._solution import Solution, Stats
from ._stages import COARSE_FACES, FINAL_FACES, GIVEN, Call, starts_note
from ._start_set import CAP_FACTOR, CAP_MIN, LEVEL, NAMES

#: spg's lean path takes dense problems up to this many unknowns (meicp._linalg.DENSE_MAX: the
#: ordinary path's eigensolves are dense LAPACK up to there), and sparse ones up to SPARSE_MIN
#: (beyond, the ordinary path may solve a face by shift-invert)
SMALL_N = DENSE_MAX
#: seconds per n³ a time limit must leave for the lean path (:func:`room`)
ROOM = 1e-8
#: the polish's target residual (meicp._polish.polish's default)
TARGET = 1e-15
SPG_STATUS = {1: ("converged", "converged"), 2: ("iteration limit", "max_iter")}
HOW = ("x0", "projected top eigenvector", "ones")
#: the kernel's start candidates by number (meicp._kernels.INFO's kind0…), as meicp._start_set
#: names them
KINDS = ("top", "ones", "abs", "other")
#: where :func:`run_spg`'s kernel says it handed the call back (meicp._kernels.INFO)
BAILED = 8
#: spg equilibrates when its diagonal scaling spreads over more than this (spg.diagonal_scaling)
EQUILIBRATE_SPREAD = 10.0
SPG_DEFAULTS = dict(start="eigenvector", memory=10, gamma=1e-4, refresh=50, equilibrate=True)


def attempt(call: Call, x0: np.ndarray | None) -> Solution | None:
    """The call's Solution by the lean path, or None when the path does not take the call."""
    lean = LEAN.get(call.method.run)
    if lean is None or not _plain(call):
        return None
    return lean(call, x0)


def _plain(call: Call) -> bool:
    """What every lean path needs: one start, polished, no logging, the problem handed to the
    method as it is (not rescaled, not quadratic), and no time limit or one that leaves room
    (:func:`room`)."""
    return (call.starts == 1 and call.polish and not call.verbose
            and call.work is call.problem and call.given is call.problem
            and call.quadratic is None and room(call))


def room(call: Call) -> bool:
    """No time limit, or at least max(1 s, ROOM·n³) seconds of it left: the lean path is not
    interrupted, and a small solve takes milliseconds (ROOM·n³: 5 s at n = 800, where it took
    0.3 s on the loaded test machine)."""
    return not call.clock.limited or call.clock.left() >= max(1.0, ROOM * call.problem.n ** 3)


# -- the problem's arrays, made once per problem object --------------------------------------
def dense_form(problem: MEiCP, checks: tuple[bool, bool] | None = None) -> tuple:
    """(A, B, B is I, free mask, free, comp, spg would equilibrate) as the kernels take them:
    C-ordered float64; ``checks``: the last two's (B is I, equilibrate) when known already."""
    form = problem.__dict__.get("_lean_form")
    if form is None:
        A = problem.A.toarray() if sp.issparse(problem.A) else problem.A
        B = problem.B.toarray() if sp.issparse(problem.B) else problem.B
        A = np.ascontiguousarray(A, dtype=np.float64)
        B = np.ascontiguousarray(B, dtype=np.float64)
        K = compiled.kernels()
        if checks is not None:
            identity, spread = checks
        elif K is not None:
            identity, spread = K.dense_checks(A, B, EQUILIBRATE_SPREAD)
        else:
            identity, spread = compiled.is_identity(B), None
        form = (A, B, identity, problem.free.copy(), problem.free_idx.astype(np.int64),
                problem.comp_idx.astype(np.int64), spread)
        problem.__dict__["_lean_form"] = form
    return form


# -- the problem's checks, by the LAPACK calls their properties make ------------------------
_LWORK: dict[tuple[str, int], Any] = {}


def is_spd_dense(M: np.ndarray) -> bool:
    """meicp._linalg.is_spd of a dense matrix by the same LAPACK calls (dpotrf, then the
    smallest eigenvalue by dsyevr) without scipy's wrappers around them: the same answer."""
    n = M.shape[0]
    scale = float(np.abs(M).max())
    if scale == 0.0:
        return False
    if lapack.dpotrf(M, lower=1, clean=1)[1] != 0:
        return False
    lwork, liwork = syevr_lwork(n)
    w, _, _, _, info = lapack.dsyevr(M, compute_v=0, range="I", lower=1, il=1, iu=1,
                                     lwork=lwork, liwork=liwork)
    if info != 0:
        raise np.linalg.LinAlgError(f"dsyevr failed with info = {info}")
    return bool(w[0] > n * np.finfo(float).eps * scale)


def syevr_lwork(n: int) -> tuple[int, int]:
    """The workspace scipy's dsyevr_lwork gives at n (lower triangle), looked up once."""
    key = ("syevr", n)
    if key not in _LWORK:
        _LWORK[key] = tuple(int(v) for v in lapack.dsyevr_lwork(n, lower=1)[:2])
    return _LWORK[key]


def prime(problem: MEiCP) -> None:
    """Compute a dense problem's cached checks (``is_symmetric``, ``B_is_spd``) the way their
    properties do, with :func:`is_spd_dense`: a batch of small fresh problems spent 40 % of its
    time in scipy's wrappers there. With the kernels loaded, these, the norms, the first row
    measure of meicp._equilibrate and :func:`dense_form`'s checks are one compiled call
    (meicp._kernels.dense_properties, the same operations: tests/test_lean.py compares)."""
    if problem.is_sparse or problem.n > DENSE_MAX or "B_is_spd" in problem.__dict__:
        return
    K = compiled.kernels()
    if K is not None and _prime_compiled(K, problem):
        return
    symmetric_b = is_symmetric_to(problem.B, problem.norm_B)
    problem.__dict__["B_is_spd"] = symmetric_b and is_spd_dense(problem.B)
    if "is_symmetric" not in problem.__dict__:
        problem.__dict__["is_symmetric"] = symmetric_b and is_symmetric_to(problem.A,
                                                                         problem.norm_A)


def _prime_compiled(K: Any, problem: MEiCP) -> bool:
    """:func:`prime` by meicp._kernels.dense_properties; False when it cannot say (dsyevr
    failed: the Python checks then raise as the properties do)."""
    A = np.ascontiguousarray(problem.A, dtype=np.float64)
    B = np.ascontiguousarray(problem.B, dtype=np.float64)
    got = K.dense_properties(K.lapack_addresses(), A, B, problem.scale_exponent,
                             EQUILIBRATE_SPREAD, *syevr_lwork(problem.n))
    sa, sb, asym_a, asym_b, spd, spread, identity, equilibrates = got.tolist()
    if spd == -2.0:
        return False
    cache = problem.__dict__
    cache.setdefault("scaled_norms", (sa, sb))
    symmetric_b = symmetric_within(asym_b, problem.norm_B)
    if symmetric_b != (spd != -1.0):       # the kernel's symmetry test is this one
        return False
    cache["B_is_spd"] = spd == 1.0
    cache.setdefault("is_symmetric", symmetric_b and symmetric_within(asym_a, problem.norm_A))
    cache.setdefault(ROW_SPREAD, spread)
    dense_form(problem, (identity == 1.0, equilibrates == 1.0))
    return True


# -- λ's accuracy ---------------------------------------------------------------------------
def lam_accuracy(p: MEiCP, lam: float, x: np.ndarray, success: bool,
                 name: str | None = None) -> Accuracy:
    """meicp._accuracy.judged_accuracy of a judged pair: computed by the compiled kernel
    (meicp._kernels.lam_accuracy, lam_accuracy_sparse: the same steps) on a symmetric definite
    problem of the sizes the lean path takes (dense up to SMALL_N, CSR up to SPARSE_MIN), dense
    or in canonical CSR, when the kernels are loaded (in Python it took ~0.5 ms of a 1 ms solve
    at n = 50, 45 % of one at n = 100 in CSR), else by Python. ``name``: the problem's name in
    the note (default p's; solve() passes the user's for a rescaled p)."""
    K = compiled.kernels()
    name = p.name if name is None else name
    small = p.n <= (SPARSE_MIN if p.is_sparse else SMALL_N)   # the kernels take a dense copy
    if not success or K is None or not small or not (p.is_symmetric and p.B_is_spd):
        return judged_accuracy(p, lam, x, success, name)
    A, B, identity, free_mask, _, comp, _ = dense_form(p)
    if not p.is_sparse:
        got = K.lam_accuracy(K.lapack_addresses(), A, B, identity, free_mask, comp, p.norm_A,
                             p.norm_B, lam, x, TRUST)
    elif _canonical_csr(p.A) and _canonical_csr(p.B):
        # the products in scipy's order (A, B in CSR: the face keeps it, tests/test_lean.py)
        got = K.lam_accuracy_sparse(K.lapack_addresses(), compiled.as_kernel_matrix(p.A),
                                    compiled.as_kernel_matrix(p.B), A, B, free_mask, comp,
                                    p.norm_A, p.norm_B, lam, x, TRUST)
    else:
        return judged_accuracy(p, lam, x, success, name)
    return noted(as_accuracy(got), lam, name)


def _canonical_csr(M: Any) -> bool:
    """M is a scipy.sparse CSR matrix in canonical form (sorted, no duplicates)."""
    return sp.issparse(M) and M.format == "csr" and bool(M.has_canonical_format)


def as_accuracy(got: np.ndarray) -> Accuracy:
    """The Accuracy of meicp._kernels.lam_accuracy's array."""
    if not got[0]:
        return Accuracy()
    return Accuracy(condition=float(got[1]), bound=float(got[2]), rigorous=bool(got[3]),
                    trusted=bool(got[4]))


# -- spg ------------------------------------------------------------------------------------
def spg_plan(call: Call) -> tuple[Any, dict[str, Any], bool] | None:
    """(the kernels, spg's options, whether the kernel makes the default start set) when spg's
    lean path takes the call (:func:`attempt` said it is plain), else None."""
    p = call.problem
    opts = {**SPG_DEFAULTS, **call.options}
    if p.n > (SPARSE_MIN if p.is_sparse else SMALL_N) or opts["start"] not in spg.STARTS:
        return None
    K = compiled.kernels()
    if K is None:
        return None
    if opts["equilibrate"] and dense_form(p)[6]:       # spg would equilibrate: not here
        return None
    return K, opts, call.start_set and call.method.starts is not None


def batchable(call: Call) -> tuple[Any, dict[str, Any], bool] | None:
    """:func:`spg_plan` of a call that spg's lean path takes, on a dense problem without a time
    limit (the calls meicp._batch solves together, by meicp._kernels.spg_batch); else None."""
    if (LEAN.get(call.method.run) is not _spg or call.problem.is_sparse or call.clock.limited
            or not _plain(call)):
        return None
    return spg_plan(call)


def _spg(call: Call, x0: np.ndarray | None) -> Solution | None:
    plan = spg_plan(call)
    if plan is None:
        return None
    K, opts, start_set = plan
    p = call.problem
    out = run_spg(K, p, call.tol, call.method.coarse_tol or 0.0, call.maxiter, x0, start_set, opts)
    if out is None:
        return None
    return spg_solution(call, p, *out, given=x0 is not None, start_set=start_set)


def run_spg(K: Any, p: MEiCP, tol: float, coarse: float, maxiter: int | None,
            x0: np.ndarray | None, start_set: bool, opts: dict[str, Any]) -> tuple | None:
    """The compiled spg solve of one problem (meicp._kernels.spg_solve), or None when it handed
    the call back."""
    A, B, identity, free_mask, free, comp, _ = dense_form(p)
    sa, sb = p.scaled_norms
    has_x0 = x0 is not None
    out = K.spg_solve(K.lapack_addresses(), A, B, identity, free_mask, free, comp,
                      p.scale_exponent, sa, sb, p.norm_A, p.norm_B, float(tol), float(coarse),
                      -1 if maxiter is None else int(maxiter),
                      x0 if has_x0 else np.zeros(p.n), has_x0, bool(start_set),
                      int(opts["memory"]), float(opts["gamma"]), int(opts["refresh"]),
                      opts["start"] == "eigenvector", EXACT, SIGN_TOL, TARGET, COARSE_FACES,
                      FINAL_FACES, CAP_MIN, CAP_FACTOR, LEVEL)
    if out[5][BAILED]:
        return None
    return out


def spg_solution(call: Call, p: MEiCP, lam: float, x: np.ndarray, res: float, w: np.ndarray,
                 found: np.ndarray, info: np.ndarray, top_v: np.ndarray, *, given: bool,
                 start_set: bool, accuracy: np.ndarray | None = None) -> Solution:
    """The Solution meicp._solve makes of spg's best start (its message, certificate, stats):
    ``given`` when the call had an x0, ``start_set`` when the kernel made the default set;
    ``accuracy``: meicp._kernels.lam_accuracy's array when the caller has it already."""
    (nit, status, iterations, how_k, rounds, support, spg_res, top, _, planned, best,
     *kinds) = info.tolist()
    tol = call.tol
    # judged by the one residual: the kernel's is the same formula on the dense copy, which
    # sums a sparse problem's products in another order
    res = residual(p, float(lam), x) if p.is_sparse else res
    success = bool(res <= tol)
    spg_status, method_status = SPG_STATUS[int(status)]
    how = HOW[int(how_k)]
    # named as meicp._solve names it: the start set's name for a start it handed over
    name = how
    if given:
        name = GIVEN
    elif start_set and how_k == 0:
        name = NAMES[KINDS[int(kinds[int(best)])]]
        if best > 0 and call.method.coarse_tol is not None:
            name += ", screened at the coarse tolerance"
    rounds = int(rounds)
    message = f"spg {spg_status} after {int(iterations)} iterations (start: {name})"
    extras: dict[str, Any] = dict(spg_residual=spg_res, start=how, equilibrated=False)
    if rounds >= 0:
        message += f"; polished ({rounds} face solves)"
        extras["support"] = int(support)
    message += f"; residual {res:.2e} {'<=' if success else '>'} tol {tol:.0e}"
    if call.clock.limited and not success and call.clock.expired():
        method_status = "time_limit"
        message += "; stopped at the time limit"
    upper_bound, certified = np.inf, False
    if np.isfinite(top) and success:
        upper_bound, certified, said = top_certificate(p, float(lam), top, top_v, tol)
        message += said
    if call.why:
        message = f"auto chose {call.name!r}: {call.why}; {message}"
    acc = (lam_accuracy(p, float(lam), x, success) if accuracy is None or not success
           else noted(as_accuracy(accuracy), float(lam), p.name))
    message += acc.note
    starts = [(a, b) for a, b in found.tolist()]
    message += starts_note(starts, tol, int(nit))
    return Solution(lam=float(lam), x=x, w=w, success=success, residual=float(res),
                    nit=int(nit), time=time.perf_counter() - call.clock.start,
                    method=call.name, message=message,
                    status="solved" if success else method_status,
                    stats=Stats(face_solves=max(rounds, 0), starts=starts,
                                condition=acc.condition, lam_error_bound=acc.bound,
                                lam_trusted=acc.trusted, equilibration=1.0), extras=extras,
                    upper_bound=upper_bound, certified=certified)


# -- eig ------------------------------------------------------------------------------------
_DSYGVX: dict[str, Any] = {}


def top_eigpair(A: np.ndarray, B: np.ndarray) -> tuple[float, np.ndarray]:
    """λ_max and its unit eigenvector by the LAPACK call scipy.linalg.eigh(A, B,
    subset_by_index=[n−1, n−1]) makes (dsygvx), without its checks: the same bits."""
    n = A.shape[0]
    lwork = _DSYGVX.get(n)
    if lwork is None:
        lwork = _DSYGVX[n] = int(lapack.dsygvx_lwork(n, uplo="L")[0])
    vals, vecs, _, _, info = lapack.dsygvx(A, B, itype=1, jobz="V", range="I", uplo="L", il=n,
                                           iu=n, lwork=lwork)
    if info != 0:
        raise np.linalg.LinAlgError(f"dsygvx failed with info = {info}")
    v = vecs[:, 0]
    return float(vals[0]), v / np.linalg.norm(v)


def _eig(call: Call, x0: np.ndarray | None) -> Solution | None:
    p = call.problem
    if p.n > DENSE_MAX or p.n < 4 or sparse_path(p.A, p.B) or not (p.is_symmetric
                                                                  and p.B_is_spd):
        return None
    A, B = dense_form(p)[:2]
    lam, x = top_eigpair(A, B)
    x = normalise(p, x)
    res = residual(p, lam, x)
    if not res <= TARGET:           # the ordinary path polishes it
        return None
    w_scaled, _, k = scaled_w(p, lam, x)
    with np.errstate(over="ignore"):
        w = np.ldexp(w_scaled, k)
    success = bool(res <= call.tol)
    message = (f"largest eigenvalue by dense eigh; residual {res:.2e} "
               f"{'<=' if success else '>'} tol {call.tol:.0e}")
    if call.why:
        message = f"auto chose {call.name!r}: {call.why}; {message}"
    # λ's accuracy and the one start, as meicp._solve._final reports them
    acc = lam_accuracy(p, lam, x, success)
    message += acc.note
    return Solution(lam=lam, x=x, w=w, success=success, residual=res, nit=1,
                    time=time.perf_counter() - call.clock.start, method=call.name,
                    message=message, status="solved" if success else "stalled",
                    stats=Stats(starts=[(lam, res)], condition=acc.condition,
                                lam_error_bound=acc.bound, lam_trusted=acc.trusted),
                    extras=dict(sigma=None))


#: the methods with a lean path: their run → the lean solve
LEAN: dict[Callable[..., Any], Callable[[Call, np.ndarray | None], Solution | None]] = {
    spg.run: _spg, eig.run: _eig}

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
from ._bounds import certify_gap, pencil, proven_bound
from ._formulations import eig, spg
from ._linalg import DENSE_MAX, SPARSE_MIN, sparse_path
from ._polish import EXACT, SIGN_TOL
from ._problem import MEiCP, normalise, residual, scaled_w
from ._solution import Solution, Stats
from ._stages import COARSE_FACES, FINAL_FACES, Call
from ._start_set import CAP_FACTOR, CAP_MIN, LEVEL

#: spg's lean path takes dense problems up to this many unknowns (meicp._linalg.DENSE_MAX: the
#: ordinary path's eigensolves are dense LAPACK up to there), and sparse ones up to SPARSE_MIN
#: (beyond, the ordinary path may solve a face by shift-invert)
SMALL_N = DENSE_MAX
#: solve() tries the cheap certificate up to this many unknowns (meicp._solve.CERTIFY_MAX_N)
CERTIFY_MAX_N = 4000
#: the polish's target residual (meicp._polish.polish's default)
TARGET = 1e-15
SPG_STATUS = {1: ("converged", "converged"), 2: ("iteration limit", "max_iter")}
HOW = ("x0", "projected top eigenvector", "ones")
SPG_DEFAULTS = dict(start="eigenvector", memory=10, gamma=1e-4, refresh=50, equilibrate=True)


def attempt(call: Call, x0: np.ndarray | None) -> Solution | None:
    """The call's Solution by the lean path, or None when the path does not take the call."""
    lean = LEAN.get(call.method.run)
    if lean is None or not _plain(call):
        return None
    return lean(call, x0)


def _plain(call: Call) -> bool:
    """What every lean path needs: one start, polished, no time limit, no logging, the problem
    handed to the method as it is (not rescaled, not quadratic)."""
    return (call.starts == 1 and call.polish and not call.verbose and not call.clock.limited
            and call.work is call.problem and call.given is call.problem
            and call.quadratic is None)


# -- the problem's arrays, made once per problem object --------------------------------------
def dense_form(problem: MEiCP) -> tuple:
    """(A, B, B is I, free mask, free, comp) as the kernels take them: C-ordered float64."""
    form = problem.__dict__.get("_lean_form")
    if form is None:
        A = problem.A.toarray() if sp.issparse(problem.A) else problem.A
        B = problem.B.toarray() if sp.issparse(problem.B) else problem.B
        identity = compiled.is_identity(B)
        form = (np.ascontiguousarray(A, dtype=np.float64),
                np.ascontiguousarray(B, dtype=np.float64), identity, problem.free.copy(),
                problem.free_idx.astype(np.int64), problem.comp_idx.astype(np.int64))
        problem.__dict__["_lean_form"] = form
    return form


# -- spg ------------------------------------------------------------------------------------
def _spg(call: Call, x0: np.ndarray | None) -> Solution | None:
    p = call.problem
    opts = {**SPG_DEFAULTS, **call.options}
    if p.n > (SPARSE_MIN if p.is_sparse else SMALL_N) or opts["start"] not in spg.STARTS:
        return None
    if opts["equilibrate"] and spg.diagonal_scaling(p) is not None:
        return None
    K = compiled.kernels()
    if K is None:
        return None
    out = run_spg(K, p, call.tol, call.method.coarse_tol or 0.0, call.maxiter, x0,
                  call.start_set and call.method.starts is not None, opts)
    if out is None:
        return None
    return spg_solution(call, p, *out)


def run_spg(K: Any, p: MEiCP, tol: float, coarse: float, maxiter: int | None,
            x0: np.ndarray | None, start_set: bool, opts: dict[str, Any]) -> tuple | None:
    """The compiled spg solve of one problem (meicp._kernels.spg_solve), or None when it handed
    the call back."""
    A, B, identity, free_mask, free, comp = dense_form(p)
    sa, sb = p.scaled_norms
    has_x0 = x0 is not None
    out = K.spg_solve(K.lapack_addresses(), A, B, identity, free_mask, free, comp,
                      p.scale_exponent, sa, sb, p.norm_A, p.norm_B, float(tol), float(coarse),
                      -1 if maxiter is None else int(maxiter),
                      x0 if has_x0 else np.zeros(p.n), has_x0, bool(start_set),
                      int(opts["memory"]), float(opts["gamma"]), int(opts["refresh"]),
                      opts["start"] == "eigenvector", EXACT, SIGN_TOL, TARGET, COARSE_FACES,
                      FINAL_FACES, CAP_MIN, CAP_FACTOR, LEVEL)
    if out[5][K.INFO.index("bailed")]:
        return None
    return out


def spg_solution(call: Call, p: MEiCP, lam: float, x: np.ndarray, res: float, w: np.ndarray,
                 found: np.ndarray, info: np.ndarray, top_v: np.ndarray) -> Solution:
    """The Solution meicp._solve makes of spg's best start (its message, certificate, stats)."""
    K = compiled.kernels()
    get = dict(zip(K.INFO, info.tolist()))
    tol = call.tol
    success = bool(res <= tol)
    spg_status, method_status = SPG_STATUS[int(get["status"])]
    how = HOW[int(get["how"])]
    rounds = int(get["rounds"])
    message = f"spg {spg_status} after {int(get['iterations'])} iterations (start: {how})"
    extras: dict[str, Any] = dict(spg_residual=float(get["spg_residual"]), start=how,
                                  equilibrated=False)
    if rounds >= 0:
        message += f"; polished ({rounds} face solves)"
        extras["support"] = int(get["support"])
    message += f"; residual {res:.2e} {'<=' if success else '>'} tol {tol:.0e}"
    upper_bound, certified = np.inf, False
    top = float(get["top"])
    if np.isfinite(top) and success:
        bound = cheap_bound(p, float(lam), top, top_v, tol)
        if bound is not None:
            upper_bound = bound
            certified = bool(lam >= bound - certify_gap(p, float(lam), tol))
            if certified:
                message += "; certified: λ is the proven top eigenvalue of (A, B)"
    if call.why:
        message = f"auto chose {call.name!r}: {call.why}; {message}"
    starts = [(float(a), float(b)) for a, b in found]
    if int(get["planned"]) > 1:
        n_ok = sum(r <= tol for _, r in starts)
        message += f"; {n_ok}/{len(starts)} starts valid, largest valid λ kept"
    return Solution(lam=float(lam), x=x, w=w, success=success, residual=float(res),
                    nit=int(get["nit"]), time=time.perf_counter() - call.clock.start,
                    method=call.name, message=message,
                    status="solved" if success else method_status,
                    stats=Stats(face_solves=max(rounds, 0), starts=starts), extras=extras,
                    upper_bound=upper_bound, certified=certified)


def cheap_bound(p: MEiCP, lam: float, top: float, v: np.ndarray | None,
                tol: float) -> float | None:
    """meicp._solve's cheap certificate: the proven bound when λ is the top eigenvalue of
    (A, B) to within tol (one Cholesky proves it), else None."""
    gap = certify_gap(p, lam, tol)
    if p.n > CERTIFY_MAX_N or lam < top - gap:
        return None
    P = pencil(p)
    if P is None:
        return None
    return proven_bound(P, max(top, lam), vector=v, target=gap)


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
    return Solution(lam=lam, x=x, w=w, success=success, residual=res, nit=1,
                    time=time.perf_counter() - call.clock.start, method=call.name,
                    message=message, status="solved" if success else "stalled",
                    stats=Stats(), extras=dict(sigma=None))


#: the methods with a lean path: their run → the lean solve
LEAN: dict[Callable[..., Any], Callable[[Call, np.ndarray | None], Solution | None]] = {
    spg.run: _spg, eig.run: _eig}

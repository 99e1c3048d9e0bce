"""One IPOPT solve of an NLP form: the solver built once per pattern and cached, a deadline
callback for the time limit and Ctrl-C, IPOPT's statuses in meicp's vocabulary.

The time limit (meicp._deadline, docs/time-limits.md): IPOPT's set-up and first iteration
(MUMPS's analysis and KKT factorisations, as many as its inertia correction needs) cannot be
interrupted, and they cannot be predicted either: measured against one factorisation of the same
KKT matrix predicted by meicp.factorize, the first iteration took 2–40× longer depending on the
pattern and the form. So a solve starts only when that one factorisation fits (a lower bound: a
refusal says what it predicted), and with a limit it runs in a forked worker process killed at
the end of the time limit (meicp._stoppable), whose iteration callback leaves each iterate in
shared memory: a killed run still returns its last iterate. The iteration callback also stops
IPOPT at the deadline between iterations (IPOPT's max_wall_time would do the same, but it is
fixed when the solver is built, and the solver is cached across time limits).
Ctrl-C: CasADi catches the KeyboardInterrupt raised inside a callback and IPOPT went on for
minutes. During a solve (in the main thread) a SIGINT handler only sets a flag; the callback
returns "stop" at the next iteration, and :func:`run_ipopt` raises KeyboardInterrupt once IPOPT
has returned; the previous handler is restored.
"""
from __future__ import annotations

import hashlib
import signal
import threading
import time
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ... import _stoppable
from ... import factorize as backends
from ..._deadline import Deadline, OutOfTime, ipopt_build_seconds
from ..._problem import residual_formula
from .forms import NORM_BLOCK, Layout, build, chain_start
from .scaling import Pieces

#: smoothing parameters δ of the ``fb`` form, in the scaled units of the NLP
FB_SCHEDULE = (1e-2, 1e-4, 1e-6, 1e-8)
#: a run ending on a λ bound with a larger (scaled) violation is not a solution
BOUND_VIOLATION = 1e-3
#: built solvers kept, least recently used dropped first
CACHE_SIZE = 16
IPOPT_OPTIONS = {
    "ipopt.bound_relax_factor": 0.0,     # x_C ≥ 0 exactly, not to 1e-8
    "ipopt.mu_strategy": "adaptive",     # 3× fewer iterations than monotone from a good start
    "ipopt.mumps_pivot_order": 5,        # METIS: about 2× faster factorisations on lattices
    "ipopt.warm_start_init_point": "yes",
    "ipopt.sb": "yes",
    "record_time": True,
}
#: IPOPT's return statuses in the status vocabulary of meicp._solution (others: "stalled")
STATUS_MAP = {
    "Solve_Succeeded": "converged", "Solved_To_Acceptable_Level": "converged",
    "Feasible_Point_Found": "converged", "Maximum_Iterations_Exceeded": "max_iter",
    "Maximum_CpuTime_Exceeded": "time_limit", "Maximum_WallTime_Exceeded": "time_limit",
    "stopped at the time limit": "time_limit", "Error_In_Step_Computation": "backend_error",
    "Not_Enough_Degrees_Of_Freedom": "backend_error", "Invalid_Problem_Definition": "backend_error",
    "Invalid_Option": "backend_error", "Invalid_Number_Detected": "backend_error",
    "Unrecoverable_Exception": "backend_error", "NonIpopt_Exception_Thrown": "backend_error",
    "Insufficient_Memory": "backend_error", "Internal_Error": "backend_error",
}


def status_of(ipopt_status: str) -> str:
    """IPOPT's status (or "error: …" for an exception inside CasADi) in meicp's vocabulary."""
    if ipopt_status.startswith("error:"):
        return "backend_error"
    return STATUS_MAP.get(ipopt_status, "stalled")


_CACHE: OrderedDict = OrderedDict()


def deadline_callback(ca, nx: int, ng: int, np_: int):
    """An IPOPT iteration callback that stops the solve once ``.deadline`` (perf_counter seconds)
    has passed or ``.interrupted`` is set (Ctrl-C): the time limit changes per call, and IPOPT's
    max_wall_time is fixed when the solver is built."""
    class Stop(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.deadline = None
            self.interrupted = False
            self.progress = None       # a meicp._stoppable.Progress: each iterate (x, lam_g)
            self.construct("deadline", {})

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "stop"

        def get_sparsity_in(self, i):
            size = dict(x=nx, lam_x=nx, g=ng, lam_g=ng, p=np_, lam_p=np_, f=1)[ca.nlpsol_out(i)]
            return ca.Sparsity.dense(size, 1)

        def eval(self, arg):
            if self.progress is not None:
                self.progress.write(np.concatenate([np.asarray(arg[0]).ravel(),
                                                    np.asarray(arg[4]).ravel()]))
            late = self.deadline is not None and time.perf_counter() > self.deadline
            return [int(late or self.interrupted)]

    return Stop()


@contextmanager
def interruptible(callback):
    """SIGINT sets ``callback.interrupted`` for the duration (main thread only: elsewhere
    signal handlers cannot be set, and Ctrl-C goes to the main thread anyway)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        callback.interrupted = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:   # None: a handler not set from Python, which Python cannot put back
        signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)


@dataclass
class Solver:
    solver: Any          # a CasADi Function (nlpsol)
    deadline: Any        # its iteration callback (deadline_callback)
    layout: Layout
    build_seconds: float


def pattern_key(arrays) -> str:
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cached_solver(ca, form: str, pieces: Pieces, n: int, tol: float, maxiter: int, verbose: bool,
                  deadline: Deadline | None = None):
    """The cached solver for this form, pattern, free set and settings (built on first use).
    The build cannot be interrupted: with a time limit it is predicted first
    (meicp._deadline.ipopt_build_seconds) and OutOfTime raised when it does not fit."""
    arrays = [a for P in pieces.coeffs for a in (P.indptr, P.indices)]
    if form != "rayleigh":   # the free set is in the constraints' structure, not only in bounds
        arrays.append(pieces.comp_idx)
    key = (form, n, pattern_key(arrays), tol, maxiter, verbose)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key], True
    if deadline is not None and deadline.limited:
        seconds, what = ipopt_build_seconds(form, n, sum(P.nnz for P in pieces.coeffs))
        deadline.require_seconds(seconds, f"IPOPT set-up ({form} form): the CasADi build",
                                 nlp_size(form, n, pieces.comp_idx.size), what)
    t = time.perf_counter()
    nlp, derivatives = build(ca, form, pieces, n)
    layout = Layout(n, pieces.comp_idx.size, -(-n // NORM_BLOCK), form)
    deadline = deadline_callback(ca, nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel())
    opts = {**IPOPT_OPTIONS, "ipopt.tol": tol, "ipopt.max_iter": maxiter,
            "ipopt.print_level": 5 if verbose else 0, "print_time": verbose,
            "show_eval_warnings": verbose,
            "iteration_callback": deadline, **derivatives}
    solver = ca.nlpsol(f"meicp_{form}", "ipopt", nlp, opts)
    entry = Solver(solver, deadline, layout, time.perf_counter() - t)
    _CACHE[key] = entry
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return entry, False


def clear_cache() -> None:
    """Forget every built solver (the next solve of each pattern builds again)."""
    _CACHE.clear()


# -- one IPOPT solve (or a schedule of them, for fb) ---------------------------------------------
@dataclass
class Run:
    lam: float            # in the problem's units
    x: np.ndarray
    iterations: int
    status: str
    seconds: float
    built: float | None   # build seconds, None when the cached solver was reused


def nlp_size(form: str, n: int, nc: int) -> int:
    """The NLP's variables: x (rayleigh); λ, x, w_C and the norm chain (gap); λ, x, chain (fb)."""
    if form == "rayleigh":
        return n
    chain = -(-n // NORM_BLOCK) + 1
    return 1 + n + chain + (nc if form == "gap" else 0)


def require_first_iteration(deadline: Deadline, form: str, n: int, nc: int) -> None:
    """OutOfTime when the time limit has passed already (before the start's eigensolve): the
    first iteration itself is predicted from its KKT matrix once the solver is built
    (:func:`kkt_prediction`)."""
    if deadline.limited and deadline.expired():
        raise OutOfTime(f"IPOPT set-up and first iteration ({form} form)", 0.0,
                        nlp_size(form, n, nc), deadline, "the time limit has passed")


def _pattern(sparsity) -> sp.csc_matrix:
    colind, row = sparsity.get_ccs()
    return sp.csc_matrix((np.ones(len(row)), np.asarray(row, dtype=np.int64),
                          np.asarray(colind, dtype=np.int64)), shape=sparsity.shape)


def kkt_prediction(entry: "Solver", deadline: Deadline, form: str):
    """One factorisation of IPOPT's KKT matrix [[H + Σ, Jᵀ], [J, −δI]] (H the Lagrangian's
    Hessian, J the constraints' Jacobian, their patterns from CasADi) as meicp.factorize
    predicts it from its symbolic analysis: a lower bound of the first iteration (MUMPS does at
    least one). OutOfTime when even that does not fit."""
    label = f"IPOPT set-up and first iteration ({form} form): one KKT factorisation"
    H = _pattern(entry.solver.get_function("nlp_hess_l").sparsity_out(0))
    J = _pattern(entry.solver.get_function("nlp_jac_g").sparsity_out(1))
    nv, m = H.shape[0], J.shape[0]
    K = sp.block_array([[H + H.T + sp.identity(nv), J.T], [J, sp.identity(m)]], format="csr")
    cls = backends.predicting_backend(K.shape[0])
    analysis = backends.analysed(cls, K, "symmetric", deadline, label)
    p = None if analysis is None else analysis.prediction
    if p is not None:
        deadline.require_seconds(p.seconds, label, K.shape[0],
                                 f"{p}; MUMPS inside IPOPT is slower still")
    return p


def run_ipopt(ca, form, pieces: Pieces, n, lam_s, x, lam_bounds_s, tol, maxiter, verbose, deadline):
    """One IPOPT solve (a schedule of them for fb) from (λ', x), within ``deadline``
    (meicp._deadline.OutOfTime when its first iteration cannot fit); KeyboardInterrupt after IPOPT
    returns when Ctrl-C came during the solve."""
    deadline = Deadline.of(deadline)
    require_first_iteration(deadline, form, n, pieces.comp_idx.size)
    entry, cached = cached_solver(ca, form, pieces, n, tol, maxiter, verbose, deadline)
    if deadline.limited:
        kkt_prediction(entry, deadline, form)
    entry.deadline.deadline = deadline.at
    entry.deadline.interrupted = False
    lay = entry.layout
    C = pieces.comp_idx
    w = pieces.w(lam_s, x)
    p = np.concatenate([P.data for P in pieces.coeffs])
    if form == "rayleigh":
        lbx, ubx = np.full(n, -np.inf), np.full(n, np.inf)
        lbx[C] = 0.0
        z0 = x
        lam_x0 = np.zeros(n)
        lam_x0[C] = -2.0 * np.maximum(w[C], 0.0)   # bound multipliers are −2w_C at a solution
        lam_g0 = np.array([lam_s])                 # and the constraint's multiplier is λ'
        params = [p]
    else:
        lbx, ubx = np.full(lay.size, -np.inf), np.full(lay.size, np.inf)
        lbx[0], ubx[0] = lam_bounds_s
        lbx[1 + C] = 0.0
        lbx[-1] = ubx[-1] = 1.0                    # t_m = ‖x‖² = 1
        lam_x0 = np.zeros(lay.size)
        if form == "gap":
            wc = np.maximum(w[C], 0.0)
            lbx[1 + n:1 + n + C.size] = 0.0
            z0 = np.concatenate([[lam_s], x, wc, chain_start(x)])
            lam_x0[1 + C] = -wc                    # at a solution the bound multipliers of
            lam_x0[1 + n:1 + n + C.size] = -x[C]   # x_C are −w_C, those of w_C are −x_C and
            params = [p]                           # the constraints' multipliers are zero
        else:
            z0 = np.concatenate([[lam_s], x, chain_start(x)])
            params = [np.concatenate([p, [delta]]) for delta in FB_SCHEDULE]
        lam_g0 = np.zeros(entry.solver.size1_out("g"))
    z0 = np.clip(z0, lbx, ubx)
    iterations, status, seconds = 0, "not run", 0.0
    for pk in params:
        args = dict(x0=z0, p=pk, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0, lam_x0=lam_x0,
                    lam_g0=lam_g0)
        if deadline.limited and _stoppable.available():
            done, result = _in_worker(entry, args, deadline)
            if not done:             # killed at the time limit: its last iterate, if any
                iterations += result[2]
                status = "stopped at the time limit (worker killed)"
                if result[0] is not None:
                    z0, lam_g0 = result[0], result[1]
                break
            if isinstance(result, _stoppable.ChildError):
                status = "error: " + str(result).strip().splitlines()[-1]
                break
            out, stats = result
        else:
            try:
                with interruptible(entry.deadline):
                    out = entry.solver(**args)
            except RuntimeError as exc:   # an evaluation error inside CasADi or IPOPT
                status = "error: " + str(exc).strip().splitlines()[-1]
                break
            finally:
                if entry.deadline.interrupted:
                    entry.deadline.interrupted = False
                    raise KeyboardInterrupt("Ctrl-C during an IPOPT solve (stopped at its next "
                                            "iteration)")
            stats = entry.solver.stats()
        iterations += int(stats["iter_count"])
        seconds += float(stats.get("t_wall_total", 0.0))
        status = stats["return_status"]
        z0 = np.asarray(out["x"]).ravel()
        lam_x0, lam_g0 = np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel()
        if status == "User_Requested_Stop":
            status = "stopped at the time limit"
            break
    lam_s = float(lam_g0[0]) if form == "rayleigh" else float(z0[0])
    return Run(lam_s * pieces.s, lay.x(z0).copy(), iterations, status, seconds,
                None if cached else entry.build_seconds)


def _in_worker(entry: Solver, args: dict, deadline: Deadline):
    """One IPOPT call in a forked worker killed at the end of the time limit
    (meicp._stoppable): (True, (out, stats)) or (True, ChildError) when it returned, else
    (False, (z, lam_g, iterations)) from the last iterate its callback left (None, None, 0
    when it finished none)."""
    nx, ng = entry.solver.size1_out("x"), entry.solver.size1_out("g")
    progress = _stoppable.Progress(nx + ng)
    entry.deadline.progress = progress

    def call():
        out = entry.solver(**args)
        stats = entry.solver.stats()
        keep = {k: stats[k] for k in ("iter_count", "t_wall_total", "return_status") if k in stats}
        return {k: np.asarray(v) for k, v in out.items()}, keep

    try:
        # IPOPT's callback stops it at the part's end between iterations; the kill comes halfway
        # from there to the end of T (the rest of T is the polish's, and the slack is margin)
        at, end, _ = deadline.ends()
        done, result = _stoppable.run(call, at + 0.5 * max(end - at, 0.0))
    finally:
        entry.deadline.progress = None
    if done:
        return True, result
    if progress.writes == 0:
        return False, (None, None, 0)
    values = progress.read()
    return False, (values[:nx], values[nx:nx + ng], progress.writes - 1)


def stuck_on_bound(pieces: Pieces, out: Run, lam_bounds_s) -> str:
    """Why the run is discarded, or "". IPOPT can stop with λ on a bound and the complementarity
    far from satisfied: a stationary point of the gap on the bound, no solution. Polishing it
    would move λ to the nearest face eigenvalue, across the bound, so no pair is returned
    (``solve(..., starts=k)`` tries other starts)."""
    lam_s = out.lam / pieces.s
    on = [b for b in lam_bounds_s if np.isfinite(b) and abs(lam_s - b) <= 1e-8 * max(1.0, abs(b))]
    if not on or not np.all(np.isfinite(out.x)):
        return ""
    x = out.x / np.linalg.norm(out.x)
    w = pieces.w(lam_s, x)
    C, F = pieces.comp_idx, pieces.free_idx
    violation = residual_formula(w, 1.0, x, F, C)     # in the NLP's units: s = 1
    if violation <= BOUND_VIOLATION:
        return ""
    return (f"IPOPT stopped on the bound λ = {on[0] * pieces.s:.6g} with complementarity violated "
            f"by {violation:.1e}: no solution there, none returned")

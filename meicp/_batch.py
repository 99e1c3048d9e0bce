"""solve_batch(problems): many problems at once, each with its own judged Solution.

Teaching, Monte Carlo over random point sets and sweeps solve small problems by the thousand;
at a few dozen unknowns a solve's arithmetic takes microseconds and the Python around it
milliseconds. ``solve_batch`` loads the compiled kernels at once (meicp._compiled: a single
solve() loads them only once they pay) and caps the BLAS threads once for the whole batch. Each
problem's call is made by solve()'s own front (meicp._solve.prepare), after its checks were
computed in one compiled call (meicp._lean.prime); the calls spg's lean path takes (dense, no
time limit: meicp._lean.batchable) are then solved together, one compiled call per size for all
of them (meicp._kernels.spg_batch: each problem's solve as meicp._kernels.spg_solve makes it,
and λ's accuracy), and judged one by one as the lean path judges them; the others are solved by
``solve`` as they are. Each Solution is the one ``solve(problem, ...)`` returns with the
kernels loaded, every field but the time (tests/test_batch.py holds them to the bit).
"""
from __future__ import annotations

import gc
import inspect
import logging
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, NamedTuple

import numpy as np

from . import _compiled as compiled
from . import _lean as lean
from ._errors import InputError, MEiCPError, in_family
from ._problem import MEiCP, QuadraticMEiCP
from ._solution import Solution
from ._solve import prepare, solve
from ._stages import Call

log = logging.getLogger(__name__)

#: a log line per this share of a long batch (at INFO, shown once logging is configured)
LOG_EVERY = 0.1
#: batches this long log their progress
LOG_FROM = 1000


def stacked_problems(A: Any, B: Any, free: Any = None) -> list[MEiCP]:
    """The problems MEiCP(A[k], B[k], free), k < m, of stacked dense arrays.

    Parameters
    ----------
    A : array_like, shape (m, n, n)
        The m matrices A, stacked.
    B : array_like, shape (n, n) or (m, n, n)
        One B for all problems, or one per problem.
    free : array_like, optional
        The free set F of every problem (indices or a boolean mask).

    Returns
    -------
    list of MEiCP
        The m problems, in order.

    Raises
    ------
    InputError
        A not of shape (m, n, n), or B of neither shape (n, n) nor that of A.
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise InputError(f"stacked A must have shape (m, n, n), got {A.shape}.")
    if B.shape == A.shape[1:]:
        B = np.broadcast_to(B, A.shape)
    if B.shape != A.shape:
        raise InputError(f"stacked B must have shape {A.shape[1:]} or {A.shape}, got {B.shape}.")
    return [MEiCP(np.ascontiguousarray(A[k]), np.ascontiguousarray(B[k]), free)
            for k in range(A.shape[0])]


def solve_batch(problems: Sequence[MEiCP | QuadraticMEiCP], method: str = "auto",
                tol: float = 1e-10, *, x0: Sequence[Any] | None = None,
                blas_threads: int | None = 1, **kwargs: Any) -> list[Solution]:
    """Solve every problem of ``problems``: one Solution each, in order.

    Parameters
    ----------
    problems : sequence of MEiCP or QuadraticMEiCP
        The problems (of any sizes and kinds; :func:`stacked_problems` makes them from stacked
        arrays).
    method, tol
        As for :func:`meicp.solve`, the same for every problem.
    x0 : sequence of array_like or None, optional
        One start per problem (None entries: the method's default start).
    blas_threads : int or None
        Caps the BLAS threads during the whole batch (as for :func:`meicp.solve`).
    **kwargs
        Every other argument of :func:`meicp.solve` (maxiter, time_limit, starts, seed, polish,
        start_set, the method's options), the same for every problem.

    Returns
    -------
    list of Solution
        ``solve(problems[k], method, tol, x0=x0[k], **kwargs)`` for each k: judged by the one
        residual, ``success`` exactly when it is at most tol.

    Raises
    ------
    InputError
        A problem solve() refuses (the message names its position), or ``x0`` of another length.

    Examples
    --------
    >>> import numpy as np, meicp
    >>> from meicp import instances
    >>> rng = np.random.default_rng(0)
    >>> problems = [instances.random_symmetric(20, rng) for _ in range(100)]
    >>> sols = meicp.solve_batch(problems)
    >>> all(s.success for s in sols)
    True
    """
    items = list(problems)
    starts = [None] * len(items) if x0 is None else list(x0)
    if len(starts) != len(items):
        raise InputError(f"x0 must give one start per problem ({len(items)}), got "
                         f"{len(starts)}.")
    if items:
        compiled.load(wait=len(items) >= compiled.WAIT_FROM)
    out: list[Solution | None] = [None] * len(items)
    progress = _Progress(len(items))
    k = 0
    with compiled.blas_threads(blas_threads), _no_gc_pauses():
        try:
            together: dict[int, list[_Lean]] = {}
            for k, (problem, start) in enumerate(zip(items, starts)):
                taken = _lean_call(problem, method, tol, start, kwargs)
                if taken is None:
                    out[k] = solve(problem, method, tol, x0=start, blas_threads=None, **kwargs)
                    progress.step()
                else:
                    together.setdefault(problem.n, []).append(taken._replace(k=k))
            for group in together.values():
                solved = _solve_together(group)
                for item, sol in zip(group, solved):
                    k = item.k
                    out[k] = sol if sol is not None else solve(
                        items[k], method, tol, x0=starts[k], blas_threads=None, **kwargs)
                    progress.step()
        except _Failed as failed:
            k, exc = failed.k, failed.error
            raise type(exc)(f"problem {k} of the batch: {exc}") from exc
        except MEiCPError as exc:
            raise type(exc)(f"problem {k} of the batch: {exc}") from exc
    return [s for s in out if s is not None]


class _Lean(NamedTuple):
    """A problem's call that spg's lean path takes, to be solved with the others of its size."""
    k: int
    call: Call
    x0: np.ndarray | None
    opts: dict[str, Any]
    start_set: bool


#: solve()'s own arguments after its first four (problem, method, tol, x0), with their
#: defaults, read from its signature (the rest of a call's keywords are method options;
#: blas_threads is solve_batch's own)
_NAMED: dict[str, Any] = {
    p.name: p.default for p in list(inspect.signature(solve).parameters.values())[4:]
    if p.kind is not p.VAR_KEYWORD and p.name != "blas_threads"}


def _lean_call(problem: Any, method: str, tol: float, x0: Any,
               kwargs: dict[str, Any]) -> _Lean | None:
    """The call solve() would make of the problem (meicp._solve.prepare), when spg's lean path
    takes it and it can be solved together with others (meicp._lean.batchable); else None."""
    if not isinstance(problem, MEiCP):
        return None
    lean.prime(problem)
    if problem.is_sparse or problem.quadratic is not None:
        return None
    named = {name: kwargs.get(name, default) for name, default in _NAMED.items()}
    options = {name: v for name, v in kwargs.items() if name not in _NAMED}
    call, start = prepare(problem, method, tol, x0, named["maxiter"], named["time_limit"],
                          named["starts"], named["seed"], named["polish"], named["verbose"],
                          named["start_set"], options, time.perf_counter())
    plan = lean.batchable(call)
    if plan is None:
        return None
    return _Lean(-1, call, start, plan[1], plan[2])


def _solve_together(group: list[_Lean]) -> list[Solution | None]:
    """The Solutions of calls on problems of one size and the same options, by one compiled
    call over them all (meicp._kernels.spg_batch: each problem's solve as spg_solve makes it,
    and λ's accuracy); None for a problem the kernel handed back."""
    K = compiled.kernels()
    assert K is not None, "the lean path's calls need the kernels"
    forms = [lean.dense_form(item.call.problem) for item in group]
    problems = [item.call.problem for item in group]
    n = problems[0].n
    first = group[0]
    opts, call = first.opts, first.call
    norms = np.array([p.scaled_norms for p in problems]).reshape(len(group), 2)
    x0 = np.zeros((len(group), n))
    for row, item in zip(x0, group):
        if item.x0 is not None:
            row[:] = item.x0
    got = K.spg_batch(
        K.lapack_addresses(), np.stack([f[0] for f in forms]), np.stack([f[1] for f in forms]),
        np.array([f[2] for f in forms], dtype=np.bool_), np.stack([f[3] for f in forms]),
        np.array([p.scale_exponent for p in problems], dtype=np.int64),
        np.ascontiguousarray(norms[:, 0]), np.ascontiguousarray(norms[:, 1]),
        np.array([p.norm_A for p in problems]), np.array([p.norm_B for p in problems]),
        float(call.tol), float(call.method.coarse_tol or 0.0),
        -1 if call.maxiter is None else int(call.maxiter), x0,
        np.array([item.x0 is not None for item in group], dtype=np.bool_), bool(first.start_set),
        int(opts["memory"]), float(opts["gamma"]), int(opts["refresh"]),
        opts["start"] == "eigenvector", lean.EXACT, lean.SIGN_TOL, lean.TARGET,
        lean.COARSE_FACES, lean.FINAL_FACES, lean.CAP_MIN, lean.CAP_FACTOR, lean.LEVEL,
        lean.TRUST)
    lam, X, res, W, found, counts, info, top_v, acc = got
    out: list[Solution | None] = []
    item = first
    try:
        with in_family("solve()"):
            for j, item in enumerate(group):
                if info[j, lean.BAILED]:
                    out.append(None)
                    continue
                out.append(lean.spg_solution(
                    item.call, item.call.problem, float(lam[j]), X[j].copy(), float(res[j]),
                    W[j].copy(), found[j, :counts[j]], info[j], top_v[j].copy(),
                    given=item.x0 is not None, start_set=item.start_set, accuracy=acc[j]))
    except MEiCPError as exc:
        raise _Failed(item.k, exc) from exc
    return out


class _Failed(Exception):
    """An error of the batch's problem k (solve_batch names its position)."""

    def __init__(self, k: int, error: MEiCPError) -> None:
        super().__init__(str(error))
        self.k, self.error = k, error


@contextmanager
def _no_gc_pauses() -> Iterator[None]:
    """The cyclic garbage collector off during the batch (and back on as it was): every
    Solution is a few new objects, and the collections they set off took 10 % of a batch of 10⁴
    problems of n = 20; any cycles left are collected once it is back on."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


class _Progress:
    """A log line per LOG_EVERY of a batch of LOG_FROM problems or more."""

    def __init__(self, total: int) -> None:
        self.total, self.done = total, 0
        self.every = max(1, int(LOG_EVERY * total))

    def step(self) -> None:
        self.done += 1
        if self.total >= LOG_FROM and self.done % self.every == 0:
            log.info("solve_batch: %d of %d problems solved", self.done, self.total)

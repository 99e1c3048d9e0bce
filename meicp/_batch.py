"""solve_batch(problems): many problems at once, each with its own judged Solution.

Teaching, Monte Carlo over random point sets and sweeps solve small problems by the thousand;
at a few dozen unknowns a solve's arithmetic takes microseconds and the Python around it
milliseconds. ``solve_batch`` loads the compiled kernels at once (meicp._compiled: a single
solve() loads them only once they pay) and caps the BLAS threads once for the whole batch, so
that every problem the lean path takes (meicp._lean: spg and eig on small problems) is one
compiled call from its start set to its judged pair; the others are solved by ``solve`` as
they are. Each Solution is the one ``solve(problem, ...)`` returns with the kernels loaded:
the same λ, x, residual, certificate and status (tests/test_batch.py holds them to the bit).
"""
from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _compiled as compiled
from . import _lean as lean
from ._errors import InputError, MEiCPError
from ._problem import MEiCP, QuadraticMEiCP
from ._solution import Solution
from ._solve import solve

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
    step = max(1, int(LOG_EVERY * len(items)))
    out: list[Solution] = []
    with compiled.blas_threads(blas_threads):
        for k, (problem, start) in enumerate(zip(items, starts)):
            if isinstance(problem, MEiCP):
                lean.prime(problem)
            try:
                out.append(solve(problem, method, tol, x0=start, blas_threads=None, **kwargs))
            except MEiCPError as exc:
                raise type(exc)(f"problem {k} of the batch: {exc}") from exc
            if len(items) >= LOG_FROM and (k + 1) % step == 0:
                log.info("solve_batch: %d of %d problems solved", k + 1, len(items))
    return out

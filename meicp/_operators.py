"""Inverse operators that keep a time limit (docs/time-limits.md).

Every function of meicp._linalg that factorises takes a ``deadline``: a factorisation starts
only when the back-end's prediction from its own symbolic analysis fits (meicp.factorize), and
the Krylov iterations that follow check the deadline at every solve (:func:`guarded`), so that
they stop at the time limit like any iteration; a nonsymmetric shifted pencil is factorised only
when its predicted cost fits (:func:`general_inverse`). All raise meicp._deadline.OutOfTime,
which the caller turns into a skipped stage.

Some stages' cost cannot be predicted before they run: PARDISO's own analysis (phase 11) took seven
times as long on a random pattern of 10⁵ unknowns, whose factor would have had 7.6·10⁸ entries, as
on the lattice of the same size (docs/time-limits.md). :func:`stoppable` runs such a stage (a whole
start eigensolve, a whole polish) in a forked worker killed at its limit; inside, every prediction
still refuses what cannot fit, and the refusal comes back to the caller as OutOfTime.
"""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _stoppable
from . import factorize as backends
from ._deadline import Deadline, OutOfTime
from ._errors import SolverError
from .factorize import SingularMatrix

#: a stage of this many unknowns or more, under a time limit, runs in a forked worker
#: (meicp._stoppable): a fork costs as much as a whole stage below this size
WORKER_MIN = 5_000


def guarded(op: spla.LinearOperator, deadline: Deadline | None, stage: str,
            grace: bool = False) -> spla.LinearOperator:
    """``op`` checking ``deadline`` before each application: past the time limit (with
    ``grace``, past the promise) it raises OutOfTime, which stops the Krylov iteration that
    applies it (ARPACK's reverse communication runs in Python)."""
    if deadline is None or not deadline.limited:
        return op
    n = op.shape[0]
    end = deadline.hard_at if grace else deadline.end

    def apply(v):
        if time.perf_counter() >= end:
            raise OutOfTime(stage, 0.0, n, deadline, "stopped at the time limit")
        return op.matvec(v) if np.ndim(v) == 1 or np.shape(v)[1] == 1 else op.matmat(v)

    return spla.LinearOperator(op.shape, matvec=apply, matmat=apply, dtype=op.dtype)


def general_inverse(M, deadline: Deadline | None, label: str) -> spla.LinearOperator:
    """(A − σB)⁻¹ of a nonsymmetric pencil as a LinearOperator: SciPy's SuperLU with threshold
    pivoting on the ordering MMD(Aᵀ + A), started only when a symmetric factorisation of the
    pattern of |M| + |Mᵀ| is predicted to fit in the promise's slack (an estimate: pivoting off
    the diagonal can fill more), and checking the promise at every solve (a polish's
    iterations)."""
    M = sp.csc_matrix(M)
    n = M.shape[0]
    # the fill of an LU with diagonal pivots: a symmetric factorisation of |M| + |Mᵀ|'s pattern
    # (made diagonally dominant so that no pivot is perturbed) by the predicting back-end
    S = sp.csr_matrix(M, copy=True)
    S.data = np.ones_like(S.data)
    S = (S + S.T + sp.diags(np.full(n, 2.0 * n))).tocsr()
    cls = backends.predicting_backend(n)
    analysis = backends.analysed(cls, S, "symmetric", deadline, label, grace=True)
    if deadline is not None and analysis is not None and analysis.prediction is not None:
        p = analysis.prediction
        deadline.require_seconds(p.seconds, label, p.n, str(p), grace=True)
    try:
        lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
    except RuntimeError as exc:
        raise SingularMatrix(str(exc)) from None
    op = spla.LinearOperator(M.shape, matvec=lu.solve, matmat=lu.solve, dtype=np.float64)
    return guarded(op, deadline, label, grace=True)


def spd_inverse(B, deadline: Deadline | None = None,
                      label: str = "start eigensolve") -> spla.LinearOperator:
    """B⁻¹ for B SPD: a division for a diagonal B (a lumped mass matrix), else a factorisation."""
    n = B.shape[0]
    if sp.issparse(B) and B.nnz == np.count_nonzero(B.diagonal()):
        d = np.asarray(B.diagonal(), dtype=np.float64)
        return spla.LinearOperator((n, n), matvec=lambda v: v.ravel() / d, dtype=np.float64)
    op = backends.factorize(B, "spd", deadline=deadline,
                            label=f"{label}: factorisation of B").operator()
    return guarded(op, deadline, label)


def stoppable(fn, deadline: Deadline | None, stage: str, n: int, grace: bool = False):
    """``fn()`` in a forked worker killed at the end of the time limit (with ``grace``: halfway
    through the slack of the promise), when ``deadline`` is limited, the stage has at least
    WORKER_MIN unknowns and a fork is possible; ``fn()`` itself otherwise. OutOfTime when it was
    killed or refused a stage inside; SolverError for an exception inside the worker."""
    if (deadline is None or not deadline.limited or n < WORKER_MIN
            or not _stoppable.available()):
        return fn()
    if deadline.expired() and not grace:
        raise OutOfTime(stage, 0.0, n, deadline, "the time limit has passed")

    def marked():
        try:
            return ("done", fn())
        except OutOfTime as exc:
            return ("refused", (exc.stage, exc.needed, exc.n, exc.predicted))

    _, end, hard_at = deadline.ends()
    # a polish: into half the slack (the other half for the caller, largest() say)
    until = end + 0.5 * (hard_at - end) if grace else end
    report = _stoppable.Progress(4)
    backends.REPORT[:] = [report]          # the child's factorisations report here
    try:
        done, result = _stoppable.run(marked, until)
    finally:
        backends.REPORT.clear()
    if not done:
        why = "stopped at the time limit (its worker process was killed)"
        if report.writes:
            seconds, entries, flops, _ = report.read()
            why += (f" after its factorisation was predicted to take {seconds:.2g} s "
                    f"({entries:.3g} factor entries, {flops:.3g} flops)")
        raise OutOfTime(stage, 0.0, n, deadline, why)
    if isinstance(result, _stoppable.ChildError):
        raise SolverError(f"{stage} failed in its worker process: {result}")
    kind, value = result
    if kind == "refused":
        raise OutOfTime(value[0], value[1], value[2], deadline, value[3])
    return value

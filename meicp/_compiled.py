"""When the lean path's compiled loops (meicp._kernels, numba) are used, and the spg ascent
through them.

The first use of numba in a process costs 1–1.5 s here (its import, the set-up of its compiler
context, the load of the cached kernels), as much as some fifty thousand iterations of spg's
numpy loop, whose Python overhead (~30 µs a step) is what the kernels save. So the kernels are
loaded once they pay: when numba is imported already, when :func:`load` is asked for
(``solve_batch`` asks, and the benchmarks), or once spg's numpy loop has run
``LOAD_AFTER_ITERATIONS`` steps in this process (:func:`count_iterations`: a count, so that
when the switch happens does not depend on the clock). The environment variable
``MEICP_COMPILED`` overrides it: ``1`` loads them at the first use, ``0`` never. Before, and
without numba, everything runs as numpy code. ``import meicp`` never loads numba.

:func:`spg_ascent` is meicp._formulations.spg's iteration through the kernel: the same steps, the
time limit checked between chunks of about a millisecond of work.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

import numpy as np
import scipy.sparse as sp

from . import registry

#: spg's numpy loop runs this many steps in a process before the kernels are loaded
LOAD_AFTER_ITERATIONS = 50_000
#: work of one chunk of spg iterations between two looks at the clock (stored entries × steps)
CHUNK_WORK = 2_000_000
ENV = "MEICP_COMPILED"

_state: dict[str, Any] = {"kernels": None, "tried": False, "iterations": 0}


def kernels() -> ModuleType | None:
    """meicp._kernels when loaded (None before, and without numba); with MEICP_COMPILED=1 it
    loads them."""
    if _state["kernels"] is None and not _state["tried"] and (
            os.environ.get(ENV) == "1" or "numba" in sys.modules):
        load()
    return _state["kernels"]


def load() -> ModuleType | None:
    """Load the compiled kernels now (once; None without numba, or with MEICP_COMPILED=0)."""
    if not _state["tried"]:
        _state["tried"] = True
        if os.environ.get(ENV) != "0" and registry.installed("numba"):
            from . import _kernels
            _state["kernels"] = _kernels
    return _state["kernels"]


def count_iterations(steps: int) -> None:
    """spg's numpy loop ran ``steps`` more steps: load the kernels once they pay (module
    docstring)."""
    _state["iterations"] += int(steps)
    if _state["iterations"] >= LOAD_AFTER_ITERATIONS and _state["kernels"] is None:
        load()


# -- BLAS threads, without threadpoolctl's scan of the loaded libraries on every call ---------
_controller: dict[str, Any] = {}


@contextmanager
def blas_threads(limit: int | None) -> Iterator[None]:
    """threadpoolctl's ``threadpool_limits(limit, "blas")`` on a controller made once (a new one
    reads /proc/self/maps: 2 ms) and made again when new modules (and so possibly new BLAS
    libraries) were imported since."""
    if limit is None:
        yield
        return
    from threadpoolctl import ThreadpoolController
    if _controller.get("modules") != len(sys.modules):
        _controller["it"] = ThreadpoolController()
        _controller["modules"] = len(sys.modules)
    with _controller["it"].limit(limits=limit, user_api="blas"):
        yield


# -- the spg ascent through the kernel ------------------------------------------------------
def as_kernel_matrix(M) -> tuple:
    """(dense, indptr, indices, data) of meicp._kernels: a dense C-ordered array, or CSR."""
    empty_i = np.zeros(1, dtype=np.int32)
    if sp.issparse(M):
        M = sp.csr_matrix(M)
        return (np.zeros((0, 0)), M.indptr, M.indices, np.asarray(M.data, dtype=np.float64))
    return (np.ascontiguousarray(M, dtype=np.float64), empty_i, empty_i, np.zeros(1))


def is_identity(M) -> bool:
    """M is exactly the identity (its products are not formed)."""
    n = M.shape[0]
    if sp.issparse(M):
        M = sp.csr_matrix(M)
        return bool(M.nnz == n and np.array_equal(M.indices, np.arange(n))
                    and np.array_equal(M.indptr, np.arange(n + 1)) and np.all(M.data == 1.0))
    M = np.asarray(M)
    return bool(np.all(np.diagonal(M) == 1.0) and np.count_nonzero(M) == n)


def kernel_form(problem) -> tuple:
    """(A, B, B is I) of a problem in the kernel's form, made once per problem object."""
    form = problem.__dict__.get("_kernel_form")
    if form is None:
        identity = is_identity(problem.B)
        form = (as_kernel_matrix(problem.A),
                as_kernel_matrix(sp.csr_matrix((problem.n, problem.n)) if identity
                                 else problem.B), identity)
        problem.__dict__["_kernel_form"] = form
    return form


def spg_ascent(problem, x, *, tol, deadline, verbose, maxiter, memory, gamma, refresh):
    """meicp._formulations.spg's ``_ascend`` through the compiled kernel (same arguments, same
    result (λ, x, iterations, status, residual)); the deadline is looked at between chunks of
    about CHUNK_WORK stored entries × steps."""
    K = _state["kernels"]
    A, B, identity = kernel_form(problem)
    n = problem.n
    x = np.array(x, dtype=np.float64)
    ax, bx, g = np.empty(n), np.empty(n), np.empty(n)
    state, recent = np.zeros(7), np.zeros(max(int(memory), 1))
    K.start(A, B, identity, x, ax, bx, g, state, recent)
    stored = int(getattr(problem.A, "nnz", n * n)) + (0 if identity else
                                                      int(getattr(problem.B, "nnz", n * n)))
    chunk = maxiter if not deadline.limited else max(1, CHUNK_WORK // max(stored, 1))
    while True:
        status = K.ascend(A, B, identity, problem.free_idx, problem.comp_idx, problem.norm_A,
                          problem.norm_B, x, ax, bx, g, state, recent, float(tol), int(maxiter),
                          int(chunk), float(gamma), int(refresh))
        if status != K.RUNNING:
            break
        if deadline.expired():
            return float(state[0]), x, int(state[2]), "time limit", float(state[3])
    how = "converged" if status == K.CONVERGED else "iteration limit"
    return float(state[0]), x, int(state[2]), how, float(state[3])

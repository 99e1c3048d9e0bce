"""When the lean path's compiled loops (meicp._kernels, numba) are used, and the spg ascent
through them.

The first use of numba in a process (its import, the set-up of its compiler context, the load of
the cached kernels; docs/benchmarks/small.md, the first call) costs as much as some fifty thousand
iterations of spg's numpy loop, whose Python overhead (~30 µs a step) is what the kernels save. So
the kernels are loaded once they pay: when numba is imported already, when :func:`load` is asked
for (``solve_batch`` asks, and the benchmarks), or once spg's numpy loop has run
``LOAD_AFTER_ITERATIONS`` steps in this process (:func:`count_iterations`: a count, so that when
the switch happens does not depend on the clock). The environment variable ``MEICP_COMPILED``
overrides it: ``1`` loads them at the first use, ``0`` never. Before, and without numba, everything
runs as numpy code. ``import meicp`` never loads numba.

Compiling the kernels (once after an install or an upgrade: numba keeps them in its disk cache)
takes about a minute of CPU. A solve that reaches the threshold does not wait for it: the
compile runs in a background process (one per cache: a lock file) while the numpy code goes on,
and the kernels are loaded once it is done. A large ``solve_batch`` (WAIT_FROM problems or more)
and ``MEICP_COMPILED=1`` compile in the foreground instead, with a warning.

:func:`spg_ascent` is meicp._formulations.spg's iteration through the kernel: the same steps, the
time limit checked between chunks of about a millisecond of work.
"""
from __future__ import annotations

import hashlib
import logging
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import scipy.sparse as sp

from . import registry

log = logging.getLogger(__name__)

#: spg's numpy loop runs this many steps in a process before the kernels are loaded
LOAD_AFTER_ITERATIONS = 50_000
#: work of one chunk of spg iterations between two looks at the clock (stored entries × steps)
CHUNK_WORK = 2_000_000
#: solve_batch compiles cold kernels in the foreground from this many problems on
WAIT_FROM = 1000
#: a compile lock older than this (seconds) is taken to be left by a process that died
STALE_LOCK = 900
ENV = "MEICP_COMPILED"

_state: dict[str, Any] = {"kernels": None, "tried": False, "iterations": 0, "warming": None}


def kernels() -> ModuleType | None:
    """meicp._kernels when loaded (None before, and without numba); with MEICP_COMPILED=1 it
    loads them (compiling them first if need be)."""
    if _state["kernels"] is None and not _state["tried"]:
        if os.environ.get(ENV) == "1":
            load(wait=True)
        elif "numba" in sys.modules:
            load(wait=False)
    return _state["kernels"]


def load(wait: bool = True) -> ModuleType | None:
    """The compiled kernels, loaded now when numba's disk cache holds them; None without numba
    or with MEICP_COMPILED=0. When the cache is cold they are compiled here (``wait``) or in a
    background process, None being returned until it is done (module docstring)."""
    if _state["kernels"] is not None or _state["tried"]:
        return _state["kernels"]
    if os.environ.get(ENV) == "0" or not registry.installed("numba"):
        _state["tried"] = True
        return None
    try:
        from . import _kernels
        marker = cache_marker(_kernels)
    except (RuntimeError, OSError) as exc:     # numba found no writable cache directory
        log.warning("meicp: the compiled kernels are not used (%s); set NUMBA_CACHE_DIR to a "
                    "writable directory to use them", exc)
        _state["tried"] = True
        return None
    if not marker.exists():
        if not wait:
            _compile_in_background(marker)
            return None
        log.warning("meicp: compiling its kernels once (numba, about a minute of CPU); they "
                    "are kept in numba's disk cache")
        warm(_kernels)
    _state["kernels"], _state["tried"] = _kernels, True
    return _kernels


def count_iterations(steps: int) -> None:
    """spg's numpy loop ran ``steps`` more steps: load the kernels once they pay (module
    docstring)."""
    _state["iterations"] += int(steps)
    if _state["iterations"] >= LOAD_AFTER_ITERATIONS and _state["kernels"] is None:
        job = _state["warming"]
        if job is None or job.poll() is not None:
            load(wait=False)


def cache_marker(K: ModuleType) -> Path:
    """The file that says numba's cache holds these kernels for this source, numba, numpy and
    Python (beside the cache itself)."""
    import numba
    source = Path(str(K.__file__)).read_bytes()
    digest = hashlib.sha1(source + f"{numba.__version__} {np.__version__} "
                                   f"{sys.version}".encode()).hexdigest()[:16]
    where = getattr(getattr(K.spg_solve, "_cache", None), "_cache_path", None)
    folder = Path(where) if where else Path(str(K.__file__)).parent / "__pycache__"
    return folder / f"meicp-kernels-{digest}.ok"


def _compile_in_background(marker: Path) -> None:
    """Start the compile in a low-priority process, unless one runs already (its lock)."""
    if _state["warming"] is not None:
        return
    lock = marker.with_suffix(".lock")
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        if lock.exists() and time.time() - lock.stat().st_mtime > STALE_LOCK:
            lock.unlink()
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        os.close(fd)
    except OSError:                              # another process compiles: wait for it
        _state["warming"] = _Waiting(marker)
        return
    log.info("meicp: compiling its kernels in the background (once)")
    code = ("import os; os.nice(10); from meicp import _compiled as c; from meicp import "
            f"_kernels as K; c.warm(K); os.unlink({str(lock)!r})")
    _state["warming"] = subprocess.Popen([sys.executable, "-c", code],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class _Waiting:
    """A compile another process runs: done once the marker exists, or once its lock is gone
    or stale (then this process may compile in its turn)."""

    def __init__(self, marker: Path):
        self.marker, self.lock = marker, marker.with_suffix(".lock")

    def poll(self) -> int | None:
        try:
            stale = time.time() - self.lock.stat().st_mtime > STALE_LOCK
        except OSError:                          # no lock: that process finished or died
            stale = True
        if self.marker.exists() or stale:
            _state["warming"] = None
            return 0
        return None


def warm(K: ModuleType) -> None:
    """Compile every entry point of the kernels for the argument types meicp calls them with
    (into numba's disk cache), then write the cache marker."""
    from ._problem import MEiCP
    A = np.array([[2.0, 1.0, 0.0], [1.0, -1.0, 0.5], [0.0, 0.5, 1.0]])
    for B in (np.eye(3), np.diag([1.0, 2.0, 0.5])):
        p = MEiCP(A, B, [0])
        Ad, Bd = np.ascontiguousarray(p.A), np.ascontiguousarray(p.B)
        identity, _ = K.dense_checks(Ad, Bd, 10.0)
        sa, sb = p.scaled_norms
        K.spg_solve(K.lapack_addresses(), Ad, Bd, identity, p.free.copy(),
                    p.free_idx.astype(np.int64), p.comp_idx.astype(np.int64), p.scale_exponent,
                    sa, sb, p.norm_A, p.norm_B, 1e-10, 1e-6, -1, np.zeros(3), False, True, 10,
                    1e-4, 50, True, 1e-13, 1e-14, 1e-15, 6, 16, 50, 2, 1e-12)
        K.lam_accuracy(K.lapack_addresses(), Ad, Bd, identity, p.free.copy(),
                       p.comp_idx.astype(np.int64), p.norm_A, p.norm_B, 1.0, np.ones(3), 1e-6)
        K.dense_properties(K.lapack_addresses(), Ad, Bd, p.scale_exponent, 10.0, 100, 30)
        K.lam_accuracy_sparse(K.lapack_addresses(), as_kernel_matrix(sp.csr_matrix(A)),
                              as_kernel_matrix(sp.csr_matrix(B)), Ad, Bd, p.free.copy(),
                              p.comp_idx.astype(np.int64), p.norm_A, p.norm_B, 1.0, np.ones(3),
                              1e-6)
        K.spg_batch(K.lapack_addresses(), Ad[None], Bd[None], np.array([identity]),
                    p.free.copy()[None], np.array([p.scale_exponent]), np.array([sa]),
                    np.array([sb]), np.array([p.norm_A]), np.array([p.norm_B]), 1e-10, 1e-6, -1,
                    np.zeros((1, 3)), np.array([False]), True, 10, 1e-4, 50, True, 1e-13, 1e-14,
                    1e-15, 6, 16, 50, 2, 1e-12, 1e-6)
        K.enumerate_faces(K.lapack_addresses(), Ad, Bd, p.free_idx.astype(np.int64),
                          p.comp_idx.astype(np.int64), np.arange(2, dtype=np.int64),
                          bool(B[0, 0] == 1.0), True, 1e-9, p.norm_A, p.norm_B,
                          np.zeros(4, dtype=np.bool_), np.array([-np.inf]))
        from ._deadline import Deadline
        for q in (p, MEiCP(sp.csr_matrix(A), sp.csr_matrix(B), [0])):
            _state_kernels, _state["kernels"] = _state["kernels"], K
            try:
                spg_ascent(q, np.ones(3), tol=1e-10, deadline=Deadline.of(None), verbose=False,
                           maxiter=100, memory=10, gamma=1e-4, refresh=50)
            finally:
                _state["kernels"] = _state_kernels
    marker = cache_marker(K)
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.write_text("numba's cache holds meicp's kernels for this source and these versions\n")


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
    assert K is not None, "the compiled kernels are not loaded"
    A, B, identity = kernel_form(problem)
    n = problem.n
    x = np.array(x, dtype=np.float64)
    ax, bx, g = np.empty(n), np.empty(n), np.empty(n)
    state, recent = np.zeros(7), np.zeros(max(int(memory), 1))
    K.start(A, B, identity, x, ax, bx, g, state, recent)
    stored = int(getattr(problem.A, "nnz", n * n)) + (0 if identity else
                                                      int(getattr(problem.B, "nnz", n * n)))
    chunk = maxiter if not deadline.limited else max(1, CHUNK_WORK // max(stored, 1))
    if deadline.expired():          # as the numpy loop: not a step once the time is up
        return float(state[0]), x, int(state[2]), "time limit", float(state[3])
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

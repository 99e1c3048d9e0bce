"""A ctypes binding to Intel MKL PARDISO for real symmetric matrices (the `fast` extra).

MKL comes from the ``mkl`` wheel (``pip install "meicp[fast]"``, x86_64: about 1 GB on disk),
which puts ``libmkl_rt`` under ``sys.prefix/lib``; ``MEICP_MKL_RT`` may name the library instead.
The library is loaded when first asked for (:func:`available`, which meicp.factorize asks only
for a problem large enough to use PARDISO), so that ``import meicp`` does not load it; it then
takes the thread count the process's other BLAS has at that moment (``meicp.solve`` runs on one
BLAS thread), and later ``threadpool_limits`` blocks cap it like any BLAS.

Why a binding of our own rather than pypardiso, which wraps the same routine: its public
interface is factorise-and-solve for one matrix (it hashes the whole matrix and copies its index
arrays on every solve, three times the cost of a solve at 10⁵ unknowns, measured), with no
refactorisation on a fixed pattern and no inertia. The routine itself is PARDISO's stable C
interface, ``pardiso(pt, maxfct, mnum, mtype, phase, n, a, ia, ja, perm, nrhs, iparm, msglvl, b,
x, error)``, called here in its documented phases: 11 analysis (METIS nested dissection), 22
numerical factorisation, 33 solve, −1 release.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import glob
import os
import site
import sys
import weakref

import numpy as np
import scipy.sparse as sp

from ..._errors import BackendUnavailable, InputError, SolverError

#: PARDISO's matrix types used here
SPD, SYMMETRIC_INDEFINITE = 2, -2
#: the smallest pivot perturbation asked of PARDISO (1e-13: its own for SPD matrices)
LEAST_PERTURBATION = 13

_ERRORS = {-1: "input inconsistent", -2: "not enough memory", -3: "reordering problem",
           -4: "zero pivot, numerical factorisation or iterative refinement problem",
           -5: "unclassified (internal) error", -6: "reordering failed", -7: "diagonal matrix is "
           "singular", -8: "32-bit integer overflow", -9: "not enough memory for out-of-core",
           -10: "error opening out-of-core files", -11: "read/write error with out-of-core files"}


class PardisoError(SolverError):
    """PARDISO returned an error code (a zero pivot in SPD mode, -4, means: not positive
    definite)."""

    def __init__(self, code: int, phase: int):
        self.code = code
        super().__init__(f"MKL PARDISO error {code} in phase {phase}: "
                         f"{_ERRORS.get(code, 'unknown')}")


def _candidates():
    env = os.environ.get("MEICP_MKL_RT")
    if env:
        yield env
    for base in (sys.prefix, site.USER_BASE):
        yield from sorted(glob.glob(os.path.join(base, "lib", "libmkl_rt.so*")), key=len)
        yield from sorted(glob.glob(os.path.join(base, "Library", "bin", "mkl_rt*.dll")), key=len)
    found = ctypes.util.find_library("mkl_rt")
    if found:
        yield found


def _load():
    for path in _candidates():
        try:
            lib = ctypes.CDLL(path)
            fn = lib.pardiso
        except (OSError, AttributeError):
            continue
        p_int = ctypes.POINTER(ctypes.c_int32)
        fn.argtypes = [ctypes.c_void_p, p_int, p_int, p_int, p_int, p_int, ctypes.c_void_p,
                       ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, p_int, ctypes.c_void_p,
                       p_int, ctypes.c_void_p, ctypes.c_void_p, p_int]
        fn.restype = None
        return fn, path
    return None, None


_LOADED: list = []          # [(pardiso function or None, path or None)] once loaded


def _library():
    """(the pardiso function, the library's path), loaded on first use; (None, None) without MKL."""
    if not _LOADED:
        fn, path = _load()
        _LOADED.append((fn, path))
        if fn is not None:
            _threads_as_the_other_blas()
    return _LOADED[0]


def _threads_as_the_other_blas() -> None:
    """MKL loaded inside a threadpool_limits block is not capped by it: give it the thread
    count of the BLAS the block did cap (OpenBLAS here)."""
    from threadpoolctl import ThreadpoolController
    controller = ThreadpoolController()
    others = [lib.num_threads for lib in controller.lib_controllers
              if lib.user_api == "blas" and lib.internal_api != "mkl"]
    if others:
        controller.select(internal_api="mkl").limit(limits=min(others))


def available() -> bool:
    """Whether MKL PARDISO can be loaded (loading it the first time)."""
    return _library()[0] is not None


def _call(pt, mtype, phase, n, data, indptr, indices, iparm, b=None, x=None):
    err = ctypes.c_int32(0)
    one = ctypes.c_int32(1)
    nrhs = ctypes.c_int32(1 if b is None or b.ndim == 1 else b.shape[1])
    dummy = np.zeros(1)
    pardiso = _library()[0]
    pardiso(pt.ctypes.data, ctypes.byref(one), ctypes.byref(one),
            ctypes.byref(ctypes.c_int32(mtype)), ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(n)), data.ctypes.data, indptr.ctypes.data,
            indices.ctypes.data, None, ctypes.byref(nrhs), iparm.ctypes.data,
            ctypes.byref(ctypes.c_int32(0)), (dummy if b is None else b).ctypes.data,
            (dummy if x is None else x).ctypes.data, ctypes.byref(err))
    if err.value != 0:
        raise PardisoError(err.value, phase)


def _release(pt, mtype, n, data, indptr, indices, iparm):
    if pt.any():
        _call(pt, mtype, -1, n, data, indptr, indices, iparm)
        pt[:] = 0


def upper_csr(M) -> sp.csr_matrix:
    """The upper triangle of a symmetric matrix as CSR with sorted indices and every diagonal
    entry stored (PARDISO needs the diagonal present for symmetric types, zeros included)."""
    U = sp.triu(sp.csr_matrix(M), format="coo")
    n = M.shape[0]
    d = np.arange(n)
    U = sp.coo_matrix((np.concatenate([U.data, np.zeros(n)]),
                       (np.concatenate([U.row, d]), np.concatenate([U.col, d]))), shape=(n, n))
    U = U.tocsr()            # sums the added zeros into existing diagonal entries, keeps the rest
    U.sort_indices()
    return U


class Handle:
    """One PARDISO factorisation of a symmetric matrix given by its upper triangle ``U`` (CSR,
    sorted, full diagonal: :func:`upper_csr`). ``factor(values)`` refactorises on the same
    pattern, reusing the analysis (the fill-reducing ordering, most of the cost at 10⁶ unknowns)."""

    def __init__(self, U: sp.csr_matrix, mtype: int):
        if not available():
            raise BackendUnavailable("MKL PARDISO is not installed: pip install 'meicp[fast]'")
        self.n = U.shape[0]
        self.mtype = int(mtype)
        self.indptr = np.ascontiguousarray(U.indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(U.indices, dtype=np.int32)
        self.data = np.ascontiguousarray(U.data, dtype=np.float64)
        self.pt = np.zeros(64, dtype=np.int64)
        iparm = np.zeros(64, dtype=np.int32)
        iparm[0] = 1                 # the values below, not the defaults
        iparm[1] = 2                 # METIS nested dissection
        # pivot perturbation 10^-iparm[9]: MKL's 1e-8 for indefinite matrices (stable where
        # half the diagonal is zero), 1e-13 on request (refactor_less_perturbed) and for SPD
        iparm[9] = 8 if mtype == SYMMETRIC_INDEFINITE else LEAST_PERTURBATION
        if mtype == SYMMETRIC_INDEFINITE:
            # symmetric scaling and weighted matching (both congruences: the inertia stands).
            # Without them a 120×120 matrix with half its diagonal zero was solved with an error
            # of 7e2; with them, 1e-13; at 10⁶ unknowns of the lattice they cost nothing measurable
            iparm[10] = iparm[12] = 1
        iparm[17] = -1               # report the number of entries in the factors
        iparm[18] = -1               # report the factorisation's flops (MFLOP) after phase 11
        iparm[20] = 1                # Bunch–Kaufman 1×1 and 2×2 pivots (indefinite)
        iparm[34] = 1                # zero-based indices
        self.iparm = iparm
        self._finalizer = weakref.finalize(self, _release, self.pt, self.mtype, self.n, self.data,
                                           self.indptr, self.indices, self.iparm)
        _call(self.pt, self.mtype, 11, self.n, self.data, self.indptr, self.indices, self.iparm)

    def factor(self, values=None) -> None:
        """Numerical factorisation of the matrix (with new ``values`` on the same pattern)."""
        if values is not None:
            values = np.asarray(values, dtype=np.float64)
            if values.shape != self.data.shape:
                raise InputError(f"refactorisation needs {self.data.size} values on the same "
                                 "pattern, "
                                 f"got {values.size}")
            self.data[:] = values     # in place: the finalizer holds this array
        _call(self.pt, self.mtype, 22, self.n, self.data, self.indptr, self.indices, self.iparm)

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, dtype=np.float64)
        squeeze = b.ndim == 1
        b = np.asfortranarray(b.reshape(self.n, -1))
        x = np.empty_like(b, order="F")
        _call(self.pt, self.mtype, 33, self.n, self.data, self.indptr, self.indices, self.iparm, b,
              x)
        return x[:, 0].copy() if squeeze else np.ascontiguousarray(x)

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        """(positive, negative, zero) eigenvalue counts of the last factorised matrix (indefinite
        mode only), or None when pivots were perturbed (the counts are then those of a nearby
        matrix, not a proof)."""
        if self.mtype != SYMMETRIC_INDEFINITE or self.iparm[13] > 0:
            return None
        pos, neg = int(self.iparm[21]), int(self.iparm[22])
        return pos, neg, self.n - pos - neg

    @property
    def factor_entries(self) -> int:
        return int(self.iparm[17])

    @property
    def perturbed_pivots(self) -> int:
        """How many pivots the last factorisation perturbed (iparm 14)."""
        return int(self.iparm[13])

    @property
    def perturbation(self) -> int:
        """The pivot perturbation's exponent: pivots below 10^-p·‖A‖ are perturbed (iparm 10)."""
        return int(self.iparm[9])

    @perturbation.setter
    def perturbation(self, p: int) -> None:
        self.iparm[9] = p

    @property
    def factor_flops(self) -> float:
        """The numerical factorisation's floating-point operations, from the analysis."""
        return 1e6 * float(self.iparm[18])

    def release(self) -> None:
        self._finalizer()

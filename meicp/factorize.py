"""Sparse symmetric factorisations behind one interface: ``factorize(M, kind) -> Factor``.

A Factor has ``solve(b)``, ``operator()`` (a LinearOperator applying M⁻¹), ``inertia``
((positive, negative, zero) eigenvalue counts, or None where the back-end cannot prove them) and
``refactorize(M2)`` for a matrix with the same sparsity pattern. ``kind`` is "spd" (the caller
knows M is symmetric positive definite: PARDISO then takes a Cholesky factorisation and refuses
a matrix that is not, SuperLU does not check) or "symmetric" (any symmetric matrix: LDLᵀ with
the inertia, what shifted pencils A − σB and definiteness tests need).

Back-ends, chosen per problem (``backend=None``; the environment variable MEICP_FACTORIZATION
= superlu | pardiso forces one everywhere, e.g. to test the fallback):
  * "pardiso": MKL PARDISO (meicp._mkl_pardiso, the `fast` extra), METIS ordering; its analysis
    (the ordering) is kept, so a refactorisation on the same pattern skips it. At the `lattice`
    scene's K − σM, 10⁶ unknowns, one core: 124 M factor entries, analysis 6.6 s + factorisation
    6.5–8 s, a solve 0.4 s (0.2 s in Cholesky mode); SuperLU's factor has 2.5 times the entries.
  * "superlu": SciPy's SuperLU in symmetric mode (MMD on AᵀA + A, diagonal pivots): when it
    keeps the symmetric permutation the LU is an LDLᵀ in disguise (U = D·Lᵀ) and the signs of
    U's diagonal give the inertia (Sylvester). Always there; the inertia is read only when asked
    (reading U doubles the peak memory at 10⁶ unknowns).
Below PARDISO_MIN unknowns SuperLU is used even when PARDISO is installed. Measured on the
`lattice` scene's K − σM, one core, factorisation + inertia + 20 solves, SuperLU / PARDISO:
n = 440: 0.010 / 0.007 s; 2,400: 0.034 / 0.039 s; 4,830: 0.086 / 0.075 s; 9,800: 0.28 / 0.17 s;
24,648: 1.0 / 0.59 s; 99,224: 5.0 / 2.4 s (factor entries 22 M / 8.6 M). When a problem of at least
PARDISO_MIN unknowns falls back to SuperLU because PARDISO is not installed, the "meicp" logger says
so once.
"""
from __future__ import annotations

import logging
import os
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _mkl_pardiso as mkl_pardiso
from ._errors import BackendUnavailable, InputError, SolverError

KINDS = ("spd", "symmetric")
BACKENDS = ("superlu", "pardiso")
#: from this many unknowns PARDISO, when installed, beats SuperLU (measured: see the docstring)
PARDISO_MIN = 5_000
#: the environment variable that forces a back-end
ENV = "MEICP_FACTORIZATION"

log = logging.getLogger("meicp")
_said_fallback = False
_forced: str | None = None


class SingularMatrix(SolverError):
    """The matrix is exactly singular (SuperLU), or not positive definite in "spd" mode."""


def available() -> list[str]:
    """The back-ends that can run here."""
    return [b for b in BACKENDS if b != "pardiso" or mkl_pardiso.available()]


def choose(n: int, backend: str | None = None) -> str:
    """The back-end for an n×n matrix: ``backend`` if given, else the one :func:`forced` sets,
    else $MEICP_FACTORIZATION, else PARDISO from PARDISO_MIN unknowns when installed, else
    SuperLU (saying so once)."""
    global _said_fallback
    backend = backend or _forced or os.environ.get(ENV) or None
    if backend is not None:
        if backend not in BACKENDS:
            raise InputError(f"unknown factorisation back-end {backend!r}: choose one of "
                             f"{', '.join(BACKENDS)}")
        if backend == "pardiso" and not mkl_pardiso.available():
            raise BackendUnavailable("MKL PARDISO was asked for but is not installed: pip install "
                                     "'meicp[fast]'")
        return backend
    if n < PARDISO_MIN:
        return "superlu"
    if mkl_pardiso.available():
        return "pardiso"
    if not _said_fallback:
        _said_fallback = True
        log.warning("MKL PARDISO is not installed, so sparse factorisations use SciPy's SuperLU "
                    "(2-5x slower from 10^5 unknowns, 2-3x the memory); pip install 'meicp[fast]' "
                    "(Linux or Windows on x86_64) for the fast back-end.")
    return "superlu"


@contextmanager
def forced(backend: str | None):
    """Every factorisation in the block uses ``backend`` (None: the usual choice), e.g. to
    measure SuperLU and PARDISO side by side."""
    global _forced
    if backend is not None:
        choose(1, backend)          # an unknown or absent back-end fails here, not later
    previous, _forced = _forced, backend
    try:
        yield
    finally:
        _forced = previous


def factorize(M, kind: str = "symmetric", backend: str | None = None):
    """The factorisation of the sparse symmetric matrix M (see the module docstring)."""
    if kind not in KINDS:
        raise InputError(f"kind must be one of {KINDS}, got {kind!r}")
    name = choose(M.shape[0], backend)
    return PardisoFactor(M, kind) if name == "pardiso" else SuperLUFactor(M, kind)


class _Factor:
    n: int
    kind: str
    backend: str

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, matmat=self.solve,
                                   dtype=np.float64)

    def _same_pattern(self, M) -> sp.csr_matrix:
        M = sp.csr_matrix(M)
        M.sort_indices()
        if M.shape != (self.n, self.n) or not (np.array_equal(M.indptr, self._indptr)
                                                and np.array_equal(M.indices, self._indices)):
            raise InputError("refactorize needs a matrix with the same sparsity pattern as the "
                             "first one (explicit zeros included); factorize a new matrix instead")
        return M


class SuperLUFactor(_Factor):
    """SuperLU with symmetric pivoting; ``refactorize`` is a full factorisation (SciPy's SuperLU
    keeps no symbolic analysis), the pattern is still checked so that both back-ends agree."""
    backend = "superlu"

    def __init__(self, M, kind: str = "symmetric"):
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._indptr, self._indices = M.indptr.copy(), M.indices.copy()
        self._factor(M)

    def _factor(self, M):
        try:
            self.lu = spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                options=dict(SymmetricMode=True))
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SingularMatrix(str(exc)) from None
        self._inertia = False        # not read yet

    def refactorize(self, M) -> None:
        self._factor(self._same_pattern(M))

    def solve(self, b) -> np.ndarray:
        return self.lu.solve(np.asarray(b, dtype=np.float64))

    @property
    def inertia(self):
        if self._inertia is False:
            self._inertia = None
            if np.array_equal(self.lu.perm_r, self.lu.perm_c):
                d = self.lu.U.diagonal()
                tiny = np.finfo(float).eps * max(float(np.abs(d).max(initial=0.0)), 1e-300)
                self._inertia = (int((d > tiny).sum()), int((d < -tiny).sum()),
                                 int((np.abs(d) <= tiny).sum()))
        return self._inertia

    @property
    def factor_entries(self) -> int:
        return int(self.lu.L.nnz + self.lu.U.nnz - self.n)


class PardisoFactor(_Factor):
    """MKL PARDISO: Cholesky (kind "spd") or Bunch–Kaufman LDLᵀ with the inertia ("symmetric")."""
    backend = "pardiso"

    def __init__(self, M, kind: str = "symmetric"):
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._indptr, self._indices = M.indptr.copy(), M.indices.copy()
        # the upper triangle, and where its entries come from in M's data (for refactorisations)
        U, self._upper = _upper_triangle(M)
        mtype = mkl_pardiso.SPD if kind == "spd" else mkl_pardiso.SYMMETRIC_INDEFINITE
        self.handle = mkl_pardiso.Handle(U, mtype)
        self._factor()

    def _factor(self, values=None):
        try:
            self.handle.factor(values)
        except mkl_pardiso.PardisoError as exc:
            if exc.code == -4:
                why = ("the matrix is not positive definite (PARDISO: zero or negative pivot)"
                       if self.kind == "spd" else str(exc))
                raise SingularMatrix(why) from None
            raise

    def refactorize(self, M) -> None:
        M = self._same_pattern(M)
        values = np.zeros(self.handle.data.size)
        take = self._upper >= 0
        values[take] = M.data[self._upper[take]]
        self._factor(values)

    def solve(self, b) -> np.ndarray:
        return self.handle.solve(b)

    @property
    def inertia(self):
        if self.kind == "spd":
            return (self.n, 0, 0)     # the Cholesky factorisation succeeded
        return self.handle.inertia

    @property
    def factor_entries(self) -> int:
        return self.handle.factor_entries


def _upper_triangle(M: sp.csr_matrix):
    """(U, positions): the upper triangle of M (sorted CSR) as PARDISO takes it, every diagonal
    entry stored, and for each entry of U its index in M.data (−1 for a diagonal entry M does
    not store)."""
    n = M.shape[0]
    row = np.repeat(np.arange(n, dtype=np.int32), np.diff(M.indptr))
    upper = M.indices >= row
    if np.count_nonzero(M.indices == row) == n:     # the diagonal is stored: a selection
        counts = np.bincount(row[upper], minlength=n)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        pos = np.flatnonzero(upper)
        return sp.csr_matrix((M.data[pos], M.indices[pos], indptr), shape=(n, n)), pos
    U = mkl_pardiso.upper_csr(M)
    keys_m = row.astype(np.int64) * n + M.indices
    row_u = np.repeat(np.arange(n), np.diff(U.indptr))
    keys_u = row_u.astype(np.int64) * n + U.indices
    pos = np.minimum(np.searchsorted(keys_m, keys_u), keys_m.size - 1)   # keys_m is sorted
    return U, np.where(keys_m[pos] == keys_u, pos, -1)

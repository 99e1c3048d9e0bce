"""The factorisation interface, the back-end registry and the choice of a back-end.

A back-end is a :class:`Factor` subclass registered with :func:`register_backend`; its class
attributes are the facts that dispatch needs: ``name``, ``min_n`` (it is chosen from this many
unknowns when it is installed; among the back-ends that qualify, the one with the largest
``min_n``, the most specialised, wins), ``proves_definiteness`` (kind "spd" fails on a matrix that
is not positive definite, so a successful factorisation is a proof) and ``missing`` (what to
install, said once when a problem of its size falls back to another back-end). docs/sparse.md has
the measurements behind each back-end's ``min_n``.
"""
from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._errors import BackendUnavailable, InputError, SolverError

KINDS = ("spd", "symmetric")
#: the environment variable that forces a back-end everywhere (e.g. to test a fallback)
ENV = "MEICP_FACTORIZATION"

log = logging.getLogger("meicp")


class SingularMatrix(SolverError):
    """The matrix is exactly singular, or not positive definite in "spd" mode."""


class Factor:
    """One factorisation of a sparse symmetric matrix M (the base of every back-end).

    ``solve(b)`` applies M⁻¹; ``operator()`` is a LinearOperator doing it; ``inertia`` is
    (positive, negative, zero) eigenvalue counts, or None where the back-end cannot prove them;
    ``refactorize(M2)`` factorises a matrix with the same sparsity pattern (explicit zeros
    included), reusing what the back-end keeps of the first one; ``factor_entries`` is the
    number of entries in the factors.
    """
    #: the back-end's name (``factorize(M, backend=name)``, $MEICP_FACTORIZATION)
    name: ClassVar[str] = ""
    #: chosen from this many unknowns when installed (the largest qualifying min_n wins)
    min_n: ClassVar[int] = 0
    #: kind "spd" raises SingularMatrix on a matrix that is not positive definite
    proves_definiteness: ClassVar[bool] = False
    #: what to install to get it (said once when a problem of its size falls back)
    missing: ClassVar[str] = ""
    #: its name in messages
    title: ClassVar[str] = ""

    n: int
    kind: str

    def __init__(self, M: Any, kind: str = "symmetric") -> None:
        raise NotImplementedError

    @classmethod
    def available(cls) -> bool:
        """Whether the back-end can run here (its library is installed)."""
        return True

    @property
    def backend(self) -> str:
        return self.name

    def solve(self, b: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def refactorize(self, M: Any) -> None:
        raise NotImplementedError

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        return None

    @property
    def factor_entries(self) -> int:
        raise NotImplementedError

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, matmat=self.solve,
                                   dtype=np.float64)

    def _keep_pattern(self, M: sp.csr_matrix) -> None:
        self._indptr, self._indices = M.indptr.copy(), M.indices.copy()

    def _same_pattern(self, M: Any) -> sp.csr_matrix:
        M = sp.csr_matrix(M)
        M.sort_indices()
        if M.shape != (self.n, self.n) or not (np.array_equal(M.indptr, self._indptr)
                                                and np.array_equal(M.indices, self._indices)):
            raise InputError("refactorize needs a matrix with the same sparsity pattern as the "
                             "first one (explicit zeros included); factorize a new matrix instead")
        return M


_BACKENDS: dict[str, type[Factor]] = {}
_said_missing: set[str] = set()
_forced: str | None = None


def register_backend(cls: type[Factor]) -> type[Factor]:
    """Class decorator: register ``cls`` as the back-end ``cls.name``."""
    if not cls.name:
        raise TypeError(f"{cls.__name__} needs a name to be registered as a back-end")
    _BACKENDS[cls.name] = cls
    return cls


def unregister_backend(name: str) -> None:
    """Remove back-end ``name`` (a stand-in registered by a test)."""
    _BACKENDS.pop(name, None)


@contextmanager
def registered_backend(cls: type[Factor]) -> Iterator[type[Factor]]:
    """Back-end ``cls`` registered for the block only."""
    if cls.name in _BACKENDS:
        raise ValueError(f"back-end {cls.name!r} is registered already")
    register_backend(cls)
    try:
        yield cls
    finally:
        unregister_backend(cls.name)


def backends() -> dict[str, type[Factor]]:
    """Every registered back-end, by name (installed or not)."""
    return dict(_BACKENDS)


def available() -> list[str]:
    """The back-ends that can run here."""
    return [name for name, cls in _BACKENDS.items() if cls.available()]


def get(name: str) -> type[Factor]:
    """The back-end ``name``: InputError when none is registered by that name,
    BackendUnavailable when it is not installed."""
    if name not in _BACKENDS:
        raise InputError(f"unknown factorisation back-end {name!r}: choose one of "
                         f"{', '.join(_BACKENDS)}")
    cls = _BACKENDS[name]
    if not cls.available():
        raise BackendUnavailable(f"the factorisation back-end {name!r} was asked for but is not "
                                 f"installed: {cls.missing}")
    return cls


def choose(n: int, backend: str | None = None) -> str:
    """The back-end for an n×n matrix: ``backend`` if given, else the one :func:`forced` sets,
    else $MEICP_FACTORIZATION, else the installed back-end with the largest ``min_n`` <= n (a
    better one that is not installed is named once through the "meicp" logger)."""
    backend = backend or _forced or os.environ.get(ENV) or None
    if backend is not None:
        return get(backend).name
    # availability is asked only of the back-ends that qualify by size: a library is not
    # loaded for a problem too small to use it
    qualify = sorted((cls for cls in _BACKENDS.values() if cls.min_n <= n),
                     key=lambda cls: cls.min_n, reverse=True)
    for cls in qualify:
        if cls.available():
            return cls.name
        if cls.name not in _said_missing:
            _said_missing.add(cls.name)
            log.warning("%s is not installed, so factorisations of this size (n = %d) use the "
                        "next back-end; %s", cls.title or cls.name, n, cls.missing)
    raise BackendUnavailable(f"no factorisation back-end is installed for n = {n}")


@contextmanager
def forced(backend: str | None) -> Iterator[None]:
    """Every factorisation in the block uses ``backend`` (None: the usual choice), e.g. to
    measure two back-ends side by side."""
    global _forced
    if backend is not None:
        get(backend)               # an unknown or absent back-end fails here, not later
    previous, _forced = _forced, backend
    try:
        yield
    finally:
        _forced = previous


def factorize(M: Any, kind: str = "symmetric", backend: str | None = None) -> Factor:
    """The factorisation of the sparse symmetric matrix M.

    Parameters
    ----------
    M : sparse matrix
        Symmetric, n×n.
    kind : {"spd", "symmetric"}
        "spd": the caller knows M is symmetric positive definite (a back-end that
        ``proves_definiteness`` then refuses a matrix that is not); "symmetric": any symmetric
        matrix, LDLᵀ with the inertia where the back-end gives it.
    backend : str, optional
        A registered back-end's name; by default :func:`choose` picks one by size.

    Returns
    -------
    Factor

    Raises
    ------
    SingularMatrix
        M is exactly singular, or not positive definite in "spd" mode on a back-end that checks.
    """
    if kind not in KINDS:
        raise InputError(f"kind must be one of {KINDS}, got {kind!r}")
    return get(choose(M.shape[0], backend))(M, kind)

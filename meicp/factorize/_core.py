"""The factorisation interface, the back-end registry and the choice of a back-end.

A back-end is a :class:`Factor` subclass registered with :func:`register_backend`; its class
attributes are the facts that dispatch needs: ``name``, ``min_n`` (it is chosen from this many
unknowns when it is installed; among the back-ends that qualify, the one with the largest
``min_n``, the most specialised, wins), ``proves_definiteness`` (kind "spd" fails on a matrix that
is not positive definite, so a successful factorisation is a proof) and ``missing`` (what to
install, said once when a problem of its size falls back to another back-end). docs/sparse.md has
the measurements behind each back-end's ``min_n``.

Prediction (docs/time-limits.md): a back-end that can tell a factorisation's cost before doing it
declares ``predicts = True`` and implements :meth:`Factor.analyse`, its symbolic analysis
(PARDISO's phase 11; for SuperLU its own ordering and the symbolic column counts of that
ordering): the factor's entries and flops, turned into seconds by ``cost`` (per flop, per entry,
fixed; measured here) times the speed measured on this process's factorisations so far. Given a
limited ``deadline``, :func:`factorize` analyses first and starts the numerical factorisation
only when its predicted seconds fit, raising meicp._deadline.OutOfTime with the prediction
otherwise; a back-end that cannot predict is started only while the deadline has not expired.

Over 400 lines: one concern, the seam where a back-end plugs in: the Factor base class with its
traits and its cost model, the registry, the choice of a back-end and the factorisation under a
deadline; nearly half of the lines are the numpydoc sections of these public names.
"""
from __future__ import annotations

import logging
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._deadline import Deadline, OutOfTime
from .._errors import BackendUnavailable, InputError, SolverError
from ._prediction import Analysis, Prediction

KINDS = ("spd", "symmetric")
#: the environment variable that forces a back-end everywhere (e.g. to test a fallback)
ENV = "MEICP_FACTORIZATION"

log = logging.getLogger("meicp")

#: the measured speed (seconds taken / seconds predicted) is kept within these bounds
SPEED_RANGE = (0.5, 8.0)
#: factorisations shorter than this (predicted) say more about overheads than about speed
LEARN_MIN_SECONDS = 0.05


class SingularMatrix(SolverError):
    """The matrix is exactly singular, or not positive definite in "spd" mode.

    Parameters
    ----------
    message : str
        Which back-end refused which matrix, and why.
    """


class Factor:
    """One factorisation of a sparse symmetric matrix M (the base of every back-end).

    ``solve(b)`` applies M⁻¹; ``operator()`` is a LinearOperator doing it; ``inertia`` is
    (positive, negative, zero) eigenvalue counts, or None where the back-end cannot prove them;
    ``refactorize(M2)`` factorises a matrix with the same sparsity pattern (explicit zeros
    included), reusing what the back-end keeps of the first one; ``factor_entries`` is the
    number of entries in the factors. Made by :func:`factorize`, not directly.

    Parameters
    ----------
    M : sparse matrix
        Symmetric, n×n.
    kind : {"spd", "symmetric"}
        As in :func:`factorize`.

    Attributes
    ----------
    name : str
        The back-end's name (``factorize(M, backend=name)``, $MEICP_FACTORIZATION); a class
        attribute, as are the traits below.
    min_n : int
        Chosen from this many unknowns when installed (the largest qualifying min_n wins).
    proves_definiteness : bool
        Kind "spd" raises SingularMatrix on a matrix that is not positive definite.
    missing : str
        What to install to get it (said once when a problem of its size falls back).
    title : str
        Its name in messages.
    predicts : bool
        :meth:`analyse` predicts the factorisation's cost from its symbolic analysis.
    cost : tuple of 4 float
        Seconds per flop, per factor entry, per row and fixed, at speed 1
        (docs/time-limits.md).
    analysis_cost : tuple of 2 float or None
        Seconds of the symbolic analysis per stored entry and per row, at speed 1 (None: it is
        not predictable, and :meth:`analyse` runs it where it can be stopped).
    solve_cost : tuple of 2 float
        Seconds of one solve (forward and back substitution) per factor entry and per row.
    speed : float
        Seconds taken / seconds predicted on this process's factorisations (the machine's
        load), learnt per back-end.
    n : int
        The order of M.
    kind : str
        "spd" or "symmetric".
    prediction : Prediction or None
        The prediction it was started on (None: made without one).
    """
    name: ClassVar[str] = ""
    min_n: ClassVar[int] = 0
    proves_definiteness: ClassVar[bool] = False
    missing: ClassVar[str] = ""
    title: ClassVar[str] = ""
    predicts: ClassVar[bool] = False
    cost: ClassVar[tuple[float, float, float, float]] = (0.0, 0.0, 0.0, 0.0)
    analysis_cost: ClassVar[tuple[float, float] | None] = None
    solve_cost: ClassVar[tuple[float, float]] = (0.0, 0.0)
    speed: ClassVar[float] = 1.0

    n: int
    kind: str
    prediction: Prediction | None = None

    def __init__(self, M: Any, kind: str = "symmetric") -> None:
        raise NotImplementedError

    @classmethod
    def analyse(cls, M: Any, kind: str = "symmetric", deadline: Deadline | None = None,
                label: str = "a sparse factorisation", grace: bool = False) -> Analysis:
        """The symbolic analysis of M, with its prediction where the back-end makes one.

        A back-end that ``predicts`` overrides this; by default there is no prediction, and
        :meth:`Analysis.factor` factorises from scratch.

        Parameters
        ----------
        M : sparse matrix
            Symmetric, n×n.
        kind : {"spd", "symmetric"}
            As in :func:`factorize`.
        deadline : meicp.Deadline, optional
            With a limit, the analysis itself starts only when its own prediction fits (or
            runs where it can be stopped).
        label : str
            What the factorisation is for, in a refusal's message.
        grace : bool
            The analysis may end in the slack of the promise.

        Returns
        -------
        Analysis
            Ready for its numerical factorisation.

        Raises
        ------
        OutOfTime
            The analysis would not fit in ``deadline``.
        """
        return Analysis(cls, M, kind)

    @classmethod
    def _from_analysis(cls, analysis: Analysis) -> "Factor":
        return cls(analysis.M, analysis.kind)

    @classmethod
    def require_analysis(cls, M: Any, deadline: Deadline | None, label: str,
                         grace: bool = False) -> None:
        """Raise OutOfTime unless the symbolic analysis of M fits in ``deadline``.

        The analysis (an ordering) is predicted about linear in the entries, with
        ``analysis_cost``; nothing is checked without a limit or without ``analysis_cost``.

        Parameters
        ----------
        M : sparse matrix
            The matrix to analyse.
        deadline : meicp.Deadline or None
            The clock.
        label : str
            What the factorisation is for, in the message.
        grace : bool
            The analysis may end in the slack of the promise.

        Raises
        ------
        OutOfTime
            The analysis would not fit.
        """
        if deadline is None or not deadline.limited or cls.analysis_cost is None:
            return
        per_entry, per_row = cls.analysis_cost
        seconds = (per_entry * M.nnz + per_row * M.shape[0]) * cls.speed
        deadline.require_seconds(seconds, f"{label} (its symbolic analysis)", M.shape[0],
                                 f"{M.nnz:.3g} stored entries", grace=grace)

    @classmethod
    def predicted_seconds(cls, flops: float, entries: float, n: int) -> float:
        """Seconds of a numerical factorisation with these figures, at the speed measured so far.

        Parameters
        ----------
        flops : float
            Floating-point operations of the factorisation.
        entries : float
            Entries of the factor(s).
        n : int
            Rows.

        Returns
        -------
        float
            ``cost`` · (flops, entries, n, 1) × ``speed``.
        """
        per_flop, per_entry, per_row, fixed = cls.cost
        return (per_flop * flops + per_entry * entries + per_row * n + fixed) * cls.speed

    @classmethod
    def learn(cls, prediction: Prediction, seconds: float) -> None:
        """Follow the machine's speed: a slower run is believed at once, a faster one halfway.

        Parameters
        ----------
        prediction : Prediction
            What the factorisation was predicted to take.
        seconds : float
            What it took (a prediction below LEARN_MIN_SECONDS teaches nothing).
        """
        model = prediction.seconds / cls.speed
        if model < LEARN_MIN_SECONDS:
            return
        lo, hi = SPEED_RANGE
        ratio = seconds / model
        speed = ratio if ratio > cls.speed else 0.5 * (cls.speed + ratio)
        cls.speed = min(max(speed, lo), hi)

    def solve_seconds(self) -> float:
        """Predicted seconds of one solve with this factor.

        Returns
        -------
        float
            ``solve_cost`` · (factor entries, n) × ``speed``.
        """
        per_entry, per_row = self.solve_cost
        return (per_entry * self.factor_entries + per_row * self.n) * type(self).speed

    @classmethod
    def available(cls) -> bool:
        """Whether the back-end can run here (its library is installed).

        Returns
        -------
        bool
            True when it can factorise in this process.
        """
        return True

    @property
    def backend(self) -> str:
        """The name of the back-end that made this factor."""
        return self.name

    def solve(self, b: np.ndarray) -> np.ndarray:
        """M⁻¹b, from the factors.

        Parameters
        ----------
        b : ndarray
            A right-hand side of length n, or n×k of them.

        Returns
        -------
        ndarray
            The solution(s), of b's shape.
        """
        raise NotImplementedError

    def refactorize(self, M: Any) -> None:
        """Factorise M in place of the first matrix, with the same sparsity pattern.

        Parameters
        ----------
        M : sparse matrix
            Of the first matrix's sparsity pattern (explicit zeros included).

        Raises
        ------
        InputError
            M has another pattern: factorize a new matrix instead.
        SingularMatrix
            As in :func:`factorize`.
        """
        raise NotImplementedError

    def refactorize_within(self, M: Any, deadline: Deadline | None, label: str,
                           grace: bool = False) -> None:
        """:meth:`refactorize` when the first factorisation's prediction fits in ``deadline``.

        The same pattern has the same cost, so the first prediction holds; the time taken
        teaches the back-end the machine's speed.

        Parameters
        ----------
        M : sparse matrix
            Of the first matrix's sparsity pattern.
        deadline : meicp.Deadline or None
            The clock (None, or no limit: refactorise at once).
        label : str
            What the factorisation is for, in the refusal's message.
        grace : bool
            It may end in the slack of the promise.

        Raises
        ------
        OutOfTime
            The limit has passed, or the prediction does not fit (nothing was factorised).
        """
        p = self.prediction
        if deadline is not None and deadline.limited:
            if deadline.expired():
                raise OutOfTime(label, 0.0, self.n, deadline, "the time limit has passed")
            if p is not None:
                seconds = type(self).predicted_seconds(p.flops, p.entries, p.n)
                deadline.require_seconds(seconds, label, p.n, str(p), grace=grace)
        t = time.perf_counter()
        self.refactorize(M)
        if p is not None:
            type(self).learn(p, time.perf_counter() - t)

    @property
    def inertia(self) -> tuple[int, int, int] | None:
        """(positive, negative, zero) eigenvalue counts of M, or None where the back-end cannot
        prove them."""
        return None

    @property
    def factor_entries(self) -> int:
        """The number of entries in the factors."""
        raise NotImplementedError

    @property
    def perturbed(self) -> bool:
        """Whether the factorisation perturbed small pivots (its solves are then those of a
        nearby matrix, refined; a back-end that never perturbs says False)."""
        return False

    def refactor_less_perturbed(self) -> bool:
        """Factorise the same matrix again with smaller pivot perturbations, in place.

        A shift near an eigenvalue makes a matrix nearly singular by design; pivots perturbed
        at the default size then cap the accuracy of shift-invert eigenpairs. Less perturbation
        is less stable on other matrices, so the caller keeps whichever result is better.

        Returns
        -------
        bool
            Whether it refactorised (False: nothing was perturbed, or the back-end cannot).
        """
        return False

    def operator(self) -> spla.LinearOperator:
        """M⁻¹ as a LinearOperator (for Krylov and shift-invert eigensolvers).

        Returns
        -------
        scipy.sparse.linalg.LinearOperator
            n×n, float64, applying :meth:`solve` to vectors and blocks.
        """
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
    """Class decorator: register ``cls`` as the back-end ``cls.name``.

    Parameters
    ----------
    cls : type of Factor
        The back-end, its traits set as class attributes.

    Returns
    -------
    type of Factor
        ``cls`` itself.

    Raises
    ------
    TypeError
        ``cls`` has no ``name``.
    """
    if not cls.name:
        raise TypeError(f"{cls.__name__} needs a name to be registered as a back-end")
    _BACKENDS[cls.name] = cls
    return cls


def unregister_backend(name: str) -> None:
    """Remove back-end ``name`` (a stand-in registered by a test).

    Parameters
    ----------
    name : str
        The back-end's name; an unknown name is ignored.
    """
    _BACKENDS.pop(name, None)


@contextmanager
def registered_backend(cls: type[Factor]) -> Iterator[type[Factor]]:
    """Back-end ``cls`` registered for the block only.

    Parameters
    ----------
    cls : type of Factor
        The back-end; its name must not be registered already.

    Yields
    ------
    type of Factor
        ``cls``, registered until the block ends.

    Raises
    ------
    ValueError
        A back-end of that name is registered already.
    """
    if cls.name in _BACKENDS:
        raise ValueError(f"back-end {cls.name!r} is registered already")
    register_backend(cls)
    try:
        yield cls
    finally:
        unregister_backend(cls.name)


def backends() -> dict[str, type[Factor]]:
    """Every registered back-end, by name (installed or not).

    Returns
    -------
    dict of str to type of Factor
        A copy of the registry.
    """
    return dict(_BACKENDS)


def available() -> list[str]:
    """The back-ends that can run here.

    Returns
    -------
    list of str
        The names of the registered back-ends that are installed, in registration order.
    """
    return [name for name, cls in _BACKENDS.items() if cls.available()]


def get(name: str) -> type[Factor]:
    """The back-end registered as ``name``, when it is installed.

    Parameters
    ----------
    name : str
        A registered back-end's name.

    Returns
    -------
    type of Factor
        Its class.

    Raises
    ------
    InputError
        No back-end is registered by that name.
    BackendUnavailable
        It is not installed (the message says what to install).
    """
    if name not in _BACKENDS:
        raise InputError(f"unknown factorisation back-end {name!r}: choose one of "
                         f"{', '.join(_BACKENDS)}")
    cls = _BACKENDS[name]
    if not cls.available():
        raise BackendUnavailable(f"the factorisation back-end {name!r} was asked for but is not "
                                 f"installed: {cls.missing}")
    return cls


def choose(n: int, backend: str | None = None) -> str:
    """The back-end for an n×n matrix.

    ``backend`` if given, else the one :func:`forced` sets, else $MEICP_FACTORIZATION, else the
    installed back-end with the largest ``min_n`` <= n (a better one that is not installed is
    named once through the "meicp" logger).

    Parameters
    ----------
    n : int
        The matrix's order.
    backend : str, optional
        A back-end asked for by name.

    Returns
    -------
    str
        The back-end's name.

    Raises
    ------
    InputError
        An unknown back-end was asked for.
    BackendUnavailable
        The back-end asked for is not installed, or none is installed for n.
    """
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
    """Every factorisation in the block uses ``backend``, e.g. to measure two side by side.

    Parameters
    ----------
    backend : str or None
        A back-end's name; None: the usual choice.

    Yields
    ------
    None
        While the block runs; the previous choice is restored after it.

    Raises
    ------
    InputError, BackendUnavailable
        As in :func:`get`, before the block starts.
    """
    global _forced
    if backend is not None:
        get(backend)               # an unknown or absent back-end fails here, not later
    previous, _forced = _forced, backend
    try:
        yield
    finally:
        _forced = previous


def factorize(M: Any, kind: str = "symmetric", backend: str | None = None, *,
              deadline: Deadline | None = None, label: str = "a sparse factorisation",
              grace: bool = False) -> Factor:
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
    deadline : meicp.Deadline, optional
        With a limit: the symbolic analysis first, and the numerical factorisation only when
        its predicted seconds fit (:meth:`meicp.Deadline.require_seconds`).
    label : str
        What the factorisation is for, in the refusal's message.
    grace : bool
        The factorisation may end in the slack of the promise (the final polish of a pair).

    Returns
    -------
    Factor
        The factorisation, from the chosen back-end.

    Raises
    ------
    SingularMatrix
        M is exactly singular, or not positive definite in "spd" mode on a back-end that checks.
    OutOfTime
        The predicted factorisation does not fit in ``deadline`` (nothing was factorised).
    """
    if kind not in KINDS:
        raise InputError(f"kind must be one of {KINDS}, got {kind!r}")
    cls = get(choose(M.shape[0], backend))
    if (deadline is not None and deadline.limited and cls.analysis_cost is None
            and not (backend or _forced or os.environ.get(ENV))):
        cls = _quickly_predicted(cls)
    analysis = analysed(cls, M, kind, deadline, label, grace)
    if analysis is None:
        return cls(M, kind)
    return start_predicted(analysis, deadline, label, grace)


def predicting_backend(n: int) -> type[Factor]:
    """The back-end whose analysis predicts a factorisation of n unknowns under a time limit.

    The one :func:`choose` picks, or, when its analysis is itself unpredictable and no back-end
    is forced, one whose analysis is (:func:`_quickly_predicted`).

    Parameters
    ----------
    n : int
        The matrix's order.

    Returns
    -------
    type of Factor
        The back-end's class.
    """
    cls = get(choose(n))
    if cls.analysis_cost is None and not (_forced or os.environ.get(ENV)):
        cls = _quickly_predicted(cls)
    return cls


def _quickly_predicted(cls: type[Factor]) -> type[Factor]:
    """Under a time limit, a back-end whose analysis is itself predictable in place of ``cls``,
    whose analysis is not (SuperLU's ordering: run in a worker, and its symbolic counts load
    numba the first time): PARDISO's phase 11 is cheap and predictable, and its factorisation
    is as fast as SuperLU's at those sizes (docs/time-limits.md has the figures)."""
    for other in _BACKENDS.values():
        if other.predicts and other.analysis_cost is not None and other.available():
            return other
    return cls


def analysed(cls: type[Factor], M: Any, kind: str, deadline: Deadline | None, label: str,
             grace: bool = False) -> Analysis | None:
    """The analysis of M by back-end ``cls`` for a factorisation under ``deadline``.

    Parameters
    ----------
    cls : type of Factor
        The back-end.
    M : sparse matrix
        Symmetric, n×n.
    kind : {"spd", "symmetric"}
        As in :func:`factorize`.
    deadline : meicp.Deadline or None
        The clock.
    label : str
        What the factorisation is for, in a refusal's message.
    grace : bool
        The factorisation may end in the slack of the promise.

    Returns
    -------
    Analysis or None
        None when no prediction is needed (no limit, or a factorisation that fits even if
        nothing of M were sparse).

    Raises
    ------
    OutOfTime
        The limit has passed, or the analysis itself cannot fit.
    """
    if deadline is None or not deadline.limited:
        return None
    n = M.shape[0]
    if deadline.expired():
        raise OutOfTime(label, 0.0, n, deadline, "the time limit has passed")
    if deadline.fits_seconds(cls.predicted_seconds(n ** 3 / 3.0, n * (n + 1) / 2.0, n), grace):
        return None
    return cls.analyse(M, kind, deadline, label, grace)


#: where a worker process reports its last prediction (meicp._operators.stoppable sets it
#: before a fork: a killed worker's refusal can still say what was predicted)
REPORT: list = []


def start_predicted(analysis: Analysis, deadline: Deadline | None, label: str,
                    grace: bool = False) -> Factor:
    """The numerical factorisation of ``analysis`` when its prediction fits in ``deadline``.

    The time it took teaches the back-end the machine's speed.

    Parameters
    ----------
    analysis : Analysis
        A symbolic analysis (its prediction, if any, is checked).
    deadline : meicp.Deadline or None
        The clock.
    label : str
        What the factorisation is for, in a refusal's message.
    grace : bool
        It may end in the slack of the promise.

    Returns
    -------
    Factor
        The factorisation.

    Raises
    ------
    OutOfTime
        The prediction does not fit (nothing was factorised).
    """
    p = analysis.prediction
    if p is not None and REPORT:
        REPORT[0].write(np.array([p.seconds, p.entries, p.flops, p.n]))
    if deadline is not None and p is not None:
        deadline.require_seconds(p.seconds, label, p.n, str(p), grace=grace)
    t = time.perf_counter()
    factor = analysis.factor()
    if p is not None:
        seconds = time.perf_counter() - t
        log.debug("%s: %s, predicted %.3g s, took %.3g s", label, p, p.seconds, seconds)
        analysis.cls.learn(p, seconds)
    return factor

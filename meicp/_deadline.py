"""One clock for a solve with a time limit, handed down to every stage.

``solve(time_limit=T)`` promises to end within ``promise(T)`` = max(1.5·T, T + 1 s) of the call.
It makes one :class:`Deadline` at the call and passes it (or a part of it, :meth:`Deadline.before`,
:meth:`Deadline.within`) to each stage: the start eigensolve, the method's iterations, each polish
face, IPOPT's set-up and first iteration. Iterations check :meth:`Deadline.expired` between steps.
A stage that cannot be interrupted is predicted from the problem itself before it starts
(docs/time-limits.md): a sparse factorisation from its back-end's own symbolic analysis
(meicp.factorize: PARDISO's phase 11, SuperLU's ordering and its symbolic counts), checked with
:meth:`Deadline.require_seconds`; a stage that cannot be predicted (IPOPT's first iteration, a
minimum-degree ordering, PARDISO's analysis of a pattern that fills in) runs in a forked worker
killed at the limit (meicp._stoppable). What is left of the older size models (:data:`MODELS`,
fitted on the lattice) only splits the clock between a method and its polish and gates
Clarabel's first QP and largest()'s eigen bound.

A stage that does not fit raises :class:`OutOfTime` (with its prediction and what it was
predicted from): solve() then returns the best judged pair so far or, with none, a "time_limit"
Solution whose message says what the first stage needed.

Over 400 lines: one concern, the clock every stage of a solve runs on (its parts, what fits
and the speed it learns), with the size models it is checked against; about half the lines are
the numpydoc sections of Deadline's methods.
"""
from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager

#: the stages whose cost is estimated before they start: seconds = c · n^p (scaled by nnz/n over
#: the lattice's 10.9) at speed 1. The machine's load moved these figures 2–4× within the hour
#: (the speed factor of :meth:`Deadline.timed` follows it).
#: "eigensolve": the start eigensolve (shift-invert with one sparse factorisation, or AMG +
#: LOBPCG): 0.11 s at n = 3,840, 0.3–2.3 s at 15,680, 2.2–3.1 s at 35,520, 0.6–5.8 s at 99,200
#: (model: 0.03, 0.17, 0.45, 1.6 s);
#: "face": one polish face (a factorisation and a few Krylov solves): 0.28, 0.35, 1.0, 0.9–4.4 s;
#: "ipopt_first": IPOPT's set-up and first iteration (MUMPS analysis and factorisation of the KKT
#: system) in its variables: 0.03 s at 3,840, 0.6 s at 15,680, 2.2–2.8 s at 35,520, 20 s at 99,200
#: (model: 0.04, 0.6, 2.6, 18 s);
#: "qp_first": Clarabel's set-up and first interior-point iterations (its time_limit is checked
#: between iterations only): at 99,200, 0.6 s to build and 2.5 s past a time limit of 2.5 s (3 s).
MODELS = {
    "eigensolve": (1.6e-6, 1.2),
    "face": (1.6e-6, 1.2),
    "ipopt_first": (1.0e-8, 1.85),
    "qp_first": (3.0e-6, 1.2),
}
#: below this estimate a stage always starts (dense LAPACK on small problems: milliseconds)
NEGLIGIBLE = 1e-3
#: the measured speed factor is kept within these bounds (one noisy stage should not stop all)
SPEED_RANGE = (0.5, 8.0)
#: a stage allowed into the slack (the polish that turns the best pair into an answer) starts
#: when GRACE_MARGIN × its estimate fits before the promise
GRACE_MARGIN = 1.5


def stored_entries(problem) -> int | None:
    """nnz of the problem's A (None when dense): what the estimates scale with beyond n."""
    return int(problem.A.nnz) if hasattr(problem.A, "nnz") else None


def promise(time_limit: float) -> float:
    """The wall time solve(time_limit=T) ends within: max(1.5·T, T + 1 s)."""
    return max(1.5 * time_limit, time_limit + 1.0)


def estimate(stage: str, n: int, nnz: int | None = None, speed: float = 1.0) -> float:
    """Estimated seconds of ``stage`` (a key of MODELS) at n unknowns and nnz stored entries
    (default ~11 per row, the lattice's)."""
    c, p = MODELS[stage]
    per_row = 10.9 if nnz is None else max(nnz / max(n, 1), 1.0)
    return c * float(n) ** p * per_row / 10.9 * speed


class OutOfTime(Exception):
    """A stage that would not fit in what is left of the time limit (not started). ``needed`` is
    its predicted seconds and ``predicted`` what the prediction was made from (a back-end's
    symbolic analysis, say), both in the message."""

    def __init__(self, stage: str, needed: float, n: int, deadline: "Deadline",
                 predicted: str = ""):
        self.stage, self.needed, self.n, self.predicted = stage, needed, n, predicted
        self.time_limit = deadline.time_limit
        left = max((deadline.end or time.perf_counter()) - time.perf_counter(), 0.0)
        why = f" (predicted from {predicted})" if predicted else ""
        if needed > 0:
            head = f"time limit: needs about {needed:.2g} s for the {stage} at n = {n}{why}"
        else:
            head = f"time limit: the {stage} at n = {n} was not started: {predicted}"
        super().__init__(f"{head}, time_limit = {deadline.time_limit:g} s ({left:.2g} s of it "
                         "left); not started")


class Deadline:
    """The end of a time limit (perf_counter seconds) and the speed measured so far.

    Without a limit (``time_limit`` None) every check passes. Parts of one clock
    (:meth:`before`, :meth:`within`) end earlier but share its T, its promise and its speed.

    Parameters
    ----------
    time_limit : float or None, optional
        T in seconds; None: no limit.
    start : float, optional
        The clock's start, ``time.perf_counter()`` seconds (default: now).
    at : float, optional
        Where this part ends, perf_counter seconds (default: ``start + time_limit``).

    Attributes
    ----------
    start : float
        The clock's start (perf_counter seconds).
    time_limit : float or None
        T in seconds, or None.
    at : float or None
        The end of this part (None without a limit).
    end : float or None
        The end of T itself (a part made by :meth:`before` ends earlier, at ``at``).
    hard_at : float or None
        The end of the promise, max(1.5·T, T + 1 s) after the start.
    """

    def __init__(self, time_limit: float | None = None, start: float | None = None, *,
                 at: float | None = None, _speed: list | None = None):
        self.start = time.perf_counter() if start is None else start
        self.time_limit = time_limit
        if at is None and time_limit is not None:
            at = self.start + time_limit
        self.at = at
        #: the end of T itself (a part made by :meth:`before` ends earlier, at ``at``) and of
        #: the promise, max(1.5·T, T + 1 s) after the start
        self.end = None if time_limit is None else self.start + time_limit
        self.hard_at = None if time_limit is None else self.start + promise(time_limit)
        self._speed = [1.0] if _speed is None else _speed   # shared by every part of one clock

    @classmethod
    def of(cls, time_limit: float | Deadline | None, start: float | None = None) -> Deadline:
        """``time_limit`` itself when it is a Deadline, else a new one from ``start`` (now).

        Parameters
        ----------
        time_limit : float, Deadline or None
            Seconds, a clock shared with a caller, or None (no limit).
        start : float, optional
            The new clock's start, perf_counter seconds (default: now).

        Returns
        -------
        Deadline
            The clock to run on.
        """
        return time_limit if isinstance(time_limit, Deadline) else cls(time_limit, start)

    @property
    def limited(self) -> bool:
        """Whether there is a time limit (else every check passes)."""
        return self.at is not None

    @property
    def speed(self) -> float:
        """The measured speed factor: measured / modelled seconds of the stages timed so far
        (1.0 before any; within SPEED_RANGE); shared by every part of the clock."""
        return self._speed[0]

    def left(self) -> float:
        """Seconds left before this part ends.

        Returns
        -------
        float
            Seconds to ``at``: inf without a limit, negative once past.
        """
        return math.inf if self.at is None else self.at - time.perf_counter()

    def seconds_left(self, floor: float = 1e-3) -> float | None:
        """What a back-end's own time limit is given: the seconds left, at least ``floor``.

        Parameters
        ----------
        floor : float, optional
            The least seconds given (a back-end may refuse a limit of 0).

        Returns
        -------
        float or None
            max(seconds left, floor), or None without a limit.
        """
        return None if self.at is None else max(self.left(), floor)

    def __float__(self) -> float:
        """The seconds left (at least 1 ms): for a method that takes its time_limit as seconds."""
        return max(self.left(), 1e-3)

    def expired(self) -> bool:
        """Whether this part has ended: what iterations check between steps.

        Returns
        -------
        bool
            True once ``at`` is past; always False without a limit.
        """
        return self.at is not None and time.perf_counter() >= self.at

    def before(self, seconds: float) -> Deadline:
        """The same clock ending ``seconds`` earlier, room kept for a stage that follows.

        Never earlier than half of what is left: a stage is not starved for its successor.

        Parameters
        ----------
        seconds : float
            The room to keep.

        Returns
        -------
        Deadline
            A part with an earlier ``at`` and the same T, promise and speed (itself without a
            limit).
        """
        if self.at is None:
            return self
        now = time.perf_counter()
        at = max(self.at - seconds, now + 0.5 * (self.at - now))
        part = Deadline(self.time_limit, self.start, at=at, _speed=self._speed)
        part.end, part.hard_at = self.end, self.hard_at
        return part

    def within(self, fraction: float) -> Deadline:
        """The same clock for a stage that gets only ``fraction`` of what is left.

        Its part ends there and so does its T (``fits`` and ``require_seconds`` hold its stages
        to it); the promise is unchanged.

        Parameters
        ----------
        fraction : float
            The share of the seconds left, in (0, 1].

        Returns
        -------
        Deadline
            The part (itself without a limit).
        """
        if self.at is None:
            return self
        now = time.perf_counter()
        part = Deadline(self.time_limit, self.start, at=now + fraction * (self.at - now),
                        _speed=self._speed)
        part.end, part.hard_at = part.at, self.hard_at
        return part

    def estimate(self, stage: str, n: int, nnz: int | None = None) -> float:
        """The estimated seconds of ``stage`` at the speed measured so far.

        Parameters
        ----------
        stage : str
            A key of MODELS.
        n : int
            Unknowns.
        nnz : int, optional
            Stored entries (default: about 11 per row).

        Returns
        -------
        float
            Seconds.
        """
        return estimate(stage, n, nnz, self.speed)

    def fits(self, stage: str, n: int, nnz: int | None = None, grace: bool = False) -> bool:
        """Whether ``stage`` is expected to end within T.

        Within T, not only within this part of it: the room kept by :meth:`before` is for
        iterations, which stop at ``at``.

        Parameters
        ----------
        stage : str
            A key of MODELS.
        n : int
            Unknowns.
        nnz : int, optional
            Stored entries (default: about 11 per row).
        grace : bool, optional
            Ask instead whether GRACE_MARGIN times the estimate fits before the end of the
            promise (the final polish of a pair: without it the pair is no answer, and the
            slack is there for it).

        Returns
        -------
        bool
            True without a limit or for a negligible estimate.
        """
        if self.at is None:
            return True
        need = self.estimate(stage, n, nnz)
        if need <= NEGLIGIBLE:
            return True
        _, end, hard_at = self.ends()
        if grace:
            return GRACE_MARGIN * need <= hard_at - time.perf_counter()
        return need <= end - time.perf_counter()

    def ends(self) -> tuple[float, float, float]:
        """The three ends of a limited clock, perf_counter seconds.

        Returns
        -------
        tuple of float
            (the part's end, the end of T, the end of the promise).

        Raises
        ------
        ValueError
            The clock has no limit.
        """
        if self.at is None or self.end is None or self.hard_at is None:
            raise ValueError("internal: a clock without a limit has no ends")
        return self.at, self.end, self.hard_at

    def fits_seconds(self, seconds: float, grace: bool = False) -> bool:
        """Whether a stage predicted to take ``seconds`` ends within T.

        Parameters
        ----------
        seconds : float
            The stage's predicted seconds.
        grace : bool, optional
            Ask instead whether GRACE_MARGIN times it fits before the end of the promise.

        Returns
        -------
        bool
            True without a limit or for a negligible prediction.
        """
        if self.at is None or seconds <= NEGLIGIBLE:
            return True
        _, end, hard_at = self.ends()
        if grace:
            return GRACE_MARGIN * seconds <= hard_at - time.perf_counter()
        return seconds <= end - time.perf_counter()

    def require_seconds(self, seconds: float, stage: str, n: int, predicted: str = "",
                        grace: bool = False) -> None:
        """Raise OutOfTime (saying what was predicted) unless ``seconds`` fit.

        Parameters
        ----------
        seconds : float
            The stage's predicted seconds.
        stage : str
            The stage's name, for the message.
        n : int
            Unknowns, for the message.
        predicted : str, optional
            What the prediction was made from (a back-end's symbolic analysis, say).
        grace : bool, optional
            As in :meth:`fits_seconds`.

        Raises
        ------
        OutOfTime
            The stage would not fit.
        """
        if not self.fits_seconds(seconds, grace):
            raise OutOfTime(stage, seconds, n, self, predicted)

    def require(self, stage: str, n: int, nnz: int | None = None, label: str | None = None) -> None:
        """Raise OutOfTime unless ``stage`` fits (by :meth:`fits`, without grace).

        Parameters
        ----------
        stage : str
            A key of MODELS.
        n : int
            Unknowns.
        nnz : int, optional
            Stored entries (default: about 11 per row).
        label : str, optional
            The stage's name in the message (default: ``stage``).

        Raises
        ------
        OutOfTime
            The stage would not fit.
        """
        if not self.fits(stage, n, nnz):
            raise OutOfTime(label or stage, self.estimate(stage, n, nnz), n, self)

    @contextmanager
    def timed(self, stage: str, n: int, nnz: int | None = None) -> Iterator[None]:
        """Run a stage and learn the machine's speed from it (measured / modelled seconds).

        Used as ``with clock.timed(stage, n):``; a stage modelled at 0.05 s or less teaches
        nothing (it says more about overheads than about speed).

        Parameters
        ----------
        stage : str
            A key of MODELS.
        n : int
            Unknowns.
        nnz : int, optional
            Stored entries (default: about 11 per row).

        Yields
        ------
        None
            While the stage runs.
        """
        t = time.perf_counter()
        yield
        model = estimate(stage, n, nnz)
        if model > 0.05:       # small stages say more about overheads than about speed
            lo, hi = SPEED_RANGE
            self._speed[0] = min(max((time.perf_counter() - t) / model, lo), hi)


def dnn_setup_seconds(n: int, nc: int) -> tuple[float, str]:
    """Predicted seconds of the DNN relaxation's set-up (the CVXPY compile of max ⟨A, X⟩ with
    X ⪰ 0 of order n and X_CC ≥ 0, SCS's set-up and its first iteration: everything before SCS
    checks its own time limit), and what the prediction is made from. Measured here at one BLAS
    thread (docs/time-limits.md): 0.02, 0.03, 0.05, 0.07, 0.13 s at n = 20, 40, 80, 120, 160
    (|C| = n); the model is twice that. meicp._dnn calls it before it builds the relaxation."""
    rows = n * (n + 1) // 2 + nc * nc + 1
    seconds = 0.02 + 8e-6 * rows + 4e-9 * float(n) ** 3
    return seconds, f"the SDP's size: a PSD cone of order {n}, {rows} constraint rows"


def ipopt_build_seconds(form: str, n: int, entries: int) -> tuple[float, str]:
    """Predicted seconds of building one IPOPT solver (the form's CasADi expressions from the
    problem's stored entries and ``nlpsol``'s derivative functions: everything before IPOPT's
    first iteration, which :func:`meicp._formulations.nlp.solver.kkt_prediction` predicts), and
    what the prediction is made from. The build is linear in the stored entries and unknowns
    over random, lattice, banded and arrow-head patterns of 2·10³–10⁵ unknowns; the model, 2 µs
    per entry or unknown, keeps a margin for a loaded machine (measured against it by
    ``python -m meicp.bench.deadline --calibrate-builds``, docs/time-limits.md)."""
    seconds = 0.02 + 2e-6 * float(entries + n)
    return seconds, f"the {form} form's size: {entries} stored entries, {n} unknowns"


def dense_eigh_seconds(n: int) -> tuple[float, str]:
    """Predicted seconds of a dense symmetric-definite eigensolve of order n (LAPACK's reduction
    to tridiagonal form, one eigenpair), and what it is made from. Measured here at one BLAS
    thread on a loaded machine (load average 10): 0.22, 1.4, 11.7 s at n = 500, 1000, 2000
    (1.5·10⁻⁹·n³); the model is 2·10⁻⁹·n³."""
    return 2e-9 * float(n) ** 3, f"a dense eigensolve of order {n}"


def cholesky_seconds(n: int, band: int, banded: bool) -> tuple[float, str]:
    """Predicted seconds of one dense (LAPACK potrf) or banded (pbtrf, half-bandwidth ``band``)
    Cholesky factorisation of order n, and what it is made from: 5·10⁻¹⁰ s per flop (n³/3 dense,
    n·(b + 1)² banded) and 10⁻⁷ s per stored entry of the band. Measured here at one BLAS thread,
    load average 10: dense 0.98 s at n = 2,000, 2.9 s at 3,000; banded 0.53 s at (n, b) =
    (2,000, 1,100), 0.36 s at (10⁴, 300), 0.38 s at (10⁵, 30), 9.4 s at (2·10⁴, 1,000)."""
    if banded:
        flops = float(n) * (band + 1) ** 2
        return 5e-10 * flops + 1e-7 * n * (band + 1), \
            f"a banded Cholesky of order {n}, half-bandwidth {band}"
    return 5e-10 * float(n) ** 3 / 3.0, f"a dense Cholesky of order {n}"

"""What ``solve`` returns: a :class:`Solution` with its status and typed statistics.

The status vocabulary (``STATUSES``) is small and fixed: ``"solved"`` exactly when ``success``,
that is, when the one residual (meicp._problem.residual) of the returned pair is at most tol;
every other status says why the pair falls short. Each method maps its back-end's own statuses
onto it (as cvxpy's solver interfaces do with STATUS_MAP), and ``solve`` decides "solved" from
the residual alone, never from a back-end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: every status a Solution (or a benchmark row) can carry, and what it means
STATUSES = {
    "solved": "the residual is at most tol (exactly when success is True)",
    "max_iter": "the method stopped at its iteration limit with the residual above tol",
    "time_limit": "the method stopped at the time limit with the residual above tol",
    "stalled": "the method stopped on its own with the residual above tol: its convergence test "
               "was met or it made no more progress, and the polish did not reach tol",
    "no_solution": "an exact method found no solution: none on any face (enumerate), or no real "
                   "eigenvalue (eig)",
    "backend_error": "the back-end failed (an exception inside it, or QPs that failed at every "
                     "shift); the pair is no solution",
    "refused": "the method cannot take the problem: solve raises InputError instead, so only "
               "benchmark rows carry it",
}

#: what a method reports about its own stop (meicp.registry.Raw.status): "converged" means its
#: own test was met; solve turns that into "solved" or "stalled" by the residual
METHOD_STATUSES = ("converged", "max_iter", "time_limit", "stalled", "no_solution", "backend_error")


def final_status(success: bool, method_status: str | None) -> str:
    """The Solution's status: "solved" exactly when ``success``; else the method's own reason,
    with its "converged" (its test met, the residual still above tol) read as "stalled"."""
    if success:
        return "solved"
    if method_status in (None, "converged"):
        return "stalled"
    if method_status not in STATUSES:
        raise ValueError(f"internal: unknown method status {method_status!r}")
    return method_status


@dataclass(frozen=True)
class Stats:
    """Figures every method may report, typed; method-specific ones go to ``Solution.extras``.

    Attributes
    ----------
    setup_seconds : float
        One-time set-up paid in this call (a CasADi build, a QP model); 0.0 when a set-up built
        by an earlier call was reused; nan when the method has none.
    reused_setup : bool
        The set-up was built by an earlier call and reused.
    factorizations : int
        Sparse factorisations the method reported (eig's shift-invert placement).
    face_solves : int
        Face eigensolves of the polish that gave the returned pair (0: not polished).
    starts : list of (float, float)
        (λ, residual) of every start, in the order they ran.
    condition : float
        The relative condition number of λ on its face (formulations/conventions.md §6; nan:
        not estimated).
    lam_error_bound : float
        A bound on |λ − λ*|, λ* the nearest exact eigenvalue of the returned pair's face (§6;
        nan: not estimated).
    lam_trusted : bool or None
        λ is trusted: lam_error_bound is at most meicp._accuracy.TRUST·|λ| (None: not
        estimated).
    equilibration : float
        max e / min e of the diagonal equilibration solve worked in (§6; 1.0: none was needed).
    """
    setup_seconds: float = float("nan")
    reused_setup: bool = False
    factorizations: int = 0
    face_solves: int = 0
    starts: list = field(default_factory=list)
    condition: float = float("nan")
    lam_error_bound: float = float("nan")
    lam_trusted: bool | None = None
    equilibration: float = 1.0


@dataclass(frozen=True)
class Solution:
    """One eigenpair (λ, x) and its judgment by the one residual (``meicp.residual``).

    What every method returns through ``meicp.solve``; made once and frozen.

    Attributes
    ----------
    lam : float
        The eigenvalue (NaN when no pair was found).
    x : ndarray
        The eigenvector, ‖x‖₂ = 1 (for a quadratic problem z = (v, λv)).
    w : ndarray
        λBx − Ax, in the problem's own units.
    success : bool
        ``residual <= tol``: whatever a back-end reported, this decides.
    residual : float
        The residual of (lam, x) (formulations/conventions.md §2).
    nit : int
        Iterations of every start together.
    time : float
        Wall seconds from the call.
    method : str
        The method that found the pair.
    message : str
        What happened, in words (auto's choice, the starts, the polish, the verdict on tol).
    status : str
        One of ``meicp.STATUSES``: "solved" exactly when ``success``, else why not.
    stats : Stats
        The typed figures of the run.
    extras : dict
        The method's own diagnostics (IPOPT's status, the QP costs and history, …; each
        formulation page says which).
    upper_bound : float
        A proven bound: no solution has λ above it (inf when none is known;
        formulations/largest.md §1).
    certified : bool
        λ is proven the largest to within tol: success and λ ≥ upper_bound − tol·(‖A‖₁/‖B‖₁ +
        |λ|) (``meicp.certify_gap``).
    """
    lam: float
    x: np.ndarray
    w: np.ndarray
    success: bool
    residual: float
    nit: int
    time: float
    method: str
    message: str
    status: str = "stalled"
    stats: Stats = field(default_factory=Stats)
    extras: dict[str, Any] = field(default_factory=dict)
    #: a proven bound: no solution has λ above it (inf: none known); formulations/largest.md §1
    upper_bound: float = math.inf
    #: λ is proven the largest to within tol: success and λ ≥ upper_bound − tol·(‖A‖₁/‖B‖₁ + |λ|)
    certified: bool = False

    @property
    def trusted(self) -> bool:
        """A solution whose λ is not flagged as untrustworthy: ``success``, and the forward-error
        bound of ``stats`` at most a fraction meicp._accuracy.TRUST of |λ| (or not estimated).
        ``success`` judges the pair by its backward error (the residual); ``trusted`` adds what
        the conditioning makes of it (formulations/conventions.md §6)."""
        return self.success and self.stats.lam_trusted is not False

    def __repr__(self) -> str:
        return (f"Solution(method={self.method!r}, lam={self.lam:.12g}, "
                f"residual={self.residual:.2e}, success={self.success}, nit={self.nit}, "
                f"time={self.time:.3g}s, message={self.message!r})")

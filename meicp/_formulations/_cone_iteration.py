"""Shifted inverse iteration on the cone: one convex QP per step (formulations/qp.md), the
iteration shared by the methods 'clarabel' (qp.py here) and 'cvxpy' (qp_cvxpy.py).

For symmetric A and symmetric positive definite B, with σ > λ_max(A, B) so that H = σB − A is
positive definite, the step from x_k is

    x⁺ = argmin ½xᵀHx − xᵀBx_k   subject to   x_C ≥ 0,

whose optimality conditions are the LCP  Hx⁺ − Bx_k = z, z_F = 0, 0 ≤ x⁺_C ⟂ z_C ≥ 0.
A direction fixed by the step (x⁺ = c·x_k, c > 0) solves the MEiCP with λ = σ − 1/c, every
MEiCP solution is such a fixed point, and the Rayleigh quotient never decreases along the
iteration (proofs in formulations/qp.md). The local rate (σ − λ*)/(σ − λ₂) grows with σ, so σ
stays just above λ_max, the smallest shift that keeps the QP convex (certified by an
eigensolve): σ_k = λ_max + max(θ(λ_max − R(x_k)), floor). An exact line search on the Rayleigh
quotient along x⁺ − x_k (t ≥ 1, staying on the cone) then cuts the iteration count by 2–10×.

The loop :func:`cone_inverse_iteration` takes the QP step as a plug-in (a :class:`QPStep`), so
that both methods run the very same iteration, one calling Clarabel directly and one through
CVXPY.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._deadline import Deadline
from .._errors import SolverError
from .._linalg import largest_eigpair
from .._problem import MEiCP, residual
from .._solution import Stats
from ..registry import Raw

log = logging.getLogger(__name__)   # verbose iterations at INFO (meicp -v shows them)


#: the shift's floor: σ >= λ_max + MARGIN·(|λ_max| + ‖A‖₁/‖B‖₁), far above the eigensolver's
#: error and above Clarabel's static regularisation (1e-8, scaled)
MARGIN = 1e-6


#: σ_k = λ_max + max(THETA·(λ_max − λ_k), floor): a margin in proportion to the distance from
#: λ_max keeps H's condition near (1 + θ)/θ relative to the gap that sets the rate
THETA = 0.01


#: a failed QP makes the floor 100× larger (still convex), up to this
MAX_MARGIN = 1e-2


#: interior-point tolerances: the iterates' complementarity error is about this
QP_TOL = 1e-10


#: a line-search step longer than this along x⁺ − x_k is not taken (the segment is unbounded)
MAX_STEP = 1e6


#: `solve` runs the iteration to this residual, then polishes on the face (the QPs are costly,
#: and from 1e-4 the face polish found the same solution on every instance measured)
COARSE_TOL = 1e-4


#: the clock of the set-up / per-QP costs reported: CPU seconds of this process, steadier
#: than wall time on a shared machine (the QP solves run on one thread, below)
CLOCK = time.process_time


#: stop when λ has not risen by more than STALL_EPS·(‖A‖₁ + |λ|‖B‖₁) for STALL_ITERS steps
STALL_EPS = 1e-15


STALL_ITERS = 10


#: the iteration's stop reasons (by their first words) in the status vocabulary of meicp._solution
STATUS_MAP = {"converged": "converged", "iteration limit": "max_iter", "time limit": "time_limit",
              "QP failed": "backend_error", "stalled": "stalled"}


class QPStepFailed(SolverError):
    """The QP back-end did not solve a step (its status is the message)."""


class QPTimeLimit(QPStepFailed):
    """The QP back-end stopped at the time limit it was given."""


@dataclass
class ShiftedQP:
    """The data of every step, built once: min ½xᵀH(σ)x − xᵀb(x_k) s.t. x_C ≥ 0, scaled.

    H(σ) = (σB − A)/h_scale = H0 + τ·Bh with H0 = (σ_floor·B − A)/h_scale, Bh = B/h_scale and
    τ = σ − σ_floor >= 0; b(x_k) = B·x_k/b_scale. The scaling only changes the length
    of x⁺ (never its direction, which is all the iteration uses): it makes H of unit size and x⁺
    at least of order one, so that the interior-point tolerances act as relative ones.
    ``upper_values(σ)`` are the entries of triu(H(σ)) on one fixed CSC pattern, ``pattern``."""
    problem: MEiCP
    lam_max: float
    margin: float
    theta: float
    sigma_floor: float
    h_scale: float
    b_scale: float
    H0: sp.csc_matrix | np.ndarray
    Bh: sp.csc_matrix | np.ndarray
    pattern: sp.csc_matrix
    h0_values: np.ndarray
    b_values: np.ndarray

    def shift(self, lam: float) -> float:
        """σ for the step from an iterate with Rayleigh quotient λ: above λ_max by θ(λ_max − λ),
        and by at least the floor, so that H(σ) is positive definite."""
        return max(self.lam_max + self.theta * (self.lam_max - lam), self.sigma_floor)

    def tau(self, sigma: float) -> float:
        return sigma - self.sigma_floor

    def upper_values(self, sigma: float) -> np.ndarray:
        return self.h0_values + self.tau(sigma) * self.b_values

    def upper(self, sigma: float) -> sp.csc_matrix:
        """triu(H(σ)) as CSC with sorted indices, the form Clarabel takes
        (formulations/conventions.md §5)."""
        return sp.csc_matrix((self.upper_values(sigma), self.pattern.indices, self.pattern.indptr),
                             shape=self.pattern.shape)

    def rhs(self, x: np.ndarray) -> np.ndarray:
        """b(x_k) = B x_k / b_scale."""
        return (self.problem.B @ x) / self.b_scale


def _entries(M, rows, cols) -> np.ndarray:
    if sp.issparse(M):
        return np.asarray(sp.csr_matrix(M)[rows, cols], dtype=np.float64).ravel()
    return M[rows, cols]


def shifted_qp(problem: MEiCP, lam_max: float, margin: float = MARGIN,
               theta: float = THETA) -> ShiftedQP:
    """The QP data around λ_max, the largest eigenvalue of the pencil (A, B): σB − A is positive
    definite for every σ >= σ_floor = λ_max + margin·(|λ_max| + ‖A‖₁/‖B‖₁)."""
    unit = abs(lam_max) + problem.norm_A / problem.norm_B
    sigma_floor = lam_max + margin * unit
    h_scale = problem.norm_A + abs(sigma_floor) * problem.norm_B
    if problem.is_sparse:
        H0 = (sigma_floor * sp.csc_matrix(problem.B) - sp.csc_matrix(problem.A)) / h_scale
        Bh = sp.csc_matrix(problem.B) / h_scale
    else:
        H0 = (sigma_floor * problem.B - problem.A) / h_scale
        Bh = problem.B / h_scale
    pattern = sp.triu(abs(H0) + abs(Bh), format="csc")      # union of the two patterns
    pattern.sort_indices()
    rows = pattern.indices
    cols = np.repeat(np.arange(problem.n), np.diff(pattern.indptr))
    return ShiftedQP(problem, float(lam_max), float(margin), float(theta), float(sigma_floor),
                     float(h_scale), float(problem.norm_B), H0, Bh, pattern,
                     _entries(H0, rows, cols), _entries(Bh, rows, cols))


class QPStep:
    """A QP back-end for one ShiftedQP: ``step(x_k, σ) -> x⁺``; keeps its own costs.

    ``solve(b, σ)`` returns (x⁺, interior-point iterations). A back-end that compiles its model
    in its first solve sets ``first_solve_is_setup`` so that this time counts as set-up."""
    first_solve_is_setup = False

    def __init__(self, data: ShiftedQP):
        self.data = data
        self.setup_seconds = 0.0      # building the QP and the solver object
        self.qp_seconds = 0.0         # the other steps: update the data and solve
        self.solves = 0
        self.timed_solves = 0
        self.ipm_iterations = 0
        self.deadline = Deadline()    # meicp._deadline: the back-end stops there (QPTimeLimit)

    def seconds_left(self) -> float:
        """Seconds the back-end may spend on this QP (inf without a deadline)."""
        left = self.deadline.seconds_left()
        return np.inf if left is None else left

    def __call__(self, x: np.ndarray, sigma: float) -> np.ndarray:
        t = CLOCK()
        x_plus, iterations = self.solve(self.data.rhs(x), sigma)
        elapsed = CLOCK() - t
        if self.solves == 0 and self.first_solve_is_setup:
            self.setup_seconds += elapsed
        else:
            self.qp_seconds += elapsed
            self.timed_solves += 1
        self.solves += 1
        self.ipm_iterations += iterations
        return x_plus

    def solve(self, b: np.ndarray, sigma: float) -> tuple[np.ndarray, int]:
        raise NotImplementedError


def total_costs(steps) -> dict:
    """Set-up and per-QP seconds over the QP steps used (more than one if the floor was raised)."""
    out = dict(setup_seconds=sum(s.setup_seconds for s in steps),
               qp_seconds=sum(s.qp_seconds for s in steps),
               qp_solves=sum(s.solves for s in steps),
               ipm_iterations=sum(s.ipm_iterations for s in steps))
    timed = sum(s.timed_solves for s in steps)
    out["seconds_per_qp"] = out["qp_seconds"] / timed if timed else float("nan")
    return out


def best_on_segment(problem: MEiCP, x: np.ndarray, d: np.ndarray) -> float:
    """argmax of R(x + t·d), t ∈ [1, t_max], with x + t·d on the cone for t ≤ t_max.

    R along the line is a ratio of two quadratics; its stationary points are the roots of
    (a₂b₁ − a₁b₂)t² + (a₂b₀ − a₀b₂)t + (a₁b₀ − a₀b₁) = 0, with a_i, b_i the coefficients of
    xᵀAx + 2t·dᵀAx + t²·dᵀAd and of the same with B."""
    C = problem.comp_idx
    leaving = d[C] < 0
    t_max = float(np.min(-x[C][leaving] / d[C][leaving])) if leaving.any() else MAX_STEP
    t_max = min(max(t_max, 1.0), MAX_STEP)
    ax, bx, ad, bd = problem.A @ x, problem.B @ x, problem.A @ d, problem.B @ d
    a0, a1, a2 = x @ ax, d @ ax, d @ ad
    b0, b1, b2 = x @ bx, d @ bx, d @ bd

    def R(t):
        return (a0 + 2 * t * a1 + t * t * a2) / (b0 + 2 * t * b1 + t * t * b2)

    roots = np.roots([a2 * b1 - a1 * b2, a2 * b0 - a0 * b2, a1 * b0 - a0 * b1])
    cands = [1.0, t_max] + [float(r.real) for r in roots
                            if abs(r.imag) <= 1e-12 * max(1.0, abs(r)) and 1.0 < r.real < t_max]
    return max(cands, key=R)


def cone_inverse_iteration(problem: MEiCP, make_step, *, tol: float, x0=None, maxiter=None,
                           time_limit=None, verbose: bool = False, margin: float = MARGIN,
                           theta: float = THETA, line_search: bool = True, record: bool = False,
                           label: str = "clarabel") -> Raw:
    """The iteration of formulations/qp.md with a pluggable QP step: ``make_step(ShiftedQP)``
    returns a :class:`QPStep`, a callable (x_k, σ_k) ↦ x⁺.

    Each step: σ_k from λ_k = R(x_k) (:meth:`ShiftedQP.shift`); x⁺ from the QP; with
    ``line_search`` the best point of the segment x_k + t(x̄⁺ − x_k), t ≥ 1 (x̄⁺ = x⁺ scaled to
    the B-norm of x_k); normalise; stop when the residual of (R(x), x) is <= tol.
    ``extras["history"]`` holds (λ_k, residual_k, σ_k) per step and, with ``record``,
    ``extras["iterates"]`` the unit iterates (row k is x_k; row 0 the start); the QP costs are
    ``stats.setup_seconds`` and ``extras`` qp_seconds, qp_solves, ipm_iterations, seconds_per_qp."""
    c0 = CLOCK()
    deadline = Deadline.of(time_limit)
    maxiter = 1000 if maxiter is None else int(maxiter)
    nnz = getattr(problem.A, "nnz", None)
    # the shift needs λ_max: the first stage, refused (OutOfTime) when it cannot fit
    lam_max, v_max, eig = largest_eigpair(problem.A, problem.B, deadline=deadline,
                                          label="start eigensolve (the shift's λ_max)")
    eig_seconds = CLOCK() - c0
    start, how = problem.start_on_cone(x0, v_max)
    if start is None:          # x0 and ±v_max project to zero: x_C = 1 (and x_F = 1 without C)
        start, how = np.zeros(problem.n), "ones"
        start[problem.comp_idx if problem.comp_idx.size else problem.free_idx] = 1.0
    x = start / np.linalg.norm(start)
    data = shifted_qp(problem, lam_max, margin, theta)

    def new_step(data):
        step = make_step(data)
        step.deadline = deadline
        return step

    steps = [new_step(data)]
    lam = problem.rayleigh(x)
    res = residual(problem, lam, x)
    sigma = data.shift(lam)
    history = [(lam, res, sigma)]
    iterates = [x.copy()] if record else []
    status, it, calm = "iteration limit", 0, 0
    while res > tol:
        if it == maxiter:
            break
        if deadline.expired():
            status = "time limit"
            break
        sigma = data.shift(lam)
        if steps[-1].solves == 0 and not deadline.fits("qp_first", problem.n, nnz):
            # the back-end's own time limit acts between its iterations only: its set-up and
            # first iterations start only when they fit (meicp._deadline)
            status = "time limit (its first QP would not fit)"
            break
        try:
            x_plus = steps[-1](x, sigma)
        except QPTimeLimit:
            status = "time limit (inside a QP)"
            break
        except QPStepFailed as exc:
            if data.margin * 100 > MAX_MARGIN:
                status = f"QP failed with the largest shift floor ({exc})"
                break
            data = shifted_qp(problem, lam_max, data.margin * 100, theta)   # larger σ: still convex
            steps.append(new_step(data))
            continue
        it += 1
        if line_search:
            bnorm = np.sqrt(x @ (problem.B @ x) / (x_plus @ (problem.B @ x_plus)))
            d = bnorm * x_plus - x
            x_new = x + best_on_segment(problem, x, d) * d
        else:
            x_new = x_plus
        x_new = problem.project(x_new)           # rounding at a boundary hit
        x = x_new / np.linalg.norm(x_new)
        lam_new = problem.rayleigh(x)
        res = residual(problem, lam_new, x)
        scale = problem.norm_A + abs(lam_new) * problem.norm_B
        calm = calm + 1 if lam_new - lam <= STALL_EPS * scale else 0
        lam = lam_new
        history.append((lam, res, sigma))
        if record:
            iterates.append(x.copy())
        if verbose:
            log.info("%s %5d  λ = %.15g  residual = %.2e  σ = %.10g", label, it, lam, res, sigma)
        if calm >= STALL_ITERS and res > tol:
            status = f"stalled: λ unchanged for {STALL_ITERS} steps (QP accuracy reached)"
            break
    else:
        status = "converged"
    costs = total_costs(steps)
    extras = dict(sigma=sigma, lam_max=lam_max, margin=data.margin, theta=theta, start=how,
                  eig_seconds=eig_seconds, eig=eig.how, line_search=line_search, history=history,
                  own_residual=res, **{k: v for k, v in costs.items() if k != "setup_seconds"})
    if record:
        extras["iterates"] = np.array(iterates)
    code = next(v for k, v in STATUS_MAP.items() if status.startswith(k))
    return Raw(lam, x, it,
               f"{label} {status} after {it} QPs (last σ = λ_max + {sigma - lam_max:.2e}, "
               f"start: {how})", status=code, stats=Stats(setup_seconds=costs["setup_seconds"]),
               extras=extras)

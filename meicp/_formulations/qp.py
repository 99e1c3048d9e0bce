"""Method 'clarabel': the shifted inverse iteration on the cone (meicp._formulations.
_cone_iteration, formulations/qp.md), each step's convex QP handed to Clarabel directly.

P's pattern (CSC, upper triangle), the cone constraint −x_C + s = 0, s ≥ 0 and the solver
object are built once (meicp._clarabel_qp, shared with the contact step of meicp.dynamics); a
step changes q = −Bx_k and P's values (one axpy, as σ_k moves) through ``solver.update`` and
solves again (formulations/conventions.md §5: needs presolve_enable=False).
"""

from __future__ import annotations

from .._clarabel_qp import ACCEPTED, BoundQP, import_clarabel
from .._problem import MEiCP
from ..registry import register
from ._cone_iteration import (
    CLOCK,
    COARSE_TOL,
    MARGIN,
    QP_TOL,
    THETA,
    QPStep,
    QPStepFailed,
    QPTimeLimit,
    ShiftedQP,
    cone_inverse_iteration,
)


def _check(problem: MEiCP) -> None:
    problem.require_symmetric_spd("clarabel")


#: what to use when clarabel is missing
CLARABEL_NEEDED = dict(needed_by="method 'clarabel'", instead=", or use 'spg'")


class ClarabelStep(QPStep):
    """The QP handed to Clarabel directly (meicp._clarabel_qp.BoundQP). P's pattern, the cone
    and the solver object are built once; a step changes q, and P's values when σ moved."""

    def __init__(self, data: ShiftedQP, *, reuse_solver: bool = True,
                 linear_solver: str | None = None):
        super().__init__(data)
        import_clarabel(**CLARABEL_NEEDED)
        t = CLOCK()
        p = data.problem
        # faer's supernodal LDLᵀ is about 2× faster than QDLDL on dense H, slower on sparse H;
        # one thread: deterministic, the same steps on every run
        self.qp = BoundQP(p.n, p.comp_idx, tol=QP_TOL,
                          linear_solver=linear_solver or ("qdldl" if p.is_sparse else "faer"),
                          max_threads=1, **CLARABEL_NEEDED)
        self.reuse_solver = reuse_solver
        self.built = False
        self.sigma = None
        self.setup_seconds = CLOCK() - t

    def solve(self, b, sigma):
        q = -b
        if not self.built:
            t = CLOCK()
            self.qp.build(self.data.upper(sigma), q)   # equilibration, symbolic analysis: once
            self.built = True
            self.setup_seconds += CLOCK() - t
        elif not self.reuse_solver:                     # for the benchmark: what reuse saves
            self.qp.build(self.data.upper(sigma), q)
        elif sigma != self.sigma:
            self.qp.update(P=self.data.upper_values(sigma), q=q)
        else:
            self.qp.update(q=q)
        self.sigma = sigma
        # one QP at 10⁶ unknowns can take minutes: Clarabel gets what is left of the time limit
        status, x, _, iterations = self.qp.solve(self.deadline.seconds_left())
        if status == "MaxTime":
            raise QPTimeLimit("Clarabel stopped at the time limit")
        if status not in ACCEPTED:
            raise QPStepFailed(f"Clarabel status {status}")
        return x, iterations


@register("clarabel", check=_check,
          domain="symmetric A, symmetric positive definite B, any free set",
          cost="one eigensolve (the shift), then per iteration one convex QP: Clarabel interior "
               "point, ~15 sparse LDLᵀ factorisations of an (n + |C|) KKT matrix",
          accuracy="monotone, linear convergence to 1e-4 (QPs accurate to ~1e-10), then face "
                   "polish to ~1e-16",
          coarse_tol=COARSE_TOL, time_limit=True)
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
        margin: float = MARGIN, theta: float = THETA, line_search: bool = True,
        record: bool = False,
        reuse_solver: bool = True, linear_solver: str | None = None):
    """Shifted inverse iteration on the cone, each step a QP solved by Clarabel
    (formulations/qp.md).

    Options
    -------
    margin : float
        The shift's floor above λ_max, relative to |λ_max| + ‖A‖₁/‖B‖₁ (raised 100-fold, up to 1e-2,
        when a QP fails).
    theta : float
        The shift's margin in proportion to λ_max − λ_k (σ_k = λ_max + θ(λ_max − λ_k)).
    line_search : bool
        The exact line search on the Rayleigh quotient along x⁺ − x_k.
    record : bool
        Keep every iterate in extras["iterates"].
    reuse_solver : bool
        Update one Clarabel solver object per step (False builds a new one each step: what reuse
        saves, for the benchmark).
    linear_solver : str or None
        Clarabel's direct_solve_method (default "qdldl" for sparse, "faer" for dense problems).
    """
    _check(problem)
    import_clarabel(**CLARABEL_NEEDED)
    return cone_inverse_iteration(
        problem,
        lambda data: ClarabelStep(data, reuse_solver=reuse_solver, linear_solver=linear_solver),
        tol=tol, x0=x0, maxiter=maxiter, time_limit=time_limit, verbose=verbose, margin=margin,
        theta=theta, line_search=line_search, record=record, label="clarabel")

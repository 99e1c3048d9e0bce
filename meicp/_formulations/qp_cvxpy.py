"""The QP iteration of formulations/qp.md written in CVXPY: the teaching version.

Same data, same loop (:func:`meicp._formulations._cone_iteration.cone_inverse_iteration`), only
the QP step differs: it is a CVXPY model with two Parameters, b = B·x_k and the shift's excess
τ ≥ 0 over its floor (H(σ) = H0 + τ·B, all scaled), compiled once (DPP: the parameters enter
affinely, so CVXPY re-solves by substitution instead of re-canonicalising) and solved with
CLARABEL::

    x = cp.Variable(n)
    b = cp.Parameter(n)                        # B x_k
    tau = cp.Parameter(nonneg=True)            # σ_k − σ_floor
    objective = cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(H0))          # H0 = σ_floor·B − A
                            + 0.5 * tau * cp.quad_form(x, cp.psd_wrap(B)) - b @ x)
    qp = cp.Problem(objective, [x[C] >= 0])

Its iterates equal the direct version's (tests/test_qp.py); what it costs more is CVXPY's
modelling overhead, measured in formulations/qp_cvxpy.md. Walk-through:
examples/qp_iteration_in_cvxpy.py.
"""
from __future__ import annotations

import warnings

import numpy as np

from .._errors import BackendUnavailable, InputError
from .._problem import MEiCP
from ..registry import Raw, register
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

#: CVXPY's coefficient extraction turns quad_form's matrix dense (n² memory): 5000 → 200 MB
MAX_N = 5000


def _check(problem: MEiCP) -> None:
    problem.require_symmetric_spd("cvxpy")
    if problem.n > MAX_N:
        raise InputError(f"method 'cvxpy' is the teaching version: CVXPY densifies the QP's matrix "
                         f"(n² memory) and n = {problem.n} > {MAX_N}; use 'clarabel', the same "
                         "iteration with Clarabel called directly.")


def _import_cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:
        raise BackendUnavailable(
            f"method 'cvxpy' needs the cvxpy package ({exc}): pip install cvxpy, or use "
            "'clarabel' (the same iteration, Clarabel called directly).") from None
    if "CLARABEL" not in cp.installed_solvers():
        raise BackendUnavailable("method 'cvxpy' solves its QPs with CLARABEL, which CVXPY does "
                                 "not find: "
                         "pip install clarabel.")
    return cp


def build_qp(data: ShiftedQP):
    """The CVXPY model of one step: (problem, x, b, tau) with Parameters b = B·x_k/b_scale and
    tau = σ − σ_floor >= 0, so that ½xᵀH(σ)x = ½xᵀH0x + ½·tau·xᵀBx (all scaled)."""
    cp = _import_cvxpy()
    p = data.problem
    x = cp.Variable(p.n, name="x")
    b = cp.Parameter(p.n, name="b")
    tau = cp.Parameter(nonneg=True, name="tau")
    # psd_wrap: H0 and B are positive definite (an eigensolve placed σ_floor above λ_max), so
    # CVXPY need not check them again with eigensolves of its own
    objective = cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(data.H0))
                            + 0.5 * tau * cp.quad_form(x, cp.psd_wrap(data.Bh)) - b @ x)
    constraints = [x[p.comp_idx] >= 0] if p.comp_idx.size else []
    qp = cp.Problem(objective, constraints)
    assert qp.is_dpp(), "the step must be DPP so that CVXPY compiles it once"
    return qp, x, b, tau


class CvxpyStep(QPStep):
    """The QP as a CVXPY model: compiled at the first solve, then new parameter values and
    re-solve. ``warm_start=True`` with ``presolve_enable=False`` lets CVXPY hand the new data to
    the same Clarabel solver object (``solver.update``) instead of building a new one."""
    first_solve_is_setup = True   # CVXPY compiles the model in its first solve

    def __init__(self, data: ShiftedQP):
        super().__init__(data)
        self.cp = _import_cvxpy()
        t = CLOCK()
        self.qp, self.x, self.b, self.tau = build_qp(data)
        self.setup_seconds = CLOCK() - t
        self.options = dict(solver=self.cp.CLARABEL, warm_start=True, presolve_enable=False,
                            tol_gap_abs=QP_TOL, tol_gap_rel=QP_TOL, tol_feas=QP_TOL,
                            direct_solve_method="qdldl" if data.problem.is_sparse else "faer",
                            max_threads=1)

    def solve(self, b, sigma):
        self.b.value = b
        self.tau.value = self.data.tau(sigma)
        limit = {} if not self.deadline.limited else dict(time_limit=self.seconds_left())
        try:
            with warnings.catch_warnings():   # a stop at the time limit is reported, not warned
                warnings.simplefilter("ignore", UserWarning)
                self.qp.solve(**self.options, **limit)
        except self.cp.error.SolverError as exc:
            raise QPStepFailed(f"CVXPY/CLARABEL: {exc}") from None
        if self.qp.status == "user_limit":
            raise QPTimeLimit("CLARABEL (through CVXPY) stopped at the time limit")
        if self.qp.status not in ("optimal", "optimal_inaccurate"):
            raise QPStepFailed(f"CVXPY status {self.qp.status}")
        return np.asarray(self.x.value, dtype=np.float64), int(self.qp.solver_stats.num_iters or 0)


@register("cvxpy", check=_check,
          domain="symmetric A, symmetric positive definite B, any free set",
          cost="as 'clarabel' (same iterates) plus CVXPY's modelling overhead: one DPP compile, "
               "then per QP a parameter substitution",
          accuracy="as 'clarabel' (the same iterates): 1e-4, then face polish to ~1e-16",
          coarse_tol=COARSE_TOL, package="cvxpy", time_limit=True)
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
        margin: float = MARGIN, theta: float = THETA, line_search: bool = True,
        record: bool = False) -> Raw:
    """The iteration of 'clarabel' with each QP a CVXPY model (formulations/qp_cvxpy.md).

    Options
    -------
    margin : float
        As for 'clarabel': the shift's floor above λ_max.
    theta : float
        As for 'clarabel': the shift's margin in proportion to λ_max − λ_k.
    line_search : bool
        As for 'clarabel': the exact line search on the Rayleigh quotient.
    record : bool
        Keep every iterate in extras["iterates"].
    """
    _check(problem)
    _import_cvxpy()
    return cone_inverse_iteration(problem, CvxpyStep, tol=tol, x0=x0, maxiter=maxiter,
                                  time_limit=time_limit, verbose=verbose, margin=margin,
                                  theta=theta,
                                  line_search=line_search, record=record, label="cvxpy")

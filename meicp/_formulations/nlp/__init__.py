"""The MEiCP as a nonlinear program, built with CasADi and solved by IPOPT (method "ipopt").

With P(λ) = λB − A for MEiCP(A, B) and P(λ) = λ²M + λC + K for QuadraticMEiCP(M, C, K), the
problem is: find λ and x ≠ 0 with w = P(λ)x, w_F = 0, 0 ≤ x_C ⟂ w_C ≥ 0. Forms (formulations/nlp.md
says why these and shows the measurements that chose the defaults):

* ``rayleigh`` (default for linear problems with symmetric A and symmetric positive definite B):
  max xᵀAx subject to xᵀBx = 1, x_C ≥ 0. Its KKT conditions are the MEiCP: the multiplier of
  xᵀBx = 1 is λ and the bound multipliers of x_C are −2w_C.
* ``gap`` (default for everything else): variables (λ, x, w_C); constraints P(λ)x = w with w_F = 0
  and ‖x‖₂ = 1; bounds x_C ≥ 0, w_C ≥ 0; objective the complementarity gap x_Cᵀw_C, whose zeros
  are exactly the solutions.
* ``fb`` (measured, not a default): the square system w_F = 0, φ_δ(x_C, w_C) = 0 (smoothed
  Fischer–Burmeister), ‖x‖₂ = 1, with δ driven to zero over a short schedule.

The matrices enter the NLP as parameters (their nonzeros): one CasADi Function and one IPOPT
solver serve every problem with the same sparsity pattern, free set and settings; it is built once
and cached. IPOPT's own report (status, iterations, time) goes into the message and extras; success
is decided by ``meicp.solve`` from the residual, after polishing.

The method is split by concern: scaling.py (the scaled coefficients and the CasADi boundary),
forms.py (the three NLP forms), solver.py (the cached IPOPT solver, the deadline, one solve and
its status), start.py (the starting point), predictor.py (symmetric relatives); this module
checks the options and runs them in order.
"""
from __future__ import annotations

import numpy as np

from ..._deadline import Deadline, OutOfTime
from ..._errors import InputError
from ..._problem import QuadraticMEiCP
from ..._solution import Stats
from ..._start_set import reduction_first
from ...registry import AutoRule, Candidate, Raw, register
from .predictor import lift_viscous, predictor_problem
from .scaling import import_casadi, scaled, sorted_csc  # noqa: F401  (sorted_csc: nlp.sorted_csc)

# # (nlp.clear_cache
from .solver import clear_cache, require_first_iteration, run_ipopt, status_of, stuck_on_bound  # noqa: F401
from .start import starting_point

FORMS = ("auto", "rayleigh", "gap", "fb")
#: |λ'| <= LAM_FAR in the gap and fb forms (λ' = λ/s, about |λ|·‖B‖₁/‖A‖₁). Beyond it the
#: residual of formulations/conventions.md §2, divided by ‖A‖₁ + |λ|‖B‖₁, tolerates violations
#: of 1e-4·‖A‖₁ at tol 1e-10, and the 2n linearization of a quadratic problem has
#: near-solutions "at infinity" that pass it: unbounded, IPOPT drifted to one at λ = 2.9e8
#: (seed-16, visco-elastic, shortening 0.1). A run ending on this bound returns no pair.
LAM_FAR = 1e6
DEFAULT_MAXITER = 1000


# -- checks and options ---------------------------------------------------------------------------
def _check(problem) -> None:
    """Every MEiCP and QuadraticMEiCP is accepted; only a missing CasADi stops the method."""
    import_casadi()


def _quadratic(problem, quadratic: bool) -> str | None:
    return "a quadratic problem: the NLP formulation takes it directly" if quadratic else None


def _any(problem, quadratic: bool) -> str | None:
    return "nonsymmetric or B not positive definite: the NLP formulation"


def _symmetric_spd(problem) -> bool:
    return not isinstance(problem, QuadraticMEiCP) and problem.is_symmetric and problem.B_is_spd


def _options(problem, form, lam_min, lam_max, predictor):
    """The form to use and the bounds on λ, or InputError before any CasADi call."""
    if not isinstance(predictor, (bool, np.bool_)):
        raise InputError(f"predictor must be True or False, got {predictor!r}.")
    if form not in FORMS:
        raise InputError(f"ipopt form must be one of {', '.join(FORMS)}, got {form!r}.")
    bounds = []
    for name, v, default in (("lam_min", lam_min, -np.inf), ("lam_max", lam_max, np.inf)):
        if v is None:
            bounds.append(default)
            continue
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number or None, got {v!r}.") from None
        if np.isnan(v):
            raise InputError(f"{name} must be a number or None, got NaN.")
        bounds.append(v)
    if not bounds[0] < bounds[1]:
        raise InputError(f"lam_min must be below lam_max, got lam_min = {bounds[0]} and "
                         f"lam_max = {bounds[1]}.")
    bounded = bool(np.isfinite(bounds).any())
    if form == "rayleigh":
        if not _symmetric_spd(problem):
            raise InputError("ipopt form 'rayleigh' needs a linear MEiCP with symmetric A and "
                             "symmetric positive definite B; use form 'gap' (the default for "
                             "other problems).")
        if bounded:
            raise InputError("ipopt form 'rayleigh' has no λ variable to bound: drop lam_min and "
                             "lam_max, or use form 'gap'.")
    if form == "auto":
        form = "rayleigh" if _symmetric_spd(problem) and not bounded else "gap"
    return form, (bounds[0], bounds[1])


# -- the method ---------------------------------------------------------------------------------
@register("ipopt", check=_check,
          domain="any A, B (nonsymmetric, B indefinite), any free set, and QuadraticMEiCP natively",
          cost="IPOPT: one sparse (MUMPS) KKT factorisation per iteration, typically 10–60 "
               "iterations; the CasADi build (once per sparsity pattern) is cached",
          accuracy="IPOPT to ~1e-8, then face polish to ~1e-15", coarse_tol=1e-8, quadratic=True,
          package="casadi", time_limit=True, starts=reduction_first,
          # a quadratic problem before every other iterative method; any other one last
          auto=(AutoRule(30, _quadratic), AutoRule(60, _any)))
def run(problem, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
        form: str = "auto", lam_min=None, lam_max=None, predictor: bool = True):
    """Find (λ, x) as a nonlinear program with IPOPT (formulations/nlp.md).

    Options
    -------
    form : {"auto", "rayleigh", "gap", "fb"}
        "auto", "rayleigh", "gap" or "fb" (formulations/nlp.md); "auto" takes rayleigh for a linear
        problem with symmetric A and positive definite B (and no λ bounds), gap otherwise.
    lam_min : float or None
        A lower bound on λ (e.g. 0.0 for growing modes only; not with rayleigh).
    lam_max : float or None
        An upper bound on λ (not with rayleigh).
    predictor : bool
        Without x0, start a nonsymmetric or quadratic problem from the solution of a symmetric
        relative (its symmetric part, its symmetric 2n reduction or its viscous relative); the
        viscous relative's mode, lifted, is also handed to solve as a candidate.
    """
    form, lam_bounds = _options(problem, form, lam_min, lam_max, predictor)
    ca = import_casadi()
    deadline = Deadline.of(time_limit)
    # refused up front when even IPOPT's first iteration cannot fit (before the start's eigensolve)
    require_first_iteration(deadline, form, problem.n, problem.comp_idx.size)
    maxiter = DEFAULT_MAXITER if maxiter is None else int(maxiter)
    ipopt_tol = float(min(max(tol, 1e-14), 1e-4))
    n = problem.n
    notes, iterations, seconds, built = [], 0, 0.0, 0.0
    sym = predictor_problem(problem) if predictor and x0 is None and form != "rayleigh" else None
    if sym is not None:
        # predictor: the max-type solution of a symmetric relative, from which the gap form finds
        # the largest λ far more often than from the top eigenvector (formulations/nlp.md)
        sym_pieces = scaled(sym)
        # at most half of what is left: the gap form from its result needs the rest
        part = deadline.within(0.5)
        try:
            lam_s, x = starting_point(sym, sym_pieces, None, (-np.inf, np.inf), part)
            pre = run_ipopt(ca, "rayleigh", sym_pieces, sym.n, lam_s, x, None, ipopt_tol,
                            maxiter, verbose, part)
        except OutOfTime as exc:     # no predictor within its part: the gap form's own start
            notes.append(f"no predictor: {exc}")
            sym = None
        else:
            x0 = pre.x[:n] if np.all(np.isfinite(pre.x[:n])) else None
            iterations, seconds, built = pre.iterations, pre.seconds, pre.built or 0.0
            notes.append(f"predictor (rayleigh form on a symmetric relative): IPOPT "
                         f"{pre.status} after {pre.iterations} iterations")
    pieces = scaled(problem)
    lam_bounds_s = (max(lam_bounds[0] / pieces.s, -LAM_FAR), min(lam_bounds[1] / pieces.s, LAM_FAR))
    lam_s, x = starting_point(problem, pieces, x0, lam_bounds_s, deadline)
    try:
        out = run_ipopt(ca, form, pieces, n, lam_s, x, lam_bounds_s, ipopt_tol, maxiter, verbose,
                        deadline)
    except OutOfTime as exc:
        if not notes:
            raise
        # the predictor ran: its note and the refusal, no pair (its x is a relative's)
        notes.append(str(exc))
        nan = np.full(problem.n if not pieces.quadratic else 2 * n, np.nan)
        return Raw(float("nan"), nan, iterations, "; ".join(notes), status="time_limit",
                   stats=Stats(setup_seconds=built), extras=dict(form=form))
    iterations += out.iterations
    seconds += out.seconds
    built += out.built or 0.0
    x = out.x
    how = "solver reused" if out.built is None else f"built in {out.built:.3g} s"
    notes.append(f"IPOPT {out.status} after {out.iterations} iterations, {out.seconds:.3g} s "
                 f"({form} form, {how})")
    stuck = stuck_on_bound(pieces, out, lam_bounds_s)
    if stuck:
        notes.append(stuck)
        out.lam, x = float("nan"), np.full(n, np.nan)
    candidates = []
    if pieces.quadratic:
        x = np.concatenate([x, out.lam * x])       # z = (v, λv)
        if sym is not None and sym.n == n:
            # the viscous relative's mode, lifted: its support is usually the growing mode's own,
            # so its face pair can be exact where the gap form wandered to another solution
            lifted = lift_viscous(problem, pre.x[:n])
            if lifted is not None:
                lam_lifted, z_lifted = lifted
                candidates.append(Candidate(lam_lifted, z_lifted,
                                            "kept the lifted viscous-relative mode "
                                            "(λ = {lam:.6g}), its face pair exact and above "
                                            "the gap form's"))
    status = "stalled" if stuck else status_of(out.status)
    # setup_seconds: the CasADi build of this call (0 when reused)
    return Raw(out.lam, x, iterations, "; ".join(notes), status=status,
               stats=Stats(setup_seconds=built, reused_setup=out.built is None),
               extras=dict(form=form, ipopt_status=out.status, ipopt_iterations=iterations,
                           ipopt_seconds=seconds), candidates=candidates)

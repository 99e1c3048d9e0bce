"""solve(problem, method=...): one problem in, one Solution out, for every method.

Every result is polished (meicp._polish) unless ``polish=False`` and judged by the one residual
(meicp._problem.residual); ``success`` means residual <= tol, whatever the back-end said, and
``status`` is "solved" exactly then (meicp._solution.STATUSES says what the others mean).
With ``starts=k`` the method runs from k starting points (x0 first, then random points of the
cone drawn from ``seed``) and the largest valid λ, the most unstable mode, is returned. Without
x0 the first starts are the default start set (meicp._start_set, formulations/largest.md §5): a
few cheap, diverse starts that find the largest λ on the public test sets where one start did
not. ``certified`` is set when that is cheap to know: λ equals the proven unconstrained bound.
Options beyond the common ones go to the method, which declares them (``show_options``); an
option it does not have is an InputError.
``time_limit=T`` is a promise: the solve ends within max(1.5·T, T + 1 s) of the call. One clock
(meicp._deadline) goes down to every stage; a stage that does not fit is not started and the best
pair so far is returned, or, when even the first cannot fit, a Solution with no pair and the
estimate.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from threadpoolctl import threadpool_limits

# importing the package registers every method
from . import _formulations as formulations  # noqa: F401
from . import _reduction as reduction
from . import _start_set as start_set
from . import registry
from ._bounds import certify_gap, pencil, proven_bound
from ._deadline import Deadline, OutOfTime, stored_entries
from ._errors import InputError
from ._formulations.enumerate import all_solutions
from ._polish import EXACT
from ._polish import polish as polish_pair
from ._problem import MEiCP, QuadraticMEiCP, judge, residual
from ._solution import Solution, Stats
from .registry import Raw

#: solve() tries the cheap certificate (one Cholesky of λB − A) up to this many unknowns
CERTIFY_MAX_N = 4000

#: face-solve budgets of a polish after a coarse stage and after the final one
COARSE_FACES, FINAL_FACES = 6, 16
#: `auto` sends problems up to these sizes to exact enumeration
AUTO_ENUMERATE_MAX_C = 10
AUTO_ENUMERATE_MAX_N = 60


def methods() -> list[str]:
    """Names of the registered methods."""
    return list(registry.all_methods())


def show_options(method: str | None = None) -> str:
    """The options of ``method`` (of every method when None): names, defaults and meaning."""
    names = methods() if method is None else [registry.get(method).name]
    return "\n\n".join(registry.get(name).show_options() for name in names)


def choose(problem: MEiCP, quadratic: bool = False) -> tuple[str, str]:
    """The method `auto` picks for this problem, and why."""
    avail = registry.all_methods()
    nc = problem.comp_idx.size
    if nc == 0 and not quadratic:
        return "eig", "no complementarity dofs: a generalized eigenproblem"
    if nc <= AUTO_ENUMERATE_MAX_C and problem.n <= AUTO_ENUMERATE_MAX_N:
        return "enumerate", (f"small (n = {problem.n}, |C| = {nc}): exact enumeration of the "
                             f"2^{nc} faces")
    if quadratic and "ipopt" in avail:
        return "ipopt", "a quadratic problem: the NLP formulation takes it directly"
    if nc == 0:
        return "eig", "no complementarity dofs: a generalized eigenproblem"
    if problem.is_symmetric and problem.B_is_spd:
        return "spg", "symmetric A, B positive definite: spectral projected gradient + face polish"
    if "ipopt" in avail:
        return "ipopt", "nonsymmetric or B not positive definite: the NLP formulation"
    if nc <= 16:
        return "enumerate", "nonsymmetric and no NLP back-end registered: exact enumeration"
    raise InputError("no registered method accepts this nonsymmetric problem with |C| > 16; "
                     "the 'ipopt' formulation would.")


def _check_args(problem, tol, x0, maxiter, time_limit, starts, seed=None):
    if not isinstance(problem, MEiCP):
        raise InputError("solve() takes an MEiCP or a QuadraticMEiCP, got "
                         f"{type(problem).__name__}: "
                         "build one with meicp.MEiCP(A, B, free) or scene.problem().")
    if not (np.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a positive number, got {tol}.")
    if int(starts) != starts or starts < 1:
        raise InputError(f"starts must be a positive integer, got {starts}.")
    if maxiter is not None and (int(maxiter) != maxiter or maxiter < 1):
        raise InputError(f"maxiter must be a positive integer or None, got {maxiter}.")
    if time_limit is not None and not isinstance(time_limit, Deadline) and not (
            isinstance(time_limit, (int, float, np.integer, np.floating))
            and not isinstance(time_limit, bool) and time_limit > 0):
        raise InputError(f"time_limit must be positive seconds or None, got {time_limit!r}.")
    if seed is not None and not isinstance(seed, np.random.Generator) and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InputError("seed must be a nonnegative integer, a numpy Generator or None, got "
                         f"{seed!r}.")
    if x0 is not None:
        x0 = np.asarray(x0, dtype=np.float64).ravel()
        if x0.size != problem.n:
            raise InputError(f"x0 must have length n = {problem.n}, got {x0.size}.")
        if not np.all(np.isfinite(x0)) or not np.any(x0):
            raise InputError("x0 must be finite and nonzero.")
    return x0


def random_start(problem: MEiCP, rng: np.random.Generator) -> np.ndarray:
    """A random point of the cone {x_C >= 0}: uniform on C, normal on F."""
    x = rng.standard_normal(problem.n)
    x[problem.comp_idx] = rng.random(problem.comp_idx.size)
    return x


def _better(a: Solution, b: Solution | None) -> bool:
    """Valid beats invalid; among valid the larger λ; among invalid the smaller residual."""
    if b is None:
        return True
    if a.success != b.success:
        return a.success
    return a.lam > b.lam if a.success else a.residual < b.residual


def solve(problem: MEiCP, method: str = "auto", tol: float = 1e-10, x0=None, maxiter=None,
          time_limit=None, starts: int = 1, seed=None, polish: bool = True, verbose: bool = False,
          blas_threads: int | None = 1, start_set: bool = True, **options) -> Solution:
    """Solve the MEiCP with ``method`` (see ``methods()``; "auto" picks one and says why).

    A QuadraticMEiCP goes natively to methods that take it ("ipopt") and as its 2n
    linearization to the others; either way it is judged on the linearization and the
    Solution's x is z = (v, λv). The same holds for a 2n linearization that knows its quadratic
    form (``problem.quadratic``, as for a visco-elastic scene's ``problem()``).

    Without x0 the first runs start from the default start set (meicp._start_set);
    ``start_set=False`` gives the method's own single start instead (the benchmarks' baseline).

    ``verbose=True`` logs each iteration at INFO on the "meicp" logger: it shows once logging
    is configured, e.g. ``logging.basicConfig(level=logging.INFO)`` (the CLI's ``-v``).

    ``blas_threads`` caps the BLAS threads during the solve (None: leave them as they are). The
    default is 1: the work is sparse products, vector operations and small dense eigensolves,
    where threads gain little, and on a shared machine OpenBLAS threads made them 10–100× slower.

    ``time_limit`` (seconds, or a meicp._deadline.Deadline shared with a caller): the solve ends
    within max(1.5·T, T + 1 s) of this call (module docstring).
    """
    t_call = time.perf_counter()        # the promise counts every stage from here
    # a QuadraticMEiCP, or the 2n linearization of one (a visco-elastic scene's problem())
    if isinstance(problem, QuadraticMEiCP):
        quadratic = problem
    else:
        quadratic = getattr(problem, "quadratic", None)
    linear = quadratic.linearized() if quadratic is not None else problem
    if quadratic is not None and x0 is not None:
        x0 = quadratic.lift(0.0, x0) if np.asarray(x0).size == quadratic.n else x0
    x0 = _check_args(linear, tol, x0, maxiter, time_limit, starts, seed)
    clock = Deadline.of(time_limit, t_call)
    why = ""
    if method == "auto":
        method, why = choose(linear, quadratic is not None)
    m = registry.get(method)
    m.check_options(options)
    given = quadratic if (quadratic is not None and m.quadratic) else linear
    # entries near the float range: the method and the polish get A·2^−e, B·2^−e (exact, the same
    # solutions); the Solution is judged, and its w given, in the problem's own units
    work = linear.rescaled()
    if given is linear:
        given = work
    m.check(given)
    problem = linear
    with threadpool_limits(limits=blas_threads, user_api="blas"):
        return _solve(m, method, why, problem, work, given, x0, tol, maxiter, clock, starts,
                      seed, polish, verbose, options, start_set)


def _solve(m, method, why, problem, work, given, x0, tol, maxiter, clock, starts, seed, polish,
           verbose, options, use_start_set=True):
    rng = np.random.default_rng(seed)
    t_start = clock.start
    best: Solution | None = None
    found = []
    nit_total = 0
    try:
        plan = start_set.default_starts(work, method, work.quadratic, deadline=clock) \
            if (x0 is None and m.uses_start and use_start_set) else start_set.StartSet(x0)
        if plan.via_reduction:
            plan = _via_reduction(problem, work.quadratic, method, tol, starts, seed, clock)
    except OutOfTime as exc:
        return _out_of_time(problem, method, exc, clock, why)
    if plan.solution is not None:           # the start set found it (a quadratic's reduction)
        best = plan.solution
        found.append((best.lam, best.residual))
        nit_total = best.nit
    first = [] if plan.solution is not None else [plan.first] + plan.extras
    n_runs = (len(first) + int(starts) - 1) if m.uses_start else 1
    if plan.solution is not None:           # its random starts were spent on the reduction
        n_runs = 0
    coarse = m.coarse_tol if (m.coarse_tol is not None and polish) else None
    first_nit = 0
    refused = None
    for k in range(n_runs):
        if clock.expired() and best is not None:
            break
        extra = 0 < k < len(first)
        if extra and start_set.settled(problem, plan, best, tol):
            continue
        start = first[k] if k < len(first) else random_start(problem, rng)
        cap = maxiter if (not extra or maxiter is not None) else start_set.iteration_cap(first_nit)
        try:
            if extra and coarse is not None:    # screened at the coarse tolerance before any polish
                raw = m.run(given, tol=max(tol, coarse), x0=start, maxiter=cap,
                            time_limit=_before_polish(clock, work, polish),
                            seed=int(rng.integers(2**31)), verbose=verbose, **options)
                nit_total += raw.nit
                if not start_set.promising(problem, raw.lam, best):
                    found.append((raw.lam, np.inf))
                    continue
                start = raw.x
            run = _run_one(m, work, given, start, tol, polish, clock, rng, cap, verbose, options)
        except OutOfTime as exc:            # a stage that would not fit: not started
            refused = exc
            break
        nit_total += run.nit
        first_nit = run.nit if k == 0 else first_nit
        sol = judge(problem, run.lam, run.x, tol=tol, method=method, nit=run.nit,
                    message=run.message, status=run.status, stats=run.stats, extras=run.extras)
        found.append((sol.lam, sol.residual))
        if _better(sol, best):
            best = sol
    if best is None:
        return _out_of_time(problem, method, refused, clock, why)
    if clock.limited and not best.success and (refused is not None or clock.expired()):
        best.status = "time_limit"
        if "time limit" not in best.message or refused is not None:
            best.message += f"; {refused or 'stopped at the time limit'}"
    if plan.top is not None and best.success and not clock.expired():
        _certify_cheaply(problem, best, plan.top, plan.top_vector, tol)
    best.time = time.perf_counter() - t_start
    best.nit = nit_total
    best.stats.starts = found
    if why:
        best.message = f"auto chose {method!r}: {why}; {best.message}"
    if n_runs > 1:
        n_ok = sum(r <= tol for _, r in found)
        best.message += f"; {n_ok}/{len(found)} starts valid, largest valid λ kept"
    return best


def _out_of_time(problem, method, exc: OutOfTime, clock: Deadline, why: str = "") -> Solution:
    """The Solution of a solve whose first stage did not fit in the time limit: no pair, status
    "time_limit", the estimate in the message."""
    nan = np.full(problem.n, np.nan)
    message = f"auto chose {method!r}: {why}; {exc}" if why else str(exc)
    return Solution(lam=float("nan"), x=nan, w=nan.copy(), success=False, residual=float("inf"),
                    nit=0, time=time.perf_counter() - clock.start, method=method, message=message,
                    status="time_limit", stats=Stats(), extras=dict(needed_seconds=exc.needed,
                                                                    refused_stage=exc.stage))


def _before_polish(clock: Deadline, problem, polish: bool) -> Deadline:
    """The method's part of the clock: what is left, less the estimated first polish face."""
    if not polish:
        return clock
    return clock.before(clock.estimate("face", problem.n, stored_entries(problem)))


def _via_reduction(problem, quadratic, method, tol, starts, seed, clock=None) -> start_set.StartSet:
    """The start set of a quadratic problem with M_s and −K_s positive definite: spg (with its
    own start set) on the symmetric 2n reduction (meicp._reduction), its pair mapped back to
    z = (v, λv). When that pair solves the quadratic problem it is the answer (certified at the
    quadratic's own gap when the reduction's cheap certificate holds); else the method starts
    from it, then from its own default start."""
    if not reduction.reducible(quadratic):
        return start_set.StartSet()
    red = solve(reduction.symmetric_reduction(quadratic), method="spg", tol=tol, starts=starts,
                seed=seed, time_limit=clock)
    if not np.isfinite(red.lam):    # the reduction's stages did not fit: the method's own start
        return start_set.StartSet()
    if not (red.success and red.lam > 0):
        return start_set.StartSet()
    z = reduction.to_quadratic(quadratic, red.lam, red.x)
    sol = judge(problem, red.lam, z, tol=tol, method=method, nit=red.nit,
                message="spg on the symmetric 2n reduction, mapped back to z = (v, λv) "
                        f"({red.message})")
    if not sol.success:
        return start_set.StartSet(z, [None])
    if red.certified:
        # every solution with λ > 0 solves the reduction, whose proven bound holds for them;
        # certified at the quadratic's own gap (its linearization's norms)
        sol.upper_bound = red.upper_bound
        sol.certified = bool(sol.lam >= red.upper_bound - certify_gap(problem, sol.lam, tol))
    return start_set.StartSet(solution=sol)


def _certify_cheaply(problem: MEiCP, sol: Solution, lam_top: float, v, tol: float) -> None:
    """Set upper_bound and certified when λ is the top eigenvalue of (A, B) to within tol: then
    one Cholesky proves the bound (meicp._bounds). Anything else costs more: meicp.largest."""
    if problem.n > CERTIFY_MAX_N or sol.lam < lam_top - certify_gap(problem, sol.lam, tol):
        return
    P = pencil(problem)
    if P is None:
        return
    U = proven_bound(P, max(lam_top, sol.lam), vector=v, target=certify_gap(problem, sol.lam, tol))
    sol.upper_bound = U
    sol.certified = bool(sol.lam >= U - certify_gap(problem, sol.lam, tol))
    if sol.certified:
        sol.message += "; certified: λ is the proven top eigenvalue of (A, B)"


@dataclass
class _Run:
    """One start's pair on its way through the stages: the method's report, polished."""
    lam: float
    x: np.ndarray
    nit: int
    message: str
    status: str
    stats: Stats
    extras: dict

    @classmethod
    def of(cls, raw: Raw, message: str | None = None) -> "_Run":
        return cls(raw.lam, raw.x, raw.nit, raw.message if message is None else message, raw.status,
                   replace(raw.stats), dict(raw.extras))


def _polished(problem, run: _Run, coarse=False, deadline=None) -> _Run:
    """Polish the run's pair; a pair from a coarse stage gets a small budget of face solves (its
    support is often still wrong: the next, tighter stage reads a better one)."""
    if not (np.all(np.isfinite(run.x)) and np.any(run.x)):
        return run
    result = polish_pair(problem, run.lam, run.x, max_faces=COARSE_FACES if coarse else FINAL_FACES,
                         deadline=deadline)
    if result is None:
        return run
    run.lam, run.x, pinfo = result
    run.message = f"{run.message}; polished ({pinfo['polish_rounds']} face solves)"
    run.stats.face_solves = pinfo["polish_rounds"]
    run.extras["support"] = pinfo["support"]
    return run


def _take_candidates(problem, run: _Run, candidates, deadline=None) -> _Run:
    """A candidate pair of the method (a predictor's) replaces the method's own when, polished
    on its face, it is exact and its λ above the method's: its support is often the right one
    where the method's iteration wandered to another solution."""
    for cand in candidates:
        out = polish_pair(problem, cand.lam, cand.x, deadline=deadline)
        if out is None or residual(problem, out[0], out[1]) > EXACT:
            continue
        if not np.isfinite(run.lam) or out[0] > run.lam:
            run.lam, run.x = out[0], out[1]
            run.message = f"{run.message}; {cand.note.format(lam=out[0])}"
    return run


def _run_one(m, problem, given, start, tol, polish, deadline, rng, maxiter, verbose,
             options) -> _Run:
    """One start: run (to the method's coarse tolerance when it has one), polish, and refine with
    the method itself, a hundredfold tighter per stage, only while the polished pair still misses
    tol. ``problem`` is the MEiCP that judges; ``given`` is what the method receives (the same, or
    the QuadraticMEiCP)."""
    run_tol = tol if (m.coarse_tol is None or not polish) else max(tol, m.coarse_tol)
    raw = m.run(given, tol=run_tol, x0=start, maxiter=maxiter,
                time_limit=_before_polish(deadline, problem, polish),
                seed=int(rng.integers(2**31)), verbose=verbose, **options)
    run = _take_candidates(problem, _Run.of(raw), raw.candidates, deadline)
    if polish:
        run = _polished(problem, run, coarse=run_tol > tol, deadline=deadline)
    # the coarse run plus polish fell short: tighten a hundredfold at a time from where it stopped,
    # polishing after each stage (a support read off a tighter iterate is more often right)
    stage = run_tol
    nit = run.nit
    while stage > tol and residual(problem, run.lam, run.x) > tol:
        # a refinement is worth starting only with room for it and its polish
        if deadline.expired() or not deadline.fits("face", problem.n, stored_entries(problem)):
            run.status = "time_limit"
            run.message += "; no refinement: stopped at the time limit"
            break
        stage = max(stage / 100.0, tol)
        try:
            raw2 = m.run(given, tol=stage, x0=run.x, maxiter=maxiter,
                         time_limit=_before_polish(deadline, problem, True),
                         seed=int(rng.integers(2**31)), verbose=verbose, **options)
        except OutOfTime as exc:            # the pair so far is kept
            run.status = "time_limit"
            run.message += f"; no refinement: {exc}"
            break
        nit += raw2.nit
        run2 = _take_candidates(problem, _Run.of(raw2, f"{raw2.message}; refined to {stage:.0e}"),
                                raw2.candidates, deadline)
        run2 = _polished(problem, run2, coarse=stage > tol, deadline=deadline)
        if residual(problem, run2.lam, run2.x) < residual(problem, run.lam, run.x):
            run = run2
    run.nit = nit
    return run


def spectrum(problem: MEiCP, tol: float = 1e-9) -> list[Solution]:
    """Every solution (exact enumeration of the faces), sorted by λ ascending."""
    t = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):  # many small dense eigensolves
        pairs = all_solutions(problem)
    elapsed = time.perf_counter() - t
    sols = [judge(problem, lam, x, tol=tol, method="enumerate", time=elapsed,
                  message="exact face enumeration") for lam, x in pairs]
    return sorted(sols, key=lambda s: s.lam)

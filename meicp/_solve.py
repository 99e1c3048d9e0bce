"""solve(problem, method=...): one problem in, one Solution out, for every method.

Every result is polished (meicp._polish) unless ``polish=False`` and judged by the one residual
(meicp._problem.residual); ``success`` means residual <= tol, whatever the back-end said, and
``status`` is "solved" exactly then (meicp.STATUSES says what the others mean). With
``starts=k`` the method runs from k starting points (x0 first, then random points of the cone
drawn from ``seed``) and the largest valid λ, the most unstable mode, is returned. Without x0 the
first starts are the method's default start set (its ``starts`` provider, meicp._start_set,
formulations/largest.md §5): a few cheap, diverse starts that find the largest λ on the public
test sets where one start did not. ``certified`` is set when that is cheap to know: λ equals the
proven unconstrained bound. Options beyond the common ones go to the method, which declares them
(``show_options``); an option it does not have is an InputError.

``time_limit=T`` is a promise: the solve ends within max(1.5·T, T + 1 s) of the call. One clock
(meicp.Deadline) goes down to every stage; a stage that does not fit is not started and the best
pair so far is returned, or, when even the first cannot fit, a Solution with no pair and the
estimate.

Every stage reads one meicp._stages.Call (what the call fixed: the method, the problem in its
three forms, the tolerances, the clock); the stages of one start are in meicp._stages. The
Solution is made once, at the end, from the judged pair of the best start: nothing is changed on
a Solution after ``judge``.
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from . import _compiled as compiled

# importing the package registers every method
from . import (
    _formulations,  # noqa: F401
    registry,
)
from . import _lean as lean
from . import _reduction as reduction
from . import _start_set as start_set
from ._bounds import certify_gap, reaches, top_certificate
from ._deadline import Deadline, OutOfTime
from ._equilibrate import equilibrated
from ._errors import InputError, in_family
from ._problem import MEiCP, QuadraticMEiCP, judge
from ._solution import Solution, Stats
from ._stages import GIVEN, Call, run_start, starts_note
from .registry import StartSet


def methods() -> list[str]:
    """The names of the registered methods whose packages are installed.

    Returns
    -------
    list of str
        In registration order (the order of the README's table and ``meicp methods``).
    """
    return list(registry.all_methods())


def show_options(method: str | None = None) -> str:
    """The options of ``method`` (of every method when None): names, defaults and meaning.

    Parameters
    ----------
    method : str, optional
        A registered method's name.

    Returns
    -------
    str
        One block of text per method.
    """
    names = methods() if method is None else [registry.get(method).name]
    return "\n\n".join(registry.get(name).show_options() for name in names)


def _check_args(problem: Any, tol: float, x0: Any, maxiter: Any, time_limit: Any, starts: Any,
                seed: Any = None) -> np.ndarray | None:
    if not isinstance(problem, MEiCP):
        raise InputError("solve() takes an MEiCP or a QuadraticMEiCP, got "
                         f"{type(problem).__name__}: build one with meicp.MEiCP(A, B, free) or "
                         "scene.problem().")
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


def solve(problem: MEiCP | QuadraticMEiCP, method: str = "auto", tol: float = 1e-10,
          x0: Any = None, maxiter: int | None = None, time_limit: float | Deadline | None = None,
          starts: int = 1, seed: int | np.random.Generator | None = None, polish: bool = True,
          verbose: bool = False, blas_threads: int | None = 1, start_set: bool = True,
          **options: Any) -> Solution:
    """Solve the MEiCP with ``method`` ("auto" picks one and says why).

    Parameters
    ----------
    problem : MEiCP or QuadraticMEiCP
        The problem. A QuadraticMEiCP goes natively to methods that take it ("ipopt") and as its
        2n linearization to the others; either way it is judged on the linearization and the
        Solution's x is z = (v, λv). The same holds for a 2n linearization that knows its
        quadratic form (``problem.quadratic``, as for a visco-elastic scene's ``problem()``).
    method : str
        One of ``meicp.methods()``, or "auto".
    tol : float
        The residual (formulations/conventions.md §2) a solution must reach.
    x0 : array_like, optional
        The first start (length n, or the quadratic problem's n).
    maxiter : int, optional
        The method's iteration limit (its own default when None).
    time_limit : float or Deadline, optional
        Seconds, or a ``meicp.Deadline`` shared with a caller: the solve ends within
        max(1.5·T, T + 1 s) of this call (module docstring).
    starts : int
        The number of starts; the largest valid λ is kept.
    seed : int or numpy.random.Generator, optional
        For the random starts and the methods' own randomness.
    polish : bool
        Polish every pair on its face (meicp._polish).
    verbose : bool
        Log each iteration at INFO on the "meicp" logger: it shows once logging is configured,
        e.g. ``logging.basicConfig(level=logging.INFO)`` (the CLI's ``-v``).
    blas_threads : int or None
        Caps the BLAS threads during the solve (None: leave them as they are). The work is
        sparse products, vector operations and small dense eigensolves, where threads gain
        little; formulations/conventions.md §7 has the measurement behind the default.
    start_set : bool
        Without x0, start from the method's default start set (meicp._start_set); False gives
        the method's own single start instead (the benchmarks' baseline).
    **options
        The method's own options (``show_options(method)``).

    Returns
    -------
    Solution
        The best pair found, judged by the one residual: ``success`` exactly when its residual
        is at most tol.

    Raises
    ------
    InputError
        Bad input, or a method that cannot take the problem (naming the ones that can).
    BackendUnavailable
        The method's package is not installed.
    SolverError
        A failure inside (any exception that is not one of meicp's own becomes one, naming it:
        only the error family and KeyboardInterrupt leave solve()).
    """
    t_call = time.perf_counter()        # the promise counts every stage from here
    call, x0 = prepare(problem, method, tol, x0, maxiter, time_limit, starts, seed, polish,
                       verbose, start_set, options, t_call)
    with in_family("solve()"):     # only the error family leaves (meicp._errors)
        with compiled.blas_threads(blas_threads):      # a controller made once: 2 ms a call less
            return lean.attempt(call, x0) or _solve(call, x0)   # small problems: meicp._lean


def prepare(problem: MEiCP | QuadraticMEiCP, method: str, tol: float, x0: Any,
            maxiter: int | None, time_limit: float | Deadline | None, starts: int,
            seed: int | np.random.Generator | None, polish: bool, verbose: bool,
            start_set: bool, options: dict[str, Any], t_call: float
            ) -> tuple[Call, np.ndarray | None]:
    """The Call solve() makes of its arguments (checked, the method chosen, the problem
    rescaled and equilibrated as the method will see it) and the start x0 in its units: what
    :func:`solve` and meicp._batch share. Raises as :func:`solve` does."""
    # a QuadraticMEiCP, or the 2n linearization of one (a visco-elastic scene's problem())
    quadratic: QuadraticMEiCP | None
    if isinstance(problem, QuadraticMEiCP):
        quadratic, linear = problem, problem.linearized()
    else:
        quadratic = getattr(problem, "quadratic", None)
        linear = quadratic.linearized() if quadratic is not None else problem
    if quadratic is not None and x0 is not None:
        x0 = quadratic.lift(0.0, x0) if np.asarray(x0).size == quadratic.n else x0
    x0 = _check_args(linear, tol, x0, maxiter, time_limit, starts, seed)
    clock = Deadline.of(time_limit, t_call)
    with in_family("solve()"):     # only the error family leaves (meicp._errors)
        why = ""
        if method == "auto":
            method, why = registry.choose(linear, quadratic is not None)
        m = registry.get(method)
        m.check_options(options)
        # entries near the float range: the method and the polish get A·2^−e, B·2^−e (exact,
        # the same solutions); rows of very different size: a diagonal congruence EAE, EBE
        # (meicp._equilibrate); the Solution is judged, and its w given, in the user's units
        work, x0, scaling = equilibrated(linear.rescaled(), x0)
        given = quadratic if (quadratic is not None and m.quadratic) else work
        m.require(given)
    return Call(m, why, linear, work, given, quadratic, tol, maxiter, clock, int(starts), seed,
                polish, verbose, start_set, options, scaling), x0


def _plan(call: Call, x0: np.ndarray | None) -> StartSet:
    """The starts: x0, or the method's default start set; a quadratic problem's reduction
    first when the start set asks for it (OutOfTime when its first stage cannot fit)."""
    m = call.method
    if x0 is not None or not (m.uses_start and call.start_set and m.starts is not None):
        return StartSet(x0, names=["x0"])
    plan = m.starts(call.work, call.quadratic, call.clock)
    if plan.via_reduction:
        plan = _via_reduction(call)
    return plan


def _solve(call: Call, x0: np.ndarray | None) -> Solution:
    m, problem, tol, clock = call.method, call.problem, call.tol, call.clock
    rng = np.random.default_rng(call.seed)
    best: Solution | None = None
    found: list[tuple[float, float]] = []
    nit_total = 0
    try:
        plan = _plan(call, x0)
    except OutOfTime as exc:
        return _out_of_time(call, exc)
    if plan.solution is not None:           # the start set found it (a quadratic's reduction)
        best = plan.solution
        found.append((best.lam, best.residual))
        nit_total = best.nit
    first = [] if plan.solution is not None else [plan.first] + plan.extras
    n_runs = (len(first) + call.starts - 1) if m.uses_start else 1
    if plan.solution is not None:           # its random starts were spent on the reduction
        n_runs = 0
    coarse = m.coarse_tol if (m.coarse_tol is not None and call.polish) else None
    first_nit = 0
    refused = None
    for k in range(n_runs):
        if clock.expired() and best is not None:
            break
        extra = 0 < k < len(first)
        if extra and start_set.settled(problem, plan, best, tol):
            continue
        if k >= len(first) and start_set.at_top(problem, plan, best, tol):
            break                           # a random start cannot beat the top eigenvalue
        start = first[k] if k < len(first) else random_start(problem, rng)
        name = plan.name(k) if k < len(first) else f"random point of the cone {k - len(first) + 1}"
        cap = (call.maxiter if (not extra or call.maxiter is not None)
               else start_set.iteration_cap(first_nit))
        try:
            if extra and coarse is not None:    # screened at the coarse tolerance before any polish
                raw = call.run(start, max(tol, coarse), cap, call.before_polish(), rng)
                nit_total += raw.nit
                if not start_set.promising(problem, raw.lam, best):
                    found.append((raw.lam, np.inf))
                    continue
                start = raw.x
                name += ", screened at the coarse tolerance"
            run = run_start(call, start, rng, cap)
        except OutOfTime as exc:            # a stage that would not fit: not started
            refused = exc
            break
        nit_total += run.nit
        first_nit = run.nit if k == 0 else first_nit
        if start is not None:               # the method calls any start it is handed "x0"
            run.message = run.message.replace(f"start: {GIVEN}", f"start: {name}")
        sol = judge(problem, run.lam, call.user_x(run.x), tol=tol, method=m.name, nit=run.nit,
                    message=run.message, status=run.status, stats=run.stats, extras=run.extras)
        found.append((sol.lam, sol.residual))
        if _better(sol, best):
            best = sol
    if best is None:
        return _out_of_time(call, refused)
    return _final(call, best, plan, found, nit_total, refused)


def _final(call: Call, best: Solution, plan: StartSet,
           found: list[tuple[float, float]], nit_total: int,
           refused: OutOfTime | None) -> Solution:
    """The Solution of the call, made once from the best start's judged pair: the time limit's
    status, the cheap certificate, the time, the iterations of every start and the notes."""
    clock, tol = call.clock, call.tol
    status, message = best.status, best.message
    if clock.limited and not best.success and (refused is not None or clock.expired()):
        if best.status != "time_limit" or refused is not None:
            message += f"; {refused or 'stopped at the time limit'}"
        status = "time_limit"
    upper_bound, certified = best.upper_bound, best.certified
    proven = best.extras.get("proven_bound")   # the method's own proof (every face enclosed)
    if proven is not None and np.isfinite(proven) and proven < upper_bound:
        upper_bound = float(proven)
        certified = best.success and reaches(call.problem, best.lam, proven, tol)
        if certified:
            message += "; certified: no solution above λ"
    if plan.top is not None and best.success and not certified and not clock.expired():
        bound, at_top, said = top_certificate(call.problem, best.lam, plan.top,
                                              plan.top_vector, tol, work=call.work)
        if bound < upper_bound:
            upper_bound, certified, message = bound, at_top, message + said
    if call.why:
        message = f"auto chose {call.name!r}: {call.why}; {message}"
    if plan.note:
        message += f"; {plan.note}"
    # by the compiled kernel when it is loaded (the same steps; ~30 % of a solve at n = 5)
    acc = lean.lam_accuracy(call.work, best.lam, call.work_x(best.x), best.success,
                            call.problem.name)
    message += acc.note
    message += starts_note(found, tol, nit_total)
    return replace(best, status=status, message=message, nit=nit_total,
                   time=time.perf_counter() - clock.start, upper_bound=upper_bound,
                   certified=certified,
                   stats=replace(best.stats, starts=found, condition=acc.condition,
                                 lam_error_bound=acc.bound, lam_trusted=acc.trusted,
                                 equilibration=getattr(call.scaling, "spread", 1.0)))



def _out_of_time(call: Call, exc: OutOfTime | None) -> Solution:
    """The Solution of a solve whose first stage did not fit in the time limit: no pair, status
    "time_limit", the estimate in the message."""
    nan = np.full(call.problem.n, np.nan)
    message = f"auto chose {call.name!r}: {call.why}; {exc}" if call.why else str(exc)
    extras = {} if exc is None else dict(needed_seconds=exc.needed, refused_stage=exc.stage)
    return Solution(lam=float("nan"), x=nan, w=nan.copy(), success=False, residual=float("inf"),
                    nit=0, time=time.perf_counter() - call.clock.start, method=call.name,
                    message=message, status="time_limit", stats=Stats(), extras=extras)


def _via_reduction(call: Call) -> StartSet:
    """The start set of a quadratic problem with M_s and −K_s positive definite: spg (with its
    own start set) on the symmetric 2n reduction (meicp._reduction), its pair mapped back to
    z = (v, λv). When that pair solves the quadratic problem it is the answer (certified at the
    quadratic's own gap when the reduction's cheap certificate holds); else the method starts
    from it, then from its own default start."""
    quadratic, problem, tol = call.quadratic, call.problem, call.tol
    if quadratic is None or not reduction.reducible(quadratic):
        return StartSet()
    red = solve(reduction.symmetric_reduction(quadratic), method="spg", tol=tol,
                starts=call.starts, seed=call.seed, time_limit=call.clock)
    if not np.isfinite(red.lam):    # the reduction's stages did not fit: the method's own start
        return StartSet()
    if not (red.success and red.lam > 0):
        return StartSet()
    z = reduction.to_quadratic(quadratic, red.lam, red.x)
    sol = judge(problem, red.lam, z, tol=tol, method=call.name, nit=red.nit,
                message="spg on the symmetric 2n reduction, mapped back to z = (v, λv) "
                        f"({red.message})")
    if not sol.success:
        return StartSet(z, [None])
    if red.certified:
        # every solution with λ > 0 solves the reduction, whose proven bound holds for them;
        # certified at the quadratic's own gap (its linearization's norms)
        gap = certify_gap(problem, sol.lam, tol)
        sol = replace(sol, upper_bound=red.upper_bound,
                      certified=bool(sol.lam >= red.upper_bound - gap))
    return StartSet(solution=sol)



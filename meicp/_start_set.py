"""The default start set of solve() (formulations/largest.md §5): a few cheap, diverse starts that
find the largest λ on the public sets where one start did not, at a small multiple of its cost.

- spg (symmetric A, B positive definite): the top eigenvector v of (A, B), computed once, gives
  the first start (the better projection of ±v on the cone, the method's own default) and three
  extra ones: the other projection, |v|, and x_C = 1 (independent of v, which a multiple or
  clustered top eigenvalue leaves arbitrary: NEP ck400, ck656). An extra start runs only to the
  method's coarse tolerance, without polish, capped at max(200, 2×) the first start's
  iterations; it is polished and refined only when its coarse λ is above the best one. No extra
  start runs once the best λ is the top eigenvalue of (A, B) to within tol: no solution lies above
  it.
- a quadratic problem with M_s and −K_s positive definite (RANDQEICP): spg, with its own start
  set, on the symmetric 2n reduction (meicp._reduction), whose pairs with λ > 0 map back to
  z = (v, λv); when the pair is a solution of the quadratic problem it is the answer (with the
  reduction's cheap certificate, when it has one; random starts, ``starts`` > 1, are spent on
  the reduction too), else the method starts from it and then from its own default start.
"""
from __future__ import annotations

import numpy as np

from ._bounds import certify_gap, reaches
from ._deadline import Deadline, OutOfTime
from ._linalg import largest_eigpair
from ._problem import MEiCP, QuadraticMEiCP
from ._solution import Solution
from .registry import StartSet

#: the start set is used up to this many unknowns; above it, one start as before (each extra
#: start is a full run of the method: minutes at 10⁶ unknowns)
START_SET_MAX_N = 20_000
#: the extra starts, in order (formulations/largest.md §5 measures each)
EXTRAS = ("ones", "abs", "other")
#: what each start is, as the Solution's message names it
NAMES = dict(top="projected top eigenvector", ones="x_C = 1", abs="|v|, v the top eigenvector",
             other="the other projection of ±v")
#: an extra start's iterations: at most max(CAP_MIN, CAP_FACTOR × the first start's)
CAP_MIN, CAP_FACTOR = 50, 2
#: a coarse λ must exceed the best by this much (in units of ‖A‖₁/‖B‖₁ + |λ|) to be polished
LEVEL = 1e-12


def eigenvector_starts(problem: MEiCP, quadratic: QuadraticMEiCP | None = None,
                       deadline: Deadline | None = None) -> StartSet:
    """spg's start set (the module docstring): the projections of ±v, v the top eigenvector of
    (A, B), then x_C = 1 and |v|. Its eigensolve starts only when it fits in ``deadline``
    (its factorisation predicted, meicp.factorize); when it cannot, the one start x_C = 1, which
    needs no eigensolve, and a note saying why. None of it for a quadratic problem's
    linearization (its pencil is not symmetric) or above START_SET_MAX_N unknowns."""
    if problem.n > START_SET_MAX_N or quadratic is not None:
        return StartSet()
    # at most 60 % of what is left: the method's own iterations need the rest
    clock = Deadline.of(deadline).within(0.6)
    try:
        lam, v, _ = largest_eigpair(problem.A, problem.B, deadline=clock,
                                    label="start eigensolve (the default start set)")
    except OutOfTime as exc:
        return StartSet(ones_start(problem), names=[NAMES["ones"]],
                        note=f"started from x_C = 1: {exc}")
    plus, minus = problem.project(v), problem.project(-v)
    if problem.rayleigh(minus) > problem.rayleigh(plus):   # the better one first, as before
        plus, minus = minus, plus
    extra = dict(ones=ones_start(problem), abs=np.abs(v), other=minus)
    out: list[np.ndarray] = []
    names: list[str] = []
    for c, name in zip([plus] + [extra[e] for e in EXTRAS], ("top",) + EXTRAS):
        if np.any(c) and not any(np.array_equal(c, o) for o in out):
            out.append(c)
            names.append(NAMES[name])
    if not out:
        return StartSet(top=lam, top_vector=v)
    return StartSet(out[0], out[1:], top=lam, top_vector=v, names=names)


def ones_start(problem: MEiCP) -> np.ndarray:
    """x_C = 1, x_F = 0 (x_F = 1 when C is empty): a start on the cone that needs no eigensolve."""
    x = np.zeros(problem.n)
    x[problem.comp_idx if problem.comp_idx.size else problem.free_idx] = 1.0
    return x


def reduction_first(problem: MEiCP, quadratic: QuadraticMEiCP | None = None,
                    deadline: Deadline | None = None) -> StartSet:
    """The start set of a method that takes quadratic problems natively (ipopt's): for a
    quadratic problem, the request to try its symmetric 2n reduction first (meicp._solve runs
    spg there); nothing for a linear one (the method's own start)."""
    if problem.n > START_SET_MAX_N or quadratic is None:
        return StartSet()
    return StartSet(via_reduction=True)


def settled(problem: MEiCP, plan: StartSet, best: Solution | None, tol: float) -> bool:
    """No extra spg start is run: the best λ is the top eigenvalue of (A, B) to within tol (no
    start can do better), or the first start did not converge (the extra starts look for a larger λ,
    not for convergence: ``starts`` > 1 adds random starts for that; on the stress suite's
    cond(B) = 1e10 case each extra start cost the first one's 20000 iterations again)."""
    if plan.top is None:            # a quadratic's fallback: the method's own start after z
        return False
    if best is None or not best.success:
        return True
    return at_top(problem, plan, best, tol)


def at_top(problem: MEiCP, plan: StartSet, best: Solution | None, tol: float) -> bool:
    """The best λ is a solution at the top eigenvalue of (A, B) to within tol: every solution's
    λ is a Rayleigh quotient, so no start, random or not, can find a larger one."""
    if plan.top is None or best is None or not best.success:
        return False
    return reaches(problem, best.lam, plan.top, tol)


def promising(problem: MEiCP, lam: float, best: Solution | None) -> bool:
    """A coarse pair worth polishing: its λ is above the best valid one (by more than round-off,
    LEVEL·(‖A‖₁/‖B‖₁ + |λ|)). spg ascends, so a start heading for a larger solution shows it at
    the coarse tolerance already, up to the coarse error of λ (measured: 1e-10…5e-7 of that
    scale below the limit); one level with or below the best is dropped unpolished: on NEP
    mhd416a and ck400 such starts had reached the best solution itself, on another support
    reading (the polish then cost 4 face solves for nothing)."""
    if best is None or not best.success or not np.isfinite(lam):
        return True
    return bool(lam > best.lam + certify_gap(problem, best.lam, LEVEL))


def iteration_cap(first_nit: int) -> int:
    return max(CAP_MIN, CAP_FACTOR * int(first_nit))

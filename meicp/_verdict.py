"""A stability verdict that never claims more than is proven: stable, unstable or undecided.

    v = meicp._verdict.stability(problem)            # or scene.stability()
    v.verdict, v.lam, v.upper_bound, v.proof

A body is stable when no solution has λ >= 0. The verdict is

- "unstable": a pair (λ, x) with λ >= 0 that the one residual accepts (conventions §2): the mode
  x grows, whatever else is true;
- "stable": a proven upper bound U < 0 (meicp._bounds, meicp.largest: Cholesky proofs that
  survive rounding): no solution has λ >= 0;
- "undecided": neither, i.e. the best λ found is < 0 (or none was found) and the proven bound is
  >= 0 (inf when none was proven) — a nonsymmetric or quadratic problem whose bounds do not
  close, or a search stopped by ``time_limit``.

Cheapest proof first (formulations/largest.md §8): a growth mode from the caller's own
candidates or solve()'s default start set; the unconstrained bound (symmetric parts) or the
quadratic bound; the DNN relaxation at the fixed U = λ/2 < 0 (one SDP on the cone dofs); for a
quadratic problem the viscous pencil below; only then meicp.largest's whole search. The
question is only the sign, so the search stops as soon as either proof is in hand (largest()
itself runs on to a certificate of the largest λ).

A quadratic (visco-elastic) problem (λ²M + λC + K)v = w has one more proof of stability: a
proven U < 0 for the viscous pencil (A, B) = (−K, C) gives vᵀK_s v >= |U|·vᵀC_s v > 0 on the
cone, so with M_s ⪰ 0 (checked exactly: a diagonal mass with entries >= 0) every λ > U has
vᵀ(λ²M + λC + K)v >= λ²vᵀMv + (λ − U)vᵀC_s v > 0 = vᵀw: no solution, and U bounds the
quadratic problem's λ too. The threshold is the same in every regime
(meicp.physics._threshold), and this is why.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import _bounds as bounds
from . import _dnn as dnn_bounds
from ._deadline import Deadline
from ._errors import InputError, MEiCPError
from ._largest import BNB_MAX_C, largest
from ._problem import MEiCP, QuadraticMEiCP, judge
from ._solution import Solution
from ._solve import solve

VERDICTS = ("stable", "unstable", "undecided")
#: under a time limit, DNN relaxations only up to this many cone dofs: SCS (to 1e-10, as
#: meicp._bounds runs it) took 2 s at |C| = 20 (n = 160) and 195 s at |C| = 92 (n = 1288, the
#: DNN at λ/2 of layer-in-matrix at s = 0.045); stopped at a limit of a minute or less its
#: iterate proves nothing, and it would take the time branch and bound could use
SCHUR_MAX_C = 40


@dataclass(frozen=True, eq=False)
class Stability:
    """The verdict and its proof. ``lam``: the largest λ found (a judged solution; NaN when none
    was found, −inf when an exact method found no real λ); ``upper_bound``: the smallest proven
    bound (inf when none was proven or none was computed: an unstable verdict is proven by its
    mode, and bounds are sought only when no growth mode was found first); ``solution``: the
    Solution behind ``lam`` (its ``x`` is the mode), or None; ``proof``: one sentence saying
    what proves the verdict, ``by`` the same in two words; ``time``: seconds."""
    verdict: str
    lam: float
    upper_bound: float
    solution: Solution | None
    proof: str
    time: float
    by: str = ""          # the proof in two words: growth mode, eigen bound, DNN at λ/2, ...

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    @property
    def unstable(self) -> bool:
        return self.verdict == "unstable"

    @property
    def mode(self) -> np.ndarray | None:
        """The growth mode x of an unstable verdict (None otherwise)."""
        return self.solution.x if self.unstable else None

    def __repr__(self) -> str:
        return (f"Stability({self.verdict}: λ = {self.lam:.6g}, bound {self.upper_bound:.6g}, "
                f"{self.time:.3g} s; {self.proof})")


def stability(problem, *, time_limit: float | None = None, tol: float = 1e-10, found=(),
              starts: int = 4, seed: int = 0, dnn: bool = True, branch: bool = True,
              max_nodes: int | None = None, blas_threads: int | None = 1) -> Stability:
    """The verdict on ``problem`` (an MEiCP, its 2n linearization of a quadratic problem, or a
    QuadraticMEiCP); see the module docstring. ``found``: the caller's own Solutions of this
    problem (re-judged here; None entries skipped), e.g. from better starts; when one of them
    is valid, solve() is not run again (largest() still runs its own). ``time_limit`` caps the
    search (a verdict then undecided says so; above SCHUR_MAX_C cone dofs it also drops the
    DNN relaxations, for which SCS needs minutes there). ``starts``, ``seed``, ``dnn``,
    ``branch``, ``max_nodes``, ``blas_threads`` go to meicp.largest."""
    if not isinstance(problem, MEiCP | QuadraticMEiCP):
        raise InputError("stability() takes an MEiCP or a QuadraticMEiCP, got "
                         f"{type(problem).__name__}.")
    if time_limit is not None and not time_limit > 0:
        raise InputError(f"time_limit must be positive seconds or None, got {time_limit}.")
    t0 = time.perf_counter()
    deadline = Deadline(time_limit, t0)
    quadratic = problem if isinstance(problem, QuadraticMEiCP) else problem.quadratic
    best = None
    for sol in found:
        if sol is not None:
            best = _better(best, judge(problem, sol.lam, sol.x, tol=tol, method=sol.method))
    if best is None or not best.success:
        best = _better(best, solve(problem, tol=tol, seed=seed, time_limit=deadline.seconds_left()))
    if _grows(best):
        return _verdict("unstable", best, math.inf, t0, _mode_proof(problem, best, tol),
                        "growth mode")

    U, how = _cheap_bound(problem, quadratic, best, dnn, limited=deadline.limited)
    if U < 0:
        return _verdict("stable", best, U, t0, f"proven bound {U:.6g} < 0 ({how})", _short(how))
    # under a time limit, no SDP on many cone dofs (largest()'s would not stop in time either)
    big = deadline.limited and problem.comp_idx.size > SCHUR_MAX_C
    options = dict(tol=tol, starts=starts, seed=seed, dnn=dnn and not big, branch=branch,
                   blas_threads=blas_threads)
    if max_nodes is not None:
        options["max_nodes"] = max_nodes
    if quadratic is not None and not deadline.expired():
        Uv, how_v = _viscous_bound(quadratic, deadline, options)
        if Uv < 0:
            return _verdict("stable", best, min(U, Uv), t0,
                            f"the viscous pencil (−K, C) has proven bound {Uv:.6g} < 0 ({how_v}) "
                            "and M is diagonal >= 0: no λ > that bound", "viscous pencil")
    # largest() adds the DNN and branch and bound (|C| <= largest.BNB_MAX_C); without either
    # (a time limit and many cone dofs) it would add random starts only: skipped
    if big and problem.comp_idx.size > BNB_MAX_C:
        how += (f"; under a time limit, |C| = {problem.comp_idx.size} > {SCHUR_MAX_C}: no DNN, "
                "no branch and bound")
    elif not deadline.expired():
        sol = largest(problem, time_limit=deadline.seconds_left(), **options)
        best = _better(best, sol)
        if sol.upper_bound < U:
            U, how = sol.upper_bound, "meicp.largest: " + ", ".join(sol.extras.get("bounds", []))
        if _grows(best):
            return _verdict("unstable", best, U, t0, _mode_proof(problem, best, tol), "growth mode")
        if U < 0:
            return _verdict("stable", best, U, t0, f"proven bound {U:.6g} < 0 ({how})", _short(how))
    why = "the search stopped at time_limit; " if deadline.expired() else ""
    lam = _lam(best)
    seen = f"best λ found {lam:.6g} < 0" if np.isfinite(lam) else (
        "no real λ found" if lam == -math.inf else "no solution found")
    return _verdict("undecided", best, U, t0,
                    f"{why}{seen} but the proven bound is {U:.6g} >= 0 ({how})")


# -- the pieces ------------------------------------------------------------------------------
def _grows(sol: Solution | None) -> bool:
    return sol is not None and sol.success and sol.lam >= 0


def _better(a: Solution | None, b: Solution | None) -> Solution | None:
    """The valid solution with the larger λ (a failed one only when neither is valid)."""
    if a is None or (b is not None and b.success and (not a.success or b.lam > a.lam)):
        return b
    return a


def _lam(sol: Solution | None) -> float:
    if sol is None:
        return math.nan
    if sol.success:
        return float(sol.lam)
    return -math.inf if sol.status == "no_solution" else math.nan


def _mode_proof(problem, sol: Solution, tol: float) -> str:
    delta = bounds.certify_gap(problem, sol.lam, tol)
    marginal = (f"; marginal: λ < δ = {delta:.3g}, the residual's tol in λ"
                if sol.lam < delta else "")
    return (f"a growth mode: λ = {sol.lam:.6g} >= 0 with residual {sol.residual:.3g} <= tol "
            f"{tol:g} ({sol.method}){marginal}")


def _cheap_bound(problem, quadratic, best: Solution | None, dnn: bool = True,
                 limited: bool = False) -> tuple[float, str]:
    """The cheap proofs, proven bounds (inf when none): a quadratic problem's own bound; a
    linear one's unconstrained top eigenvalue λ_max(A_s, B_s), then, when that is >= 0 but a
    solution λ < 0 is known, the DNN relaxation on the Schur complement at the fixed
    U = λ/2 < 0 (one small SDP on the cone dofs: the sign is the question, not λ itself;
    skipped without ``dnn``, and under a time limit above SCHUR_MAX_C cone dofs, where SCS needs
    minutes)."""
    if quadratic is not None:
        return bounds.quadratic_bound(quadratic), "the quadratic bound"
    P = bounds.pencil(problem)
    if P is None:
        return math.inf, "B_s not proven positive definite: no bound"
    U = bounds.eigen_bound(P)
    if (U < 0 or not dnn or best is None or not best.success or not best.lam < 0
            or (limited and problem.comp_idx.size > SCHUR_MAX_C)):
        return U, "the unconstrained top eigenvalue"
    Us, info = dnn_bounds.schur_dnn_bound(P, best.lam, best.x, -best.lam)
    if Us < U:
        return Us, f"the DNN relaxation at U = λ/2 ({info.get('dnn')})"
    return U, "the unconstrained top eigenvalue"


def _viscous_bound(quadratic: QuadraticMEiCP, deadline, options) -> tuple[float, str]:
    """A proven bound for the viscous pencil (−K, C) on the quadratic's cone, when M is
    diagonal with entries >= 0 (inf otherwise): module docstring. Its own verdict (every proof
    above, largest() included, within the time left) decides."""
    M = quadratic.M
    diagonal = M.diagonal() if hasattr(M, "diagonal") else np.diagonal(M)
    if not (bounds.is_diagonal(M) and np.all(diagonal >= 0)):
        return math.inf, "M not diagonal: not tried"
    viscous = MEiCP(-quadratic.K, quadratic.C, quadratic.free,
                    name=f"{quadratic.name} (viscous pencil)")
    try:
        verdict = stability(viscous, time_limit=deadline.seconds_left(), **options)
    except MEiCPError as exc:      # e.g. C not definite: this proof does not apply
        return math.inf, f"viscous pencil not solved ({exc})"
    return verdict.upper_bound, verdict.proof


def _verdict(verdict, best, U, t0, proof, by="") -> Stability:
    return Stability(verdict, _lam(best), float(U), best, proof, time.perf_counter() - t0, by)


def _short(how: str) -> str:
    for key, short in (("meicp.largest", "largest"), ("DNN", "DNN at λ/2"),
                       ("quadratic", "quadratic bound"), ("eigenvalue", "eigen bound")):
        if key in how:
            return short
    return how

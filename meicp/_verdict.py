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
quadratic bound; copositivity of U·B_s − A_s on the cone at U = λ/10 < 0 (meicp._copositive: the
DNN relaxation on the cone dofs, the cone cut into parts where it is not tight, each part's
certificate a rounding-safe Cholesky proof); for a quadratic problem the viscous pencil below;
only then meicp.largest's whole search. The question is only the sign, so the search stops as
soon as either proof is in hand (largest() itself runs on to a certificate of the largest λ),
and U is placed where the certificate has the most room: every solution has λ <= the largest
found λ* < U, so U·B_s − A_s has the margin (U − λ*)·B_s on the cone, 90 % of |λ*| at λ*/10.

A quadratic (visco-elastic) problem (λ²M + λC + K)v = w has one more proof of stability: a
proven U < 0 for the viscous pencil (A, B) = (−K, C) gives vᵀK_s v >= |U|·vᵀC_s v > 0 on the
cone, so with M_s ⪰ 0 (checked exactly: a diagonal mass with entries >= 0) every λ > U has
vᵀ(λ²M + λC + K)v >= λ²vᵀMv + (λ − U)vᵀC_s v > 0 = vᵀw: no solution, and U bounds the
quadratic problem's λ too. The threshold is the same in every regime
(meicp.physics._threshold), and this is why.
"""
from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from . import _bounds as bounds
from ._copositive import prove_copositive
from ._deadline import Deadline
from ._errors import MEiCPError, SolverError
from ._largest import check_call, guarded, in_time, largest
from ._problem import MEiCP, QuadraticMEiCP, judge
from ._solution import Solution
from ._solve import solve

log = logging.getLogger("meicp")

VERDICTS = ("stable", "unstable", "undecided")
#: the copositivity proof is sought at U = MARGIN_SHARE·λ (λ < 0 the largest found): the
#: certificate's room is (U − λ)·B_s, and the bound itself is not the question
MARGIN_SHARE = 0.1


@dataclass(frozen=True, eq=False)
class Stability:
    """A stability verdict and its proof, as :func:`stability` returns it.

    Attributes
    ----------
    verdict : str
        "stable", "unstable" or "undecided" (VERDICTS).
    lam : float
        The largest λ found (a judged solution); NaN when none was found, −inf when an exact
        method found no real λ.
    upper_bound : float
        The smallest proven bound; inf when none was proven or none was computed (an unstable
        verdict is proven by its mode, and bounds are sought only when no growth mode was
        found first).
    solution : Solution or None
        The Solution behind ``lam`` (its ``x`` is the mode), or None.
    proof : str
        One sentence saying what proves the verdict.
    time : float
        Seconds taken.
    by : str
        The proof in a few words ("growth mode", "eigen bound", "DNN relaxation", "DNN on cone
        parts", ...).
    """
    verdict: str
    lam: float
    upper_bound: float
    solution: Solution | None
    proof: str
    time: float
    by: str = ""          # the proof in a few words (the Attributes above)

    @property
    def stable(self) -> bool:
        """Whether the verdict is "stable" (proven: no solution has λ >= 0)."""
        return self.verdict == "stable"

    @property
    def unstable(self) -> bool:
        """Whether the verdict is "unstable" (proven by a growth mode with λ >= 0)."""
        return self.verdict == "unstable"

    @property
    def mode(self) -> np.ndarray | None:
        """The growth mode x of an unstable verdict (None otherwise)."""
        return self.solution.x if self.unstable and self.solution is not None else None

    def __repr__(self) -> str:
        return (f"Stability({self.verdict}: λ = {self.lam:.6g}, bound {self.upper_bound:.6g}, "
                f"{self.time:.3g} s; {self.proof})")


def stability(problem: MEiCP | QuadraticMEiCP, *, time_limit: float | Deadline | None = None,
              tol: float = 1e-10, found: Iterable[Solution | None] = (), starts: int = 4,
              seed: int = 0, dnn: bool = True, branch: bool = True,
              max_nodes: int | None = None, blas_threads: int | None = 1) -> Stability:
    """The verdict on ``problem``: stable, unstable or undecided, each only as far as proven.

    Parameters
    ----------
    problem : MEiCP or QuadraticMEiCP
        An MEiCP (e.g. the 2n linearization of a quadratic problem) or a QuadraticMEiCP.
    time_limit : float or Deadline, optional
        Seconds, or a ``meicp.Deadline`` shared with a caller (nested calls share one clock):
        the verdict ends within max(1.5·T, T + 1 s); one undecided for lack of time says so.
    tol : float
        The residual's tolerance (a growth mode must meet it).
    found : iterable of Solution or None
        The caller's own Solutions of this problem (re-judged here; None entries skipped), e.g.
        from better starts; when one is valid, solve() is not run again.
    starts, seed, dnn, branch, max_nodes, blas_threads
        As in meicp.largest; ``dnn=False`` also drops the copositivity proof.

    Returns
    -------
    Stability
        The verdict, the largest λ found, the proven bound and the proof (module docstring).

    Raises
    ------
    InputError
        Not an MEiCP or QuadraticMEiCP, or a time_limit that is not positive.
    MEiCPError
        Every failure inside is one (a numerical failure not absorbed as a skipped bound is a
        SolverError).
    """
    check_call("stability()", problem, time_limit)
    clock = Deadline.of(time_limit)
    options = dict(tol=tol, starts=starts, seed=seed, dnn=dnn, branch=branch,
                   blas_threads=blas_threads)
    if max_nodes is not None:
        options["max_nodes"] = max_nodes
    try:
        with threadpool_limits(limits=blas_threads, user_api="blas"):
            return _stability(problem, clock, found, options)
    except MEiCPError:
        raise
    except Exception as exc:  # noqa: BLE001  (the error family is the promise: say what failed)
        raise SolverError(f"stability() failed inside: {type(exc).__name__}: {exc}") from exc


def _stability(problem, clock: Deadline, found, options) -> Stability:
    t0 = time.perf_counter()
    tol = options["tol"]
    quadratic = problem if isinstance(problem, QuadraticMEiCP) else problem.quadratic
    best = None
    for sol in found:
        if sol is not None:
            best = _better(best, judge(problem, sol.lam, sol.x, tol=tol, method=sol.method))
    if best is None or not best.success:
        best = _better(best, solve(problem, tol=tol, seed=options["seed"], time_limit=clock))
    if best is not None and _grows(best):
        return _verdict("unstable", best, math.inf, t0, _mode_proof(problem, best, tol),
                        "growth mode")

    U, how = _cheap_bound(problem, quadratic, clock)
    if U < 0:
        return _verdict("stable", best, U, t0, f"proven bound {U:.6g} < 0 ({how})", _short(how))
    if quadratic is None and options["dnn"]:
        Uc, how_c, by, best = _copositive_bound(problem, best, clock, tol)
        if _grows(best):
            return _verdict("unstable", best, math.inf, t0, _mode_proof(problem, best, tol),
                            "growth mode")
        if Uc < 0:
            return _verdict("stable", best, Uc, t0, f"proven bound {Uc:.6g} < 0 ({how_c})", by)
        how += f"; {how_c}"
    if quadratic is not None and not clock.expired():
        Uv, how_v = _viscous_bound(quadratic, clock, options)
        if Uv < 0:
            return _verdict("stable", best, min(U, Uv), t0,
                            f"the viscous pencil (−K, C) has proven bound {Uv:.6g} < 0 ({how_v}) "
                            "and M is diagonal >= 0: no λ > that bound", "viscous pencil")
    if not clock.expired():
        sol = largest(problem, time_limit=clock, **options)
        best = _better(best, sol)
        if sol.upper_bound < U:
            U, how = sol.upper_bound, "meicp.largest: " + ", ".join(sol.extras.get("bounds", []))
        if best is not None and _grows(best):
            return _verdict("unstable", best, U, t0, _mode_proof(problem, best, tol), "growth mode")
        if U < 0:
            return _verdict("stable", best, U, t0, f"proven bound {U:.6g} < 0 ({how})", _short(how))
    why = "the search stopped at time_limit; " if clock.expired() else ""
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


def _cheap_bound(problem, quadratic, clock: Deadline) -> tuple[float, str]:
    """The cheap proofs, proven bounds (inf when none): a quadratic problem's own bound, a linear
    one's unconstrained top eigenvalue λ_max(A_s, B_s)."""
    notes: list[str] = []       # what a time limit skipped (in_time)
    if quadratic is not None:
        U = in_time(lambda: guarded(lambda: bounds.quadratic_bound(quadratic, deadline=clock),
                                    math.inf, "quadratic bound"),
                    math.inf, "quadratic bound", notes)
        return U, notes[0] if notes else "the quadratic bound"
    if clock.expired():
        return math.inf, "no bound: the time limit had passed"
    P = in_time(lambda: guarded(lambda: bounds.pencil(problem, clock), None, "pencil"), False,
                "proof that B_s is positive definite", notes)
    if P is None:
        return math.inf, "B_s not proven positive definite: no bound"
    if not P:
        return math.inf, notes[0]
    U = in_time(lambda: guarded(lambda: bounds.eigen_bound(P, deadline=clock), math.inf,
                                "eigen bound"), math.inf, "eigen bound", notes)
    return U, notes[0] if notes else "the unconstrained top eigenvalue"


def _copositive_bound(problem, best: Solution | None, clock: Deadline, tol: float):
    """(U, how, by, best): U < 0 when U·B_s − A_s is proven copositive on the cone at
    U = MARGIN_SHARE·λ (meicp._copositive), λ < 0 the largest found. A point of the cone above U
    found on the way is a start for solve(): a larger λ (maybe >= 0) is sought from it, and the
    proof tried once more at the new λ."""
    if best is None or not best.success or not best.lam < 0:
        return math.inf, "copositivity not tried: no solution with λ < 0 at hand", "", best
    if clock.expired():
        return math.inf, "copositivity not tried: the time limit had passed", "", best
    notes: list[str] = []
    P = in_time(lambda: guarded(lambda: bounds.pencil(problem, clock), None, "pencil"), False,
                "copositivity (its proof that B_s is positive definite)", notes)
    if not P:
        return math.inf, notes[0] if notes else \
            "copositivity not tried: B_s not proven positive definite", "", best
    how = ""
    for _ in range(2):
        if clock.expired():
            break
        U = MARGIN_SHARE * best.lam
        result = guarded(lambda: prove_copositive(P, U, deadline=clock), None, "copositivity")
        if result is None:
            return math.inf, "copositivity failed inside", "", best
        how = result.describe()
        if result.proven:
            by = "DNN relaxation" if result.parts == 1 else "DNN on cone parts"
            return U, f"the DNN relaxation {how}", by, best
        if result.point is None:
            break
        sol = solve(problem, tol=tol, x0=result.point, time_limit=clock)
        if not (sol.success and sol.lam > best.lam):
            break
        log.info("stability: a larger λ = %.6g from the point the relaxation found above U",
                 sol.lam)
        best = sol
        if _grows(best):
            break
    return math.inf, how or "copositivity not tried: the time limit", "", best


def _viscous_bound(quadratic: QuadraticMEiCP, clock: Deadline, options) -> tuple[float, str]:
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
        verdict = stability(viscous, time_limit=clock, **options)
    except MEiCPError as exc:      # e.g. C not definite: this proof does not apply
        return math.inf, f"viscous pencil not solved ({exc})"
    return verdict.upper_bound, verdict.proof


def _verdict(verdict, best, U, t0, proof, by="") -> Stability:
    return Stability(verdict, _lam(best), float(U), best, proof, time.perf_counter() - t0, by)


def _short(how: str) -> str:
    for key, short in (("meicp.largest", "largest"), ("DNN", "DNN relaxation"),
                       ("quadratic", "quadratic bound"), ("eigenvalue", "eigen bound")):
        if key in how:
            return short
    return how

"""Stability of a loaded body: the largest growth rate and the critical loading.

Since K(s) = K_e + s·G₁ (G₁ the geometric stiffness of unit shortening), the body is stable
(no λ ≥ 0 in any regime) exactly while K(s) stays copositive on the contact cone: the critical
shortening is the same in all three regimes and equals 1/θ, θ the largest eigenvalue of the
EiCP (A = −G₁, B = K_e). :func:`critical_shortening` brackets it by the stability verdict
(meicp._verdict: a growth mode proves instability, a proven bound < 0 stability; else
undecided), halving wide brackets and placing the last steps a margin either side of the
threshold estimated from λ (:func:`next_loading`), and says whether its bracket is proven at
both ends or only an upper bound;
:func:`critical_shortening_eicp` from that EiCP directly, by a local solver (an upper bound).
Each uses the other's modes as starts.

The loads themselves (far-field strains, bond forces) are in meicp.assembly._loading.

Over 400 lines: one concern, the threshold of stability: the largest growth, the bisection on
the verdict and the buckling EiCP share their starts and builders; about a third of the lines
are the numpydoc sections of the public functions and of CriticalLoad.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._deadline import Deadline
from .._errors import InputError, MEiCPError, NotSolved
from .._linalg import largest_eigpair
from .._problem import MEiCP
from .._solution import Solution
from .._solve import solve
from .._verdict import stability
from ..registry import get
from ..scenes import build

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..scenes import Scene

log = logging.getLogger("meicp")

#: seconds per loading in critical_shortening: its local solves and its verdict, one clock
PROOF_SECONDS = 30.0


@dataclass
class CriticalLoad:
    """The loading at which the body turns unstable, bracketed by a stable and an unstable value.

    Every loading tried has a verdict (meicp._verdict.stability). ``unstable`` is always proven
    (a growth mode); ``stable`` is proven when ``stable_proven``, and ``bracketed`` says both are:
    the threshold then lies in [stable, unstable] by proof. Otherwise some step was undecided
    (no λ >= 0 found, no bound < 0 proven) and treated as stable, so ``unstable`` is an upper
    bound on the threshold and ``proven_stable`` (the largest loading proven stable, NaN when
    none) a proven lower one: the stable loadings form an interval (K(s) = K_e + s·G₁ is linear
    in s, and copositivity is a convex condition).

    Made by :func:`critical_shortening`.

    Attributes
    ----------
    value : float
        The midpoint of the final bracket (in the unit of ``parameter``: a shortening is a
        dimensionless strain).
    stable : float
        The largest loading found stable (largest λ < 0, or undecided).
    unstable : float
        The smallest loading found unstable (a growth mode, λ >= 0).
    parameter : str
        The scene parameter that was varied.
    regime : str
        The regime whose problems were solved.
    evaluations : list of (float, float)
        (loading, largest λ) in the order tried.
    verdicts : list of (float, str, float, float)
        (loading, verdict, λ, upper bound) in that order.
    stable_proven : bool
        The verdict at ``stable`` is "stable" (a bound < 0).
    unstable_proven : bool
        The verdict at ``unstable`` is "unstable" (a growth mode).
    proven_stable : float
        The largest loading proven stable (NaN when none).
    seconds : list of float
        Wall seconds of each step, in that order.
    """
    value: float                      # the midpoint of the final bracket
    stable: float                     # largest loading found stable (largest λ < 0)
    unstable: float                   # smallest loading found unstable (largest λ >= 0)
    parameter: str                    # the scene parameter that was varied
    regime: str
    evaluations: list = field(default_factory=list)   # (loading, largest λ) in the order tried
    verdicts: list = field(default_factory=list)      # (loading, verdict, λ, bound) in that order
    stable_proven: bool = False       # the verdict at ``stable`` is "stable" (a bound < 0)
    unstable_proven: bool = False     # the verdict at ``unstable`` is "unstable" (a growth mode)
    proven_stable: float = float("nan")   # the largest loading proven stable
    seconds: list = field(default_factory=list)   # wall seconds of each step, in that order

    @property
    def bracketed(self) -> bool:
        """The threshold lies in [stable, unstable] by proof at both ends."""
        return self.stable_proven and self.unstable_proven

    def __repr__(self) -> str:
        proof = "proven bracket" if self.bracketed else (
            f"upper bound; proven stable up to {self.proven_stable:.6g}")
        return (f"CriticalLoad({self.parameter} = {self.value:.6g}, bracket [{self.stable:.6g}, "
                f"{self.unstable:.6g}] ({proof}), regime {self.regime!r}, "
                f"{len(self.evaluations)} evaluations)")


def _builder(scene, params: dict, parameter: str):
    if callable(scene):
        if params:
            raise InputError("scene parameters go into the callable itself when scene is a "
                             "callable.")
        return scene
    if parameter in params:
        raise InputError(f"{parameter!r} is the value being searched: do not also pass it as a "
                         "parameter.")
    return lambda value: build(scene, **{parameter: value}, **params)


def held_contact_start(problem: MEiCP) -> np.ndarray | None:
    """A start for local solvers: the top eigenvector of the face with every contact dof held.

    The face x_C = 0 is the body pressed against all its obstacles; its top eigenvector is the
    fastest mode there, and it lies on the cone.

    Parameters
    ----------
    problem : MEiCP
        The problem to start on.

    Returns
    -------
    ndarray or None
        The start, (n,), zero on the contact dofs; None when there are no free or no contact
        dofs, or the pencil is not symmetric definite.
    """
    if problem.free_idx.size == 0 or problem.comp_idx.size == 0:
        return None
    if not (problem.is_symmetric and problem.B_is_spd):
        return None
    A_ff, B_ff, face = problem.face(np.array([], dtype=np.int64))
    _, v, _ = largest_eigpair(A_ff, B_ff)
    x = np.zeros(problem.n)
    x[face] = v
    return x


def _best_solution(problem, *, method: str, tol: float, starts: int, seed, extra_starts=(),
                   found: Solution | None = None, time_limit=None):
    """solve() from its default start(s) (unless ``found`` is that result already) and, when
    the method takes a start, from each of ``extra_starts`` too (None entries skipped); the
    valid solution with the largest λ. ``time_limit``: seconds or a Deadline, shared."""
    sol = found if found is not None else solve(problem, method=method, tol=tol, starts=starts,
                                                seed=seed, time_limit=time_limit)
    if not get(sol.method).uses_start:
        return sol
    for x0 in extra_starts:
        if x0 is None:
            continue
        x0 = np.asarray(x0, dtype=np.float64)
        if x0.size * 2 == problem.n:       # a displacement start for the 2n form: z = (v, 0)
            x0 = np.concatenate([x0, np.zeros(x0.size)])
        alt = solve(problem, method=sol.method, tol=tol, x0=x0, seed=seed, time_limit=time_limit)
        if alt.success and (not sol.success or alt.lam > sol.lam):
            sol = alt
    return sol


def largest_growth(scene: Scene, regime: str | None = None, *, method: str = "auto",
                   tol: float = 1e-10, starts: int = 1,
                   seed: int | np.random.Generator | None = 0,
                   extra_starts: Iterable[ArrayLike | None] = (),
                   time_limit: float | Deadline | None = None) -> Solution | None:
    """The solution with the largest λ of the scene's problem (in ``regime``), judged.

    A local method (one that takes a start) runs from its default start(s), from
    :func:`held_contact_start` and from ``extra_starts``; the larger valid λ is kept: on
    "layer-in-matrix" each start alone misses the largest λ at some loadings. Returns None when
    an exact method (enumeration, dense eig) finds no real λ at all (an underdamped
    visco-elastic body: no real growth). Raises NotSolved when no run reaches ``tol`` (the
    sign of λ would be a guess). ``time_limit`` (seconds or a Deadline) is shared by the
    solves.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The loaded body.
    regime : str, optional
        The regime whose problem is solved (default: the scene's own).
    method : str, optional
        The method for solve() (default "auto").
    tol : float, optional
        The residual a solution must reach.
    starts : int, optional
        The size of the default start set.
    seed : int or Generator or None, optional
        For the random starts.
    extra_starts : iterable of array_like or None, optional
        More starts for a local method (None entries skipped; a displacement start of the 2n
        form is padded with zero velocities).
    time_limit : float or Deadline, optional
        Seconds (or a Deadline) shared by all the solves.

    Returns
    -------
    Solution or None
        The judged solution with the largest λ (the canonical eigenvalue: μ = λ² in the
        elastic regime, meicp.assembly.Regime.growth_rate gives the growth rate); None when
        an exact method finds no real λ.

    Raises
    ------
    NotSolved
        No run reached ``tol``.
    """
    problem = scene.problem(regime)
    sol = _best_solution(problem, method=method, tol=tol, starts=starts, seed=seed,
                         extra_starts=(held_contact_start(problem), *extra_starts),
                         time_limit=time_limit)
    if sol.status == "no_solution":
        return None  # an exact method (enumerate, eig) found no real eigenvalue at all
    if not sol.success:
        raise NotSolved(f"the solver did not reach tol {tol:g} on {problem.name} ({sol.message}): "
                         "the stability of this state is undecided; try more starts or another "
                         "method.")
    return sol


#: seconds of the default start set in a step of critical_shortening once the growth and
#: buckling modes have given a solution
DEFAULT_SECONDS = 3.0
#: the local solves of a step share a clock of this share of its time limit (ending within its
#: promise, 1.5 times that), the verdict has the rest: on layer-in-matrix without the lid, the
#: solves from the growth and the buckling modes took 14.5 and 15 s at s = 0.0175 (polish) and
#: left the verdict none
LOCAL_SHARE = 1 / 3


def _from_starts(problem, starts, *, method: str, tol: float, seed, time_limit):
    """The valid solution with the largest λ from solve() at each start (a displacement start
    of the 2n form padded with zero velocities), or None (no starts, or none valid)."""
    best = None
    for x0 in starts:
        x0 = np.asarray(x0, dtype=np.float64)
        if x0.size * 2 == problem.n:
            x0 = np.concatenate([x0, np.zeros(x0.size)])
        sol = solve(problem, method=method, tol=tol, x0=x0, seed=seed, time_limit=time_limit)
        if sol.success and (best is None or sol.lam > best.lam):
            best = sol
        if not get(sol.method).uses_start:
            break            # an exact method: every start gives the same answer
    return best


#: the final steps of critical_shortening sit these shares of rtol below and above the threshold
#: estimated from λ (linear in the loading near it): a stable verdict needs room to be proven
#: (its certificate's margin is about |λ|), an unstable one only a growth mode, which a local
#: solver finds at any λ >= 0
STABLE_MARGIN, UNSTABLE_MARGIN = 0.7, 0.2
#: the bracket is narrow enough for that estimate below this share of its upper end (on
#: layer-in-matrix λ(s) is linear to 2 % within ±4 % of the threshold); wider, it is halved
NARROW = 0.05


def next_loading(lo: float, hi: float, evaluations, rtol: float) -> float:
    """Where critical_shortening evaluates next in the bracket [lo, hi] (stable at lo, unstable
    at hi), from ``evaluations``, the (loading, λ) pairs so far.

    Wide brackets are halved. Once narrower than NARROW·hi, the threshold is estimated from
    the two evaluations nearest to it (the smallest |λ|: λ is linear in the loading there, and a
    secant through the far end of the bracket is not), s* = s₁ − λ₁(s₂ − s₁)/(λ₂ − λ₁), and
    the next step is placed STABLE_MARGIN·rtol·s* below it (then UNSTABLE_MARGIN·rtol·s*
    above it): that bracket ends the search, and at that distance from the threshold the stable
    verdict has a margin of about |dλ/ds|·0.7·rtol·s* to prove, where a midpoint may land
    arbitrarily close to it."""
    width = hi - lo
    mid = 0.5 * (lo + hi)
    if width > NARROW * hi:
        return mid
    near = sorted(((abs(lam), s, lam) for s, lam in evaluations
                   if np.isfinite(lam) and lo - width <= s <= hi + width), key=lambda t: t[0])
    points: dict[float, float] = {}
    for _, s, lam in near:
        points.setdefault(s, lam)
        if len(points) == 2:
            break
    if len(points) < 2:
        return mid
    (s1, l1), (s2, l2) = points.items()
    if l1 == l2:
        return mid
    est = s1 - l1 * (s2 - s1) / (l2 - l1)
    if not lo < est < hi:
        return mid
    below, above = STABLE_MARGIN * rtol * est, UNSTABLE_MARGIN * rtol * est
    if est - lo > 1.2 * below:
        target = est - below
    elif hi - est > 1.5 * above:
        target = est + above
    else:
        return mid
    return float(min(max(target, lo + 0.01 * width), hi - 0.01 * width))


def critical_shortening(scene: str | Callable[[float], Scene] = "layer-in-matrix", *,
                        parameter: str = "shortening", lo: float = 0.0,
                        hi: float | None = None, rtol: float = 1e-3, max_load: float = 1.0,
                        regime: str | None = None, method: str = "auto", tol: float = 1e-10,
                        starts: int = 1, seed: int = 0,
                        time_limit: float | None = PROOF_SECONDS,
                        **params: Any) -> CriticalLoad:
    """The critical shortening (or any loading ``parameter``) by bisection on the verdict.

    Below it every λ < 0 (stable), above it some λ >= 0 (growth).

    ``scene`` is a scene name (``params`` are its other parameters) or a callable value → Scene.
    ``lo`` must be stable; without ``hi`` the loading is doubled from max(2·lo, 0.01) until the
    body is unstable (at most ``max_load``). Stops when the bracket is narrower than rtol·value.
    The threshold is the same in every regime (module docstring); the viscous and elastic ones
    are symmetric with B positive definite, so "auto" solves them at any size.

    Each loading gets a verdict (meicp._verdict.stability): the local solver runs first from its
    default start, the held-contact start, the buckling mode (:func:`buckling_mode`) and the
    last growth mode found (on "layer-in-matrix" single starts miss the largest λ); a growth
    mode proves instability; otherwise the bounds (copositivity on the cone, then
    meicp.largest's) are sought. ``time_limit`` is one clock per loading, the local solves and
    the verdict together (None: no limit). The bracket is halved while wide; once narrow, the
    steps are placed a margin below and above the threshold estimated from λ
    (:func:`next_loading`), where each verdict can be proven. An undecided step counts as
    stable, so the result is a proven bracket when ``bracketed``, else an upper bound
    (CriticalLoad says which).

    Parameters
    ----------
    scene : str or callable, optional
        A scene name, or a callable from the loading's value to a Scene.
    parameter : str, optional
        The loading varied (default "shortening", a dimensionless strain).
    lo : float, optional
        A stable loading (default 0).
    hi : float, optional
        An unstable loading (default: found by doubling).
    rtol : float, optional
        The bracket's width at which to stop, relative to its upper end; in (0, 1).
    max_load : float, optional
        The largest loading tried while doubling.
    regime : str, optional
        The regime whose problems are solved (default: the scene's own).
    method : str, optional
        The local method for solve() (default "auto").
    tol : float, optional
        The residual a solution must reach.
    starts : int, optional
        The size of the default start set.
    seed : int, optional
        For the random starts.
    time_limit : float or None, optional
        Seconds per loading, the local solves and the verdict together (None: no limit).
    **params
        The scene's other parameters (only with a scene name).

    Returns
    -------
    CriticalLoad
        The final bracket, each loading's verdict, and whether the bracket is proven.

    Raises
    ------
    InputError
        rtol outside (0, 1), lo or hi out of order, the body unstable at lo or stable at hi,
        ``parameter`` also given in ``params``.
    NotSolved
        No instability up to ``max_load``.
    """
    if not (0 < rtol < 1):
        raise InputError(f"rtol must lie in (0, 1), got {rtol}.")
    if lo < 0 or (hi is not None and hi <= lo):
        raise InputError(f"need 0 <= lo < hi, got lo={lo}, hi={hi}.")
    make = _builder(scene, params, parameter)
    evaluations, verdicts = [], []
    used_regime = []
    try:          # the mode that buckles first: the best start near the threshold
        buckled = [buckling_mode(make, method=method, tol=tol, seed=seed)[1]]
    except MEiCPError:
        buckled = []  # no positive definite K_e (a purely viscous body): no buckling EiCP
    # the growth mode (displacement part) of the last unstable state
    grown: list[np.ndarray] = []
    seconds = []      # wall seconds of each step

    def unstable(value: float) -> bool:
        clock = Deadline(time_limit)
        sc = make(value)
        used_regime.append(regime or sc.regime)
        problem = sc.problem(regime)
        # the last growth mode and the buckling mode first: near the threshold spg converges
        # from them in a few hundred iterations, where from the default start set it crept for
        # 10 s on layer-in-matrix; the default set then gets DEFAULT_SECONDS (it is the start
        # that matters far from the threshold, where it is fast)
        local_clock = Deadline(LOCAL_SHARE * time_limit) if time_limit is not None else clock
        sol = _from_starts(problem, grown + buckled, method=method, tol=tol, seed=seed,
                           time_limit=local_clock)
        known = sol is not None and sol.success
        try:
            local = largest_growth(sc, regime, method=method, tol=tol, starts=starts, seed=seed,
                                   time_limit=Deadline(min(DEFAULT_SECONDS, local_clock.left()))
                                   if known and clock.limited else local_clock)
        except NotSolved:
            local = None    # no local solution: the verdict runs its own search
        if local is not None and (sol is None or not sol.success
                                  or (local.success and local.lam > sol.lam)):
            sol = local
        verdict = stability(problem, found=[sol] if sol is not None else [], tol=tol, seed=seed,
                            time_limit=clock)
        if verdict.unstable and verdict.solution is not None:
            grown[:] = [sc.expand(verdict.solution.x)[sc.boundary.kept] * sc.boundary.sign]
        evaluations.append((float(value), float(verdict.lam)))
        verdicts.append((float(value), verdict.verdict, float(verdict.lam),
                         float(verdict.upper_bound)))
        log.info("critical_shortening: %s = %.6g: %s (λ = %.6g; %.1f s, the verdict %.1f s)",
                 parameter, value, verdict.verdict, verdict.lam,
                 time.perf_counter() - clock.start, verdict.time)
        seconds.append(time.perf_counter() - clock.start)
        return verdict.unstable

    if unstable(lo):
        raise InputError(f"the body is already unstable at {parameter} = {lo:g} (largest λ = "
                         f"{evaluations[-1][1]:.3g} >= 0): choose a smaller lo.")
    if hi is None:
        hi = max(2.0 * lo, 0.01)
        while not unstable(hi):
            lo, hi = hi, 2.0 * hi
            if hi > max_load:
                raise NotSolved(f"no instability up to {parameter} = {lo:g} (max_load = "
                                f"{max_load:g}): "
                                 "the body stays stable; raise max_load or soften the matrix.")
    elif not unstable(hi):
        raise InputError(f"the body is still stable at hi = {hi:g}: choose a larger hi or leave it "
                         "out.")
    while hi - lo > rtol * hi:
        step = next_loading(lo, hi, evaluations, rtol)
        if unstable(step):
            hi = step
        else:
            lo = step
    said = {value: verdict for value, verdict, _, _ in verdicts}
    proven = [value for value, verdict, _, _ in verdicts if verdict == "stable" and value <= lo]
    return CriticalLoad(0.5 * (lo + hi), lo, hi, parameter, used_regime[-1], evaluations, verdicts,
                        stable_proven=said[lo] == "stable", unstable_proven=said[hi] == "unstable",
                        proven_stable=max(proven, default=float("nan")), seconds=seconds)


def buckling_mode(scene: str | Callable[[float], Scene] = "layer-in-matrix", *,
                  parameter: str = "shortening", method: str = "auto",
                  tol: float = 1e-10, starts: int = 1,
                  seed: int | np.random.Generator | None = 0,
                  **params: Any) -> tuple[float, np.ndarray]:
    """(θ, v): the largest eigenvalue and its eigenvector of the buckling EiCP (−G₁, K_e).

    The EiCP A = −G₁, B = K_e on the scene's free and contact dofs, G₁ the geometric stiffness
    at unit loading (the scene at ``parameter`` = 1) and K_e the elastic stiffness (positive
    definite on the kept dofs, else InputError). Solved from the default and the held-contact
    starts.

    Parameters
    ----------
    scene : str or callable, optional
        A scene name, or a callable from the loading's value to a Scene.
    parameter : str, optional
        The loading (default "shortening").
    method : str, optional
        The method for solve() (default "auto").
    tol : float, optional
        The residual the solution must reach.
    starts : int, optional
        The size of the default start set.
    seed : int or Generator or None, optional
        For the random starts.
    **params
        The scene's other parameters (only with a scene name).

    Returns
    -------
    theta : float
        The largest eigenvalue found, per unit of loading (1/θ is the critical loading).
    v : ndarray
        Its eigenvector on the kept dofs, (n,).

    Raises
    ------
    InputError
        K_e not positive definite on the kept dofs.
    NotSolved
        The EiCP was not solved to ``tol``.
    """
    sc = _builder(scene, params, parameter)(1.0)
    b = sc.boundary
    problem = MEiCP(-b.reduce(sc.geometric_stiffness), b.reduce(sc.elastic_stiffness),
                    b.free_reduced, name=f"{sc.name}: geometric vs elastic stiffness")
    sol = _best_solution(problem, method=method, tol=tol, starts=starts, seed=seed,
                         extra_starts=(held_contact_start(problem),))
    if not sol.success:
        raise NotSolved(f"the buckling EiCP was not solved to tol {tol:g} ({sol.message}).")
    return sol.lam, sol.x


def critical_shortening_eicp(scene: str | Callable[[float], Scene] = "layer-in-matrix", *,
                             parameter: str = "shortening", method: str = "auto",
                             tol: float = 1e-10, starts: int = 1,
                             seed: int | np.random.Generator | None = 0,
                             **params: Any) -> float:
    """The critical loading directly, as 1/θ of the buckling EiCP.

    K(s) = K_e + s·G₁, so the body is stable while s·max(−vᵀG₁v / vᵀK_e v) < 1 on the cone,
    and s_cr = 1/θ with θ from :func:`buckling_mode` (inf when θ <= 0: no loading of this kind
    destabilises the body). Any θ found certifies instability beyond 1/θ; a larger θ missed by
    the local solver would lower it, so this is an upper bound, like
    :func:`critical_shortening`.

    Parameters
    ----------
    scene : str or callable, optional
        A scene name, or a callable from the loading's value to a Scene.
    parameter : str, optional
        The loading (default "shortening").
    method : str, optional
        The method for solve() (default "auto").
    tol : float, optional
        The residual the solution must reach.
    starts : int, optional
        The size of the default start set.
    seed : int or Generator or None, optional
        For the random starts.
    **params
        The scene's other parameters (only with a scene name).

    Returns
    -------
    float
        An upper bound on the critical loading (inf when no θ > 0 is found).

    Raises
    ------
    InputError
        K_e not positive definite on the kept dofs.
    NotSolved
        The buckling EiCP was not solved to ``tol``.
    """

    theta, _ = buckling_mode(scene, parameter=parameter, method=method, tol=tol, starts=starts,
                             seed=seed, **params)
    return 1.0 / theta if theta > 0 else float("inf")

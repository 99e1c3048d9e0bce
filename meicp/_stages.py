"""The stages of one start of ``solve``: the method's run (to its coarse tolerance when it has
one), the candidates it hands back, the face polish, and the refinement a hundredfold tighter per
stage while the polished pair still misses tol. :class:`Call` is what one ``solve`` call fixed,
read by every stage.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ._deadline import Deadline, OutOfTime, stored_entries
from ._equilibrate import Equilibration
from ._polish import EXACT
from ._polish import polish as polish_pair
from ._problem import MEiCP, QuadraticMEiCP, residual
from ._solution import Stats
from .registry import Candidate, Method, Raw

#: face-solve budgets of a polish after a coarse stage and after the final one
COARSE_FACES, FINAL_FACES = 6, 16
#: the name a method gives a start it is handed as x0 (MEiCP.start_on_cone); solve() replaces
#: it by the start set's name for that start
GIVEN = "x0"



def starts_note(found: list[tuple[float, float]], tol: float, nit_total: int) -> str:
    """What a Solution's message says of its starts when there were several: how many, how many
    reached ``tol``, how many a coarse screening dropped (residual inf), and the iterations of
    them all ("" for one start)."""
    if len(found) <= 1:
        return ""
    n_ok = sum(r <= tol for _, r in found)
    screened = sum(r == np.inf for _, r in found)
    dropped = f", {screened} dropped at the coarse tolerance (no larger λ)" if screened else ""
    return (f"; {len(found)} starts, {n_ok} valid{dropped}, the largest valid λ kept; "
            f"{nit_total} iterations in all")

@dataclass(frozen=True)
class Call:
    """What one solve() call fixed, read by every stage."""
    method: Method
    why: str                          # auto's reason for the method ("" when it was named)
    problem: MEiCP                    # judges every pair, in the user's units
    work: MEiCP                       # what the polish and the start set see (rescaled when
                                      # the entries are extreme: the same solutions)
    given: MEiCP | QuadraticMEiCP     # what the method receives
    quadratic: QuadraticMEiCP | None  # the quadratic form, when the problem has one
    tol: float
    maxiter: int | None
    clock: Deadline
    starts: int
    seed: Any
    polish: bool
    verbose: bool
    start_set: bool
    options: dict[str, Any] = field(default_factory=dict)
    #: the diagonal equilibration ``work`` and ``given`` are in (meicp._equilibrate), or None
    scaling: Equilibration | None = None

    @property
    def name(self) -> str:
        return self.method.name

    def user_x(self, x: np.ndarray) -> np.ndarray:
        """A pair's vector from the units of ``work`` to the problem's own."""
        return x if self.scaling is None else self.scaling.invert(x)

    def work_x(self, x: np.ndarray) -> np.ndarray:
        """A vector of the problem's own units in those of ``work``."""
        return x if self.scaling is None else self.scaling.forward(x)

    def run(self, start: np.ndarray | None, tol: float, maxiter: int | None,
            time_limit: Deadline, rng: np.random.Generator) -> Raw:
        """One run of the method from ``start``."""
        return self.method.run(self.given, tol=tol, x0=start, maxiter=maxiter,
                               time_limit=time_limit, seed=int(rng.integers(2**31)),
                               verbose=self.verbose, **self.options)

    def before_polish(self) -> Deadline:
        """The method's part of the clock: what is left, less the estimated first polish face."""
        if not self.polish:
            return self.clock
        return self.clock.before(self.clock.estimate("face", self.work.n,
                                                     stored_entries(self.work)))


@dataclass
class Run:
    """One start's pair on its way through the stages: the method's report, polished."""
    lam: float
    x: np.ndarray
    nit: int
    message: str
    status: str
    stats: Stats
    extras: dict[str, Any]

    @classmethod
    def of(cls, raw: Raw, message: str | None = None) -> Run:
        return cls(raw.lam, raw.x, raw.nit, raw.message if message is None else message,
                   raw.status, replace(raw.stats), dict(raw.extras))


def polished(problem: MEiCP, run: Run, coarse: bool = False,
              deadline: Deadline | None = None) -> Run:
    """Polish the run's pair; a pair from a coarse stage gets a small budget of face solves (its
    support is often still wrong: the next, tighter stage reads a better one)."""
    if not (np.all(np.isfinite(run.x)) and np.any(run.x)):
        return run
    result = polish_pair(problem, run.lam, run.x,
                         max_faces=COARSE_FACES if coarse else FINAL_FACES, deadline=deadline)
    if result is None:
        return run
    run.lam, run.x, pinfo = result
    run.message = f"{run.message}; polished ({pinfo['polish_rounds']} face solves)"
    run.stats = replace(run.stats, face_solves=pinfo["polish_rounds"])
    run.extras["support"] = pinfo["support"]
    return run


def take_candidates(problem: MEiCP, run: Run, candidates: list[Candidate],
                     deadline: Deadline | None = None) -> Run:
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


def run_start(call: Call, start: np.ndarray | None, rng: np.random.Generator,
             maxiter: int | None) -> Run:
    """One start: run (to the method's coarse tolerance when it has one), polish, and refine with
    the method itself, a hundredfold tighter per stage, only while the polished pair still misses
    tol. ``call.work`` judges the stages; the method receives ``call.given`` (the same, or the
    QuadraticMEiCP)."""
    m, problem, tol, deadline = call.method, call.work, call.tol, call.clock
    run_tol = tol if (m.coarse_tol is None or not call.polish) else max(tol, m.coarse_tol)
    raw = call.run(start, run_tol, maxiter, call.before_polish(), rng)
    run = take_candidates(problem, Run.of(raw), raw.candidates, deadline)
    if call.polish:
        run = polished(problem, run, coarse=run_tol > tol, deadline=deadline)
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
            raw2 = call.run(run.x, stage, maxiter, call.before_polish(), rng)
        except OutOfTime as exc:            # the pair so far is kept
            run.status = "time_limit"
            run.message += f"; no refinement: {exc}"
            break
        nit += raw2.nit
        run2 = take_candidates(problem, Run.of(raw2, f"{raw2.message}; refined to {stage:.0e}"),
                                raw2.candidates, deadline)
        run2 = polished(problem, run2, coarse=stage > tol, deadline=deadline)
        if residual(problem, run2.lam, run2.x) < residual(problem, run.lam, run.x):
            run = run2
    run.nit = nit
    return run

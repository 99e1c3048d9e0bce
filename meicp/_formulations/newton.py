"""Semismooth Newton on the Fischer–Burmeister system of a dense MEiCP (method "newton").

Unknowns (x, λ), n + 1 equations (formulations/newton.md):

    w_F = 0,   φ(x_i, w_i) = √(x_i² + w_i²) − x_i − w_i = 0 (i ∈ C),   (‖x‖₂² − 1)/2 = 0,

with w = λBx − Ax on A/‖A‖₁, B/‖B‖₁ (a scale-free λ). φ = 0 exactly when 0 ≤ x_i ⟂ w_i ≥ 0, so
the zeros are the solutions. Each step is one dense LU of size n + 1 (an element of the
generalized Jacobian), with an Armijo line search on ½‖Φ‖². Starts, in order, each run (at
most max(40, n/4) steps) until its pair passes tol: x0 when given; the projected top
eigenvector of the symmetric parts ((A + Aᵀ)/2, (B + Bᵀ)/2: one eigh), then the spg solution of
that symmetric relative when its B is positive definite; then the real eigenvectors of the pencil
(A, B), largest λ first, each sign projected onto the cone. The answer is local: a solution,
not proven the largest.

When no start reaches tol the run falls back to the method that ``auto`` ranks next for the
problem (by the registry's rules, after this one's), and its message says so.
"""
from __future__ import annotations

import itertools
import time
from collections.abc import Iterator

import numpy as np
import scipy.linalg as sla

from .. import registry
from .._deadline import Deadline
from .._errors import InputError
from .._linalg import DENSE_MAX, dense
from .._problem import MEiCP, QuadraticMEiCP, residual
from .._solution import Stats
from ..registry import AutoRule, Raw, register
from . import spg

#: the auto rule's priority: after spg (50: symmetric A, B SPD), before ipopt's last rule (60)
PRIORITY = 55
#: Newton steps per start: at least STEPS, and n·STEPS_PER_N (the steps a start takes grow with
#: n: 48–67 at n = 400 on the small suite's family, where 40 left both problems to the fallback)
STEPS, STEPS_PER_N = 40, 0.25
#: real eigenvectors of the pencil tried as starts, at most
EIG_STARTS = 6
#: an eigenvalue is real when |Im λ| <= REAL·|λ| (and finite)
REAL = 1e-8
#: Armijo constant, and the smallest step of the line search: a start that needs a smaller one
#: stops (on the suite's family, n = 20..100, 40 problems: 34 solved with a quarter of the
#: merit evaluations of 1e-6, which solved 35; formulations/newton.md)
ARMIJO, MIN_STEP = 1e-4, 2.0 ** -8
#: Newton stops once ‖Φ‖ is below this (the polish takes the pair to round-off)
SMALL = 1e-14


def _check(problem) -> None:
    if isinstance(problem, QuadraticMEiCP):
        raise InputError("method 'newton' takes a linear MEiCP; give the quadratic problem's "
                         "linearization (QuadraticMEiCP.linearized()).")
    if problem.n > DENSE_MAX:
        raise InputError(f"method 'newton' factorises dense matrices of size n + 1, up to "
                         f"n = {DENSE_MAX}; this problem has n = {problem.n}.")


def _dense_nonsymmetric(problem: MEiCP, quadratic: bool) -> str | None:
    if quadratic or problem.is_sparse or problem.comp_idx.size == 0 or problem.n > DENSE_MAX:
        return None
    if problem.is_symmetric and problem.B_is_spd:
        return None
    return (f"dense, nonsymmetric or B not positive definite, n = {problem.n} <= {DENSE_MAX}: "
            "semismooth Newton (a local solution)")


def _phi(A, B, F, C, x, lam):
    w = lam * (B @ x) - A @ x
    xc, wc = x[C], w[C]
    return np.concatenate([w[F], np.hypot(xc, wc) - xc - wc, [0.5 * (x @ x - 1.0)]]), w


def newton(A: np.ndarray, B: np.ndarray, F: np.ndarray, C: np.ndarray, x: np.ndarray,
           lam: float, steps: int = STEPS) -> tuple[float, np.ndarray, int]:
    """Semismooth Newton with an Armijo line search on ½‖Φ‖² from (x, λ), A and B scaled to unit
    1-norm: the last iterate (λ, x) and the steps taken."""
    n, nf, nc = A.shape[0], F.size, C.size
    x = x / np.linalg.norm(x)
    P, w = _phi(A, B, F, C, x, lam)
    psi = float(P @ P)
    rows = nf + np.arange(nc)
    J = np.empty((n + 1, n + 1))
    for k in range(steps):
        if psi < SMALL ** 2:
            return lam, x, k
        M = lam * B - A
        Bx = B @ x
        xc, wc = x[C], w[C]
        r = np.hypot(xc, wc)
        r[r == 0] = 1.0                      # φ's kink at (0, 0): an element of its subdifferential
        da, db = xc / r - 1.0, wc / r - 1.0
        J[:nf, :n], J[:nf, n] = M[F], Bx[F]
        J[nf:n, :n] = db[:, None] * M[C]
        J[nf:n, n] = db * Bx[C]
        J[rows, C] += da
        J[n, :n], J[n, n] = x, 0.0
        try:
            d = np.linalg.solve(J, -P)
        except np.linalg.LinAlgError:       # a singular Jacobian: this start ends here
            return lam, x, k
        t = 1.0
        while True:
            xn, ln = x + t * d[:n], float(lam + t * d[n])
            Pn, wn = _phi(A, B, F, C, xn, ln)
            psin = float(Pn @ Pn)
            if psin <= (1.0 - ARMIJO * t) * psi or t < MIN_STEP:
                break
            t *= 0.5
        if t < MIN_STEP:                    # no descent: a stationary point of the merit
            return lam, x, k + 1
        x, lam, P, w, psi = xn, ln, Pn, wn, psin
    return lam, x, steps


def _projected(problem: MEiCP, v: np.ndarray) -> np.ndarray | None:
    y = np.array(v, dtype=float)
    y[problem.comp_idx] = np.maximum(y[problem.comp_idx], 0.0)
    return y if np.any(y) else None


def _starts(problem: MEiCP, A: np.ndarray, B: np.ndarray, tol: float
            ) -> Iterator[tuple[str, float, np.ndarray]]:
    """(name, λ, x) of each default start, made only when asked for (the cheap ones first)."""
    As, Bs = (A + A.T) / 2, (B + B.T) / 2
    try:
        sla.cholesky(Bs, check_finite=False)
        spd = True
    except np.linalg.LinAlgError:
        spd = False
    vals, vecs = sla.eigh(As, Bs, check_finite=False) if spd else np.linalg.eigh(As)
    top = None
    for sign in (1.0, -1.0):
        top = _projected(problem, sign * vecs[:, -1])
        if top is not None:
            break
    if top is not None:
        yield "projected top eigenvector of the symmetric parts", float(vals[-1]), top
    if spd:
        raw = spg.run(MEiCP(As, Bs, problem.free), tol=tol)
        if np.all(np.isfinite(raw.x)) and np.isfinite(raw.lam):
            yield "spg solution of the symmetric relative", float(raw.lam), raw.x
    ev, V = sla.eig(A, B, check_finite=False)
    real = np.flatnonzero(np.isfinite(ev) & (np.abs(ev.imag) <= REAL * np.abs(ev)))
    for j in real[np.argsort(-ev.real[real])][:EIG_STARTS]:
        for sign in (1.0, -1.0):
            x = _projected(problem, sign * V[:, j].real)
            if x is not None:
                yield f"eigenvector of (A, B) at λ = {ev[j].real:.6g}", float(ev[j].real), x


def _fallback(problem: MEiCP, notes: list[str], nit: int, **common) -> Raw:
    """The run of the method auto ranks next for the problem, its message noting why."""
    rules = sorted(((rule.priority, k, m) for k, m in enumerate(registry.all_methods().values())
                    for rule in m.auto if rule.priority > PRIORITY and rule.when(problem, False)),
                   key=lambda r: r[:2])
    tried = "; ".join(notes)
    for _, _, m in rules:
        if m.accepts(problem):
            raw = m.run(problem, **common)
            raw.message = (f"newton reached no solution ({tried}): fell back to {m.name!r}; "
                           f"{raw.message}")
            raw.nit += nit
            raw.extras = {**raw.extras, "fallback": m.name}
            return raw
    return Raw(float("nan"), np.full(problem.n, np.nan), nit,
               f"newton reached no solution ({tried}) and no method is left to fall back to",
               status="stalled")


@register("newton", check=_check,
          domain="linear MEiCP, dense up to n = 800 (auto: nonsymmetric or B not positive "
                 "definite)",
          cost="one dense LU of size n + 1 per step, ~5–30 steps per start; at most one dense "
               "eig of (A, B) for further starts",
          accuracy="a local solution: Newton to ~1e-14, then face polish to ~1e-15",
          time_limit=True, auto=(AutoRule(PRIORITY, _dense_nonsymmetric),))
def run(problem, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
        fallback: bool = True):
    """Find a local solution by semismooth Newton on the Fischer–Burmeister system
    (formulations/newton.md).

    Options
    -------
    fallback : bool
        When no start reaches tol, run the method auto ranks next for the problem instead
        (IPOPT for a nonsymmetric one) and say so in the message.
    """
    if not isinstance(fallback, (bool, np.bool_)):
        raise InputError(f"fallback must be True or False, got {fallback!r}.")
    clock = Deadline.of(time_limit)
    t0 = time.perf_counter()
    steps = max(STEPS, int(STEPS_PER_N * problem.n)) if maxiter is None else int(maxiter)
    A0, B0 = dense(problem.A), dense(problem.B)
    a, b = problem.norm_A or 1.0, problem.norm_B or 1.0     # ‖A‖₁, ‖B‖₁, the problem's own
    A, B = A0 / a, B0 / b
    F, C = problem.free_idx, problem.comp_idx
    starts = _starts(problem, A0, B0, tol)
    x1 = None if x0 is None else _projected(problem, x0)
    if problem.is_symmetric and problem.B_is_spd:
        # spg ascends from x0 to a max-type solution (with enough starts, to the largest λ):
        # Newton starts from where it ends
        raw = spg.run(problem, tol=tol, x0=x1)
        if np.all(np.isfinite(raw.x)) and np.isfinite(raw.lam):
            starts = itertools.chain([("spg ascent", float(raw.lam), raw.x)], starts)
    elif x1 is not None:                      # x0 first (projected on the cone), then the rest
        starts = itertools.chain([("x0", float(problem.rayleigh(x1)), x1)], starts)
    best: tuple[float, float, np.ndarray] | None = None
    nit, notes = 0, []
    for k, (name, lam, x) in enumerate(starts):
        if clock.expired():
            notes.append("stopped at the time limit")
            break
        lam_s, xs, it = newton(A, B, F, C, x, lam * b / a, steps)
        nit += it
        lam_u = lam_s * a / b
        res = residual(problem, lam_u, xs) if np.all(np.isfinite(xs)) else np.inf
        if best is None or res < best[0]:
            best = (res, lam_u, xs)
        if res <= tol:
            return Raw(lam_u, xs, nit, f"a local solution (not proven the largest): Newton "
                       f"from the {name} (start {k + 1}), {it} steps, residual {res:.2g}",
                       stats=Stats(setup_seconds=0.0),
                       extras=dict(start=name, starts_tried=k + 1,
                                   seconds=time.perf_counter() - t0))
        notes.append(f"{name}: residual {res:.2g} after {it} steps")
    if fallback and not clock.expired():
        return _fallback(problem, notes, nit, tol=tol, x0=x0, maxiter=maxiter,
                         time_limit=clock, seed=seed, verbose=verbose)
    if best is None:
        return Raw(float("nan"), np.full(problem.n, np.nan), nit, "; ".join(notes) or
                   "no start", status="time_limit" if clock.expired() else "stalled")
    return Raw(best[1], best[2], nit, f"no start reached tol ({'; '.join(notes)}); the pair "
               "of the smallest residual", status="time_limit" if clock.expired() else "stalled")

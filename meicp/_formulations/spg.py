"""Spectral projected gradient (SPG) on the Rayleigh quotient over the cone {x : x_C ≥ 0}.

For symmetric A and symmetric positive definite B the MEiCP solutions are the stationary points
of R(x) = xᵀAx / xᵀBx on the cone, and λ = R(x): with xᵀBx = 1 the gradient is
∇R = 2(Ax − λBx) = −2w, so the cone's KKT conditions are exactly w_F = 0, 0 ≤ x_C ⟂ w_C ≥ 0.
SPG (Birgin, Martínez, Raydan 2000; for the EiCP Júdice, Raydan, Rosa, Santos 2008) ascends
R along d = P(x + α∇R) − x with Barzilai–Borwein α and a nonmonotone (Grippo–Lampariello–Lucidi)
line search. R along x + td is a ratio of two quadratics in t whose six coefficients come from
the two products Ad and Bd, so the line search never multiplies again: two sparse
matrix–vector products and O(n) work per iteration. See formulations/spg.md.
"""
from __future__ import annotations

import logging
from collections import deque

import numpy as np
import scipy.sparse as sp

from .. import _compiled as compiled
from .._deadline import Deadline, OutOfTime
from .._errors import InputError
from .._linalg import largest_eigpair
from .._problem import MEiCP, residual_formula
from .._start_set import eigenvector_starts
from ..registry import AutoRule, Raw, register

log = logging.getLogger(__name__)   # verbose iterations at INFO (meicp -v shows them)

STARTS = ("eigenvector", "ones")
#: relative residual of the start eigenpair when AMG + LOBPCG computes it (large pencils with a
#: near-null space): at 10⁵ and 10⁶ unknowns of the lattice, starts at 1e-5, 1e-6 and 1e-8 led to
#: the same solution with the same spg iterations (±4 %); 1e-6 was the fastest overall
START_RTOL = 1e-6
#: the iteration's own stop reasons in the status vocabulary of meicp._solution
STATUS_MAP = {"converged": "converged", "iteration limit": "max_iter", "time limit": "time_limit"}


def _check(problem: MEiCP) -> None:
    problem.require_symmetric_spd("spg")


def _symmetric_spd(problem: MEiCP, quadratic: bool) -> str | None:
    if problem.is_symmetric and problem.B_is_spd:
        return "symmetric A, B positive definite: spectral projected gradient + face polish"
    return None


def initial_point(problem: MEiCP, x0=None, start: str = "eigenvector",
                  deadline: Deadline | None = None):
    """The start on the cone: x0 projected, else the projected top eigenvector of (A, B)
    ("eigenvector", the better of ±v; by AMG + LOBPCG for large pencils with a near-null space) or
    x_C = 1, x_F = 0 ("ones"). The eigensolve starts only when it fits in ``deadline``
    (meicp._deadline.OutOfTime otherwise)."""
    x, how = problem.start_on_cone(x0, None)
    if x is None and start == "eigenvector":   # the eigensolve only when x0 gives no start
        try:
            v = largest_eigpair(problem.A, problem.B, near_null=problem.near_null_space,
                                rtol=START_RTOL, deadline=Deadline.of(deadline))[1]
        except OutOfTime as exc:        # no eigenvector within the time limit: x_C = 1
            x, how = None, f"ones ({exc})"
        else:
            x, how = problem.start_on_cone(None, v)
    if x is not None:
        return x, how
    x = np.zeros(problem.n)
    x[problem.comp_idx] = 1.0
    if not np.any(x):
        x[problem.free_idx] = 1.0
    return x, how if how.startswith("ones") else "ones"


def _best_step(lam, a1, a2, b1, b2, R):
    """argmax of R on (0, 1] from the stationarity quadratic, with t = 1 as a candidate."""
    roots = np.roots([a2 * b1 - a1 * b2, a2 - lam * b2, a1 - lam * b1])
    cands = [1.0] + [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real <= 1.0]
    values = [R(t) for t in cands]
    k = int(np.argmax(values))
    return cands[k], values[k]


@register("spg", check=_check,
          domain="symmetric A, symmetric positive definite B, any free set",
          cost="2 sparse mat-vecs + O(n) per iteration; the default start costs one eigensolve",
          accuracy="linear convergence to ~1e-6, then face polish to ~1e-15",
          coarse_tol=1e-6, time_limit=True, starts=eigenvector_starts,
          auto=(AutoRule(50, _symmetric_spd),))
def run(problem: MEiCP, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
        start: str = "eigenvector", memory: int = 10, gamma: float = 1e-4, refresh: int = 50,
        equilibrate: bool = True):
    """Spectral projected gradient ascent of the Rayleigh quotient on the cone
    (formulations/spg.md).

    Options
    -------
    start : {"eigenvector", "ones"}
        The start without x0: "eigenvector" (the projected top eigenvector of (A, B), one
        eigensolve) or "ones" (x_C = 1, x_F = 0).
    memory : int
        The nonmonotone line search compares with the smallest of the last ``memory`` values of λ
        (Grippo–Lampariello–Lucidi).
    gamma : float
        The sufficient-increase factor of that line search.
    refresh : int
        Recompute Ax and Bx from x every ``refresh`` iterations (the updates drift).
    equilibrate : bool
        Balance the diagonals of A and B (a symmetric diagonal scaling, mapped back) when they
        spread over more than a decade.
    """
    if start not in STARTS:
        raise InputError(f"spg start must be one of {STARTS}, got {start!r}.")
    deadline = Deadline.of(time_limit)
    d = diagonal_scaling(problem) if equilibrate else None
    if d is not None:  # SPG on (DAD, DBD), then x = D·x': the cone and λ are unchanged
        problem = scaled(problem, d)
        x0 = None if x0 is None else np.asarray(x0, dtype=np.float64) / d
    x, how = initial_point(problem, x0, start, deadline)
    # the compiled loop once it is loaded (meicp._compiled), the numpy one otherwise
    ascend = _ascend if verbose or compiled.kernels() is None else compiled.spg_ascent
    lam, x, it, status, res = ascend(problem, x, tol=tol, deadline=deadline, verbose=verbose,
                                      maxiter=20000 if maxiter is None else int(maxiter),
                                      memory=memory, gamma=gamma, refresh=refresh)
    if ascend is _ascend:
        compiled.count_iterations(it)          # loads the compiled loop once it pays
    note = "" if d is None else f", equilibrated (diagonal spread {d.max() / d.min():.1e})"
    return Raw(lam, x if d is None else d * x, it,
               f"spg {status} after {it} iterations (start: {how}{note})",
               status=STATUS_MAP[status],
               extras=dict(spg_residual=float(res), start=how, equilibrated=d is not None))


def diagonal_scaling(problem: MEiCP, spread: float = 10.0):
    """d = (|diag A|/max|diag A| + diag B/max diag B)^(−1/2) when it spreads over more than
    ``spread``, else None.

    SPG ascends in the Euclidean metric; badly scaled unknowns (a diagonal congruence DAD, DBD,
    units over many orders) make that metric a poor one. Balancing both diagonals undoes a
    congruence (it scales both alike) without blowing up A's diagonal when only B is spread
    (lumped masses over many orders, where diag(B)^(−1/2) alone made the pencil far worse).
    """
    a = np.abs(np.asarray(problem.A.diagonal(), dtype=np.float64))
    b = np.asarray(problem.B.diagonal(), dtype=np.float64)
    weight = (a / a.max() if a.max() > 0 else 0.0) + b / b.max()
    d = 1.0 / np.sqrt(weight)
    return d if d.max() > spread * d.min() else None


def scaled(problem: MEiCP, d) -> MEiCP:
    """MEiCP(DAD, DBD, F) with D = diag(d) (and the near-null space D⁻¹N)."""
    # A's low-energy v become D⁻¹v for DAD
    near = None if problem.near_null_space is None else problem.near_null_space / d[:, None]
    if sp.issparse(problem.A) or sp.issparse(problem.B):
        D = sp.diags_array(d, format="csr")
        return MEiCP(D @ sp.csr_matrix(problem.A) @ D, D @ sp.csr_matrix(problem.B) @ D,
                     problem.free, near_null_space=near)
    return MEiCP(d[:, None] * problem.A * d, d[:, None] * problem.B * d, problem.free,
                 near_null_space=near)


def _ascend(problem, x, *, tol, deadline, verbose, maxiter, memory, gamma, refresh):
    """The SPG iteration from x ∈ K; returns (λ, x, iterations, status, residual)."""
    A, B = problem.A, problem.B
    F, C = problem.free_idx, problem.comp_idx
    scale_A, scale_B = problem.norm_A, problem.norm_B

    def fresh(x):  # x normalised to xᵀBx = 1 with its products recomputed (no drift)
        bx = B @ x
        s = 1.0 / np.sqrt(x @ bx)
        return x * s, (A @ x) * s, bx * s

    x, ax, bx = fresh(x)
    lam = float(x @ ax)
    g = 2.0 * (ax - lam * bx)
    alpha = 1.0 / max(np.abs(g).max(), 1e-300)
    recent = deque([lam], maxlen=memory)
    res = np.inf
    it = 0
    status = "iteration limit"
    for it in range(maxiter + 1):
        nx = np.linalg.norm(x)
        w = -0.5 * g / nx                                # ŵ = λBx̂ − Ax̂
        res = float(residual_formula(w, scale_A + abs(lam) * scale_B, x / nx, F, C))
        if res <= tol:
            status = "converged"
            break
        if it == maxiter:
            break
        if deadline.expired():
            status = "time limit"
            break
        y = x + alpha * g
        y[C] = np.maximum(y[C], 0.0)
        d = y - x
        ad, bd = A @ d, B @ d
        a1, a2 = d @ ax, d @ ad
        b1, b2 = d @ bx, d @ bd
        slope = g @ d                                     # dR/dt at t = 0, >= 0

        def R(t):
            return (lam + 2 * t * a1 + t * t * a2) / (1 + 2 * t * b1 + t * t * b2)

        t, rt = 1.0, R(1.0)
        if rt < min(recent) + gamma * slope:
            # the nonmonotone test fails at t = 1: take the exact maximiser of R on (0, 1], the
            # root of (a2·b1 − a1·b2)t² + (a2 − λ·b2)t + (a1 − λ·b1) = 0 (dR/dt = 0)
            t, rt = _best_step(lam, a1, a2, b1, b2, R)
        x_new = x + t * d
        q = 1 + 2 * t * b1 + t * t * b2
        if (it + 1) % refresh == 0:
            x_new, ax_new, bx_new = fresh(x_new)
            lam_new = float(x_new @ ax_new)
        else:
            s = 1.0 / np.sqrt(q)
            x_new, ax_new, bx_new = x_new * s, (ax + t * ad) * s, (bx + t * bd) * s
            lam_new = float(rt)
        g_new = 2.0 * (ax_new - lam_new * bx_new)
        step = x_new - x
        curvature = -(step @ (g_new - g))
        alpha = (step @ step) / curvature if curvature > 0 else 1e30
        alpha = min(max(alpha, 1e-30), 1e30)
        x, ax, bx, lam, g = x_new, ax_new, bx_new, lam_new, g_new
        recent.append(lam)
        if verbose and it % 100 == 0:
            log.info("spg %6d  λ = %.12g  residual = %.2e  α = %.2e", it, lam, res, alpha)
    return lam, x, it, status, res

"""How far a judged λ can be from the problem's exact one: a condition estimate and a forward-error
bound on λ (formulations/conventions.md §6).

The residual (§2) is a backward error: (λ, x) is an exact solution of a problem near the given
one. How far λ then is from an exact λ of the given problem depends on its conditioning. A
solution with support S is an eigenpair of its face pencil (A_JJ, B_JJ), J = F ∪ S, so λ is
judged there, with r = (A_JJ − λB_JJ)x_J from the unit x̂ (entries off J dropped) plus the
rounding of forming r (a multiple of eps·(|A||x| + |λ||B||x|)):

* symmetric face, B_JJ positive definite and diagonal or small (dense Cholesky): the residual
  bound min_i |λ_i − λ| <= ‖r‖_{B⁻¹} / ‖x‖_B, rigorous, and unchanged by a congruence;
* otherwise the first-order bound |δλ| <= ‖r‖₂‖y‖₂ / |yᵀB_JJ x| with y the left eigenvector of
  the face at λ (y = x when the face is symmetric; a dense eigensolve on nonsymmetric faces up to
  LEFT_MAX unknowns, none above: the bound is then NaN, "not estimated").

The condition estimate is the relative condition number of a simple eigenvalue of a pencil,
κ = (‖A_JJ‖ + |λ|‖B_JJ‖)·‖x‖‖y‖ / (|λ|·|yᵀB_JJx|) (Higham & Higham 1998). λ is trusted when its
bound is at most TRUST·|λ|.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ._linalg import DENSE_MAX, dense
from ._problem import MEiCP, normalise

#: λ is trusted when its forward-error bound is at most this fraction of |λ|
TRUST = 1e-6
#: nonsymmetric faces get their left eigenvector from a dense eigensolve up to this size
LEFT_MAX = DENSE_MAX


log = logging.getLogger("meicp")


@dataclass(frozen=True)
class Accuracy:
    """The condition estimate, the forward-error bound on λ (absolute; NaN: not estimated),
    whether that bound is rigorous, whether λ is trusted (None: not estimated), and what the
    Solution's message adds ("" unless λ is not trusted)."""
    condition: float = math.nan
    bound: float = math.nan
    rigorous: bool = False
    trusted: bool | None = None
    note: str = ""


def judged_accuracy(work: MEiCP, lam: float, x_work: np.ndarray, success: bool,
                    name: str) -> Accuracy:
    """The Accuracy of a judged pair (λ, x) (estimated for a success only) on ``work`` (the
    problem the pair was found on, ``x_work`` its vector there), with the note and the warning
    on the "meicp" logger when λ is not trusted."""
    if not success:
        return Accuracy()
    return noted(accuracy(work, lam, x_work), lam, name)


def noted(acc: Accuracy, lam: float, name: str) -> Accuracy:
    """``acc`` of a judged λ with the note and the warning of :func:`judged_accuracy` when λ is
    not trusted (for an Accuracy computed elsewhere: meicp._kernels.lam_accuracy)."""
    if acc.trusted is not False:
        return acc
    log.warning("%s: λ = %.6g is not trusted: its forward-error bound %.1e exceeds %g·|λ|",
                name, lam, acc.bound, TRUST)
    note = (f"; λ not trusted: its forward-error bound {acc.bound:.1e} exceeds {TRUST:g}·|λ| "
            f"(condition {acc.condition:.1e})")
    return replace(acc, note=note)


def _norm1(M) -> float:
    if sp.issparse(M):
        return float(abs(M).sum(axis=0).max()) if M.nnz else 0.0
    return float(np.abs(M).sum(axis=0).max(initial=0.0))


def accuracy(problem: MEiCP, lam: float, x: np.ndarray) -> Accuracy:
    """The Accuracy of the pair (λ, x) of ``problem`` (the module docstring)."""
    if not (np.isfinite(lam) and np.all(np.isfinite(x)) and np.any(x)):
        return Accuracy()
    x = normalise(problem, x)
    w = problem.w(lam, x)
    scale = problem.norm_A + abs(lam) * problem.norm_B
    C = problem.comp_idx
    keep = problem.free.copy()
    keep[C[x[C] * scale > w[C]]] = True
    J = np.flatnonzero(keep)
    if J.size == 0:
        return Accuracy()
    AJ, BJ, _ = problem.face(J[~problem.free[J]])
    xJ = x[J]
    nrm = np.linalg.norm(xJ)
    if not nrm > 0:
        return Accuracy()
    xJ = xJ / nrm
    absA, absB = abs(AJ), abs(BJ)
    r = AJ @ xJ - lam * (BJ @ xJ)
    # forming r rounds each entry by at most about (|J| + 2)·eps·(|A||x| + |λ||B||x|)
    rounding = (J.size + 2) * np.finfo(float).eps * (absA @ np.abs(xJ)
                                                     + abs(lam) * (absB @ np.abs(xJ)))
    r_bound = np.abs(r) + rounding
    norm_a, norm_b = _norm1(AJ), _norm1(BJ)
    symmetric = problem.is_symmetric and problem.B_is_spd
    if symmetric:
        y = xJ
        rigorous = _residual_bound(BJ, r, rounding, xJ)
    else:
        y = _left_vector(AJ, BJ, lam)
        rigorous = None
    if y is None:
        return Accuracy()
    ybx = abs(float(y @ (BJ @ xJ)))
    first_order = (float(np.linalg.norm(r_bound)) * float(np.linalg.norm(y)) / ybx
                   if ybx > 0 else math.inf)
    condition = ((norm_a + abs(lam) * norm_b) * float(np.linalg.norm(y))
                 / (abs(lam) * ybx) if ybx > 0 and lam != 0 else math.inf)
    bound = rigorous if rigorous is not None else first_order
    return Accuracy(condition=condition, bound=bound, rigorous=rigorous is not None,
                    trusted=bool(bound <= TRUST * abs(lam)))


def _residual_bound(BJ, r: np.ndarray, rounding: np.ndarray, xJ: np.ndarray) -> float | None:
    """(‖r‖_{B⁻¹} + its rounding) / ‖x‖_B, a bound on the distance to the nearest eigenvalue
    of a symmetric definite pencil, for a diagonal B or a dense one up to DENSE_MAX; None
    otherwise."""
    xbx = float(xJ @ (BJ @ xJ))
    if not xbx > 0:
        return None
    if sp.issparse(BJ) and BJ.nnz == np.count_nonzero(BJ.diagonal()):
        d = np.asarray(BJ.diagonal(), dtype=np.float64)
        return math.sqrt(float(np.sum((np.abs(r) + rounding) ** 2 / d)) / xbx)
    if BJ.shape[0] > DENSE_MAX:
        return None
    Bd = dense(BJ)
    try:
        L = sla.cholesky(Bd, lower=True)
    except sla.LinAlgError:
        return None
    low = float(sla.eigvalsh(Bd, subset_by_index=[0, 0])[0])
    if not low > 0:
        return None
    z = sla.solve_triangular(L, r, lower=True)
    return (float(np.linalg.norm(z)) + float(np.linalg.norm(rounding)) / math.sqrt(low)) \
        / math.sqrt(xbx)


def _left_vector(AJ, BJ, lam: float) -> np.ndarray | None:
    """The left eigenvector of the face pencil at the eigenvalue nearest λ (dense, up to
    LEFT_MAX unknowns; None above)."""
    if AJ.shape[0] > LEFT_MAX:
        return None
    vals, left = sla.eig(dense(AJ), dense(BJ), left=True, right=False)
    finite = np.isfinite(vals)
    if not finite.any():
        return None
    i = int(np.argmin(np.where(finite, np.abs(vals - lam), np.inf)))
    y = left[:, i]
    y = y.real if np.abs(y.real).max() >= np.abs(y.imag).max() else y.imag
    return y / np.linalg.norm(y)

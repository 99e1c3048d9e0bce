"""Predictors of method "ipopt": a symmetric relative whose rayleigh solution starts the gap form,
and the lifted mode of the viscous relative, a candidate pair for solve (formulations/nlp.md)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..._inputs import is_symmetric
from ..._linalg import is_spd
from ..._problem import MEiCP, QuadraticMEiCP


def predictor_problem(problem):
    """A symmetric MEiCP with B positive definite whose max-type solution (rayleigh form) starts
    the gap form, or None. Its x, cut to the first n entries, is the start.

    * nonsymmetric linear problems whose B has a positive definite symmetric part (friction,
      follower loads): the symmetric parts ((A + Aᵀ)/2, (B + Bᵀ)/2, F);
    * quadratic problems with M and −K symmetric positive definite and C symmetric: the
      symmetric 2n reduction z = (v, v/λ) (QuadraticMEiCP.symmetric_reduction), the second
      block free (its w is −K(λy − v)); its solutions with λ > 0 are the quadratic's;
    * quadratic problems with M and C positive definite and K symmetric but indefinite (a
      pre-stressed visco-elastic body): the viscous relative MEiCP(−K, C, F).
    """
    if isinstance(problem, QuadraticMEiCP):
        M, C, K = problem.M, problem.C, problem.K
        if not (all(is_symmetric(P) for P in (M, C, K)) and is_spd(M)):
            return None
        if not is_spd(-K):
            # the viscous relative (λC + K)v = w: a growing mode of one is a growing mode of the
            # other (same sign of vᵀKv on the cone), and the quadratic's λ follows from its v
            return MEiCP(-sp.csr_matrix(K), sp.csr_matrix(C), problem.free) if is_spd(C) else None
        G, D = problem.symmetric_reduction()
        return MEiCP(G, D, np.concatenate([problem.free, np.ones(problem.n, dtype=bool)]))
    if problem.is_symmetric:
        return None
    B = (problem.B + problem.B.T) * 0.5
    if not is_spd(B):
        return None
    return MEiCP((problem.A + problem.A.T) * 0.5, B, problem.free)


def lift_viscous(problem, v):
    """(λ, z) from a viscous-relative mode v: λ the larger root of λ²vᵀMv + λvᵀCv + vᵀKv = 0
    (vᵀw = 0 on the cone) and z = (v, λv); None when that root is not real. A candidate for
    solve, which polishes it on the linearization's face and keeps it only if exact."""
    a, b, c = (float(v @ (P @ v)) for P in (problem.M, problem.C, problem.K))
    disc = b * b - 4 * a * c
    if not (a > 0 and disc >= 0):
        return None
    lam = (-b + np.sqrt(disc)) / (2 * a)
    return lam, np.concatenate([v, lam * v])

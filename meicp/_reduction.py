"""The symmetric 2n reduction of a quadratic problem, for its positive eigenvalues.

For (λ²M + λC + K)v = w, 0 ≤ v_C ⟂ w_C ≥ 0 with M, C, K symmetric, M and −K positive definite
(the RANDQEICP sets: M = I, K = −SPD), z = (v, v/λ) turns every solution with λ > 0 into a
solution of the symmetric EiCP

    G = [[−C, −K], [−K, 0]],   D = [[M, 0], [0, −K]]  (D positive definite),
    λDz − Gz = ((λ²M + λC + K)v/λ, 0),   z_C, z_{n+C} ≥ 0,

the unshifted form of the reduction in Y.-S. Niu's BDCA toolbox (meicp.peer.toolbox_reduction).
The symmetric EiCP has the Rayleigh-quotient structure the fast methods and the bounds of
meicp._bounds need; its solutions with y ≠ v/λ are not solutions of the quadratic problem, so a
pair found on the reduction is mapped back (:func:`to_quadratic`) and judged there.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._inputs import is_symmetric
from ._linalg import is_spd
from ._problem import MEiCP, QuadraticMEiCP


def reducible(quadratic: QuadraticMEiCP) -> bool:
    """M, C, K symmetric, M and −K positive definite."""
    if not all(is_symmetric(X) for X in (quadratic.M, quadratic.C, quadratic.K)):
        return False
    return is_spd(quadratic.M) and is_spd(-quadratic.K)


def symmetric_reduction(quadratic: QuadraticMEiCP) -> MEiCP:
    """EiCP(G, D) above (QuadraticMEiCP.symmetric_reduction), free set F ∪ (n + F): the second
    block's contact dofs are complementarity dofs too (v/λ ≥ 0 for λ > 0). Dense when the
    quadratic problem is dense."""
    G, D = quadratic.symmetric_reduction()
    if not any(sp.issparse(X) for X in (quadratic.M, quadratic.C, quadratic.K)):
        G, D = G.toarray(), D.toarray()
    free = np.concatenate([quadratic.free, quadratic.free])
    return MEiCP(G, D, free, name=f"{quadratic.name} (symmetric 2n reduction)")


def to_quadratic(quadratic: QuadraticMEiCP, lam: float, z) -> np.ndarray:
    """z = (v, λv) of the linearization from a reduction pair (λ, (v, y))."""
    v = np.asarray(z, dtype=np.float64)[: quadratic.n]
    return quadratic.lift(lam, v)


def to_reduction(quadratic: QuadraticMEiCP, lam: float, z) -> np.ndarray:
    """(v, v/λ) from z = (v, λv) (λ > 0)."""
    v = np.asarray(z, dtype=np.float64)[: quadratic.n]
    return np.concatenate([v, v / lam])

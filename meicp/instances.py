"""Seeded random problems shared by the tests and the benchmarks (not a benchmark themselves).

* :func:`random_symmetric`: symmetric A with a positive definite (or diagonal, or identity) B;
* the families of method "ipopt"'s study (``FAMILIES``, drawn by :func:`draw`): symmetric,
  nonsymmetric, friction-like, B indefinite, quadratic; meicp/bench/nlp_forms.py measures the
  NLP forms on them and tests/test_nlp.py checks them against enumeration;
* :func:`sliding_friction`: a scene's problem with Coulomb friction at its contact dofs.

Every generator takes its random numbers from the ``rng`` (or seed) it is given.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._problem import MEiCP, QuadraticMEiCP


def random_symmetric(n: int, rng: np.random.Generator, free_fraction: float = 0.0,
                     B_kind: str = "spd") -> MEiCP:
    """A = (R + Rᵀ)/2 with R Gaussian; B = SSᵀ/n + I ("spd"), a random positive diagonal
    ("diag") or I ("identity"); each unknown free with probability ``free_fraction``."""
    R = rng.standard_normal((n, n))
    A = (R + R.T) / 2
    if B_kind == "diag":
        B = np.diag(rng.uniform(0.5, 2.0, n))
    elif B_kind == "identity":
        B = np.eye(n)
    else:
        S = rng.standard_normal((n, n))
        B = S @ S.T / n + np.eye(n)
    return MEiCP(A, B, rng.random(n) < free_fraction)


def sliding_friction(scene, mu: float) -> MEiCP:
    """The scene's problem with Coulomb friction μ at every contact dof u_y whose partner u_x is
    free (the point slides along the obstacle): the free condition w_x = 0 becomes
    w_x = μ·w_y, that is, rows x of A and B minus μ times rows y. A and B become nonsymmetric
    (B with a positive definite symmetric part for small μ), the structure friction gives
    (a stand-in for the benchmarks; there is no friction scene)."""
    p = scene.problem()
    kept = scene.boundary.kept
    normal = scene.boundary.contact[scene.boundary.contact % 2 == 1]
    at_n = np.searchsorted(kept, normal)
    at_t = np.searchsorted(kept, normal - 1)
    slides = (at_t < kept.size) & (kept[np.minimum(at_t, kept.size - 1)] == normal - 1)
    at_n, at_t = at_n[slides], at_t[slides]
    at_n, at_t = at_n[~p.free[at_n] & p.free[at_t]], at_t[~p.free[at_n] & p.free[at_t]]
    T = sp.identity(p.n, format="csr") - mu * sp.csr_matrix(
        (np.ones(at_t.size), (at_t, at_n)), shape=(p.n, p.n))
    return MEiCP(T @ p.A, T @ p.B, p.free, name=f"{p.name}, friction {mu:g}")


# -- the families of the NLP study ----------------------------------------------------------
def _spd(rng, n):
    G = rng.standard_normal((n, n))
    return G @ G.T / n + np.eye(n)


def symmetric(rng, n, n_free=0):
    """A symmetric, B symmetric positive definite (spg's territory)."""
    A = rng.standard_normal((n, n))
    return MEiCP((A + A.T) / 2, _spd(rng, n), free=np.arange(n_free))


def nonsymmetric(rng, n, n_free=0, skew=1.0):
    """A = S + skew·W with S symmetric, W skew-symmetric, both standard normal; B SPD."""
    S, W = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    return MEiCP((S + S.T) / 2 + skew * (W - W.T) / 2, _spd(rng, n), free=np.arange(n_free))


def friction_like(rng, n, n_free=0):
    """A and B both nonsymmetric, B with a positive definite symmetric part: B = T·M and A = T·A₀
    with T = I − 0.3·(a few unit couplings), the row combination sliding friction makes."""
    p = nonsymmetric(rng, n, n_free, skew=0.2)
    T = np.eye(n)
    rows = rng.choice(n, size=max(1, n // 3), replace=False)
    T[rows, (rows + 1) % n] -= 0.3
    return MEiCP(T @ p.A, T @ p.B, free=p.free)


def indefinite(rng, n, n_free=0):
    """A symmetric, B symmetric indefinite (no Rayleigh quotient, no spg)."""
    A = rng.standard_normal((n, n))
    Bh = rng.standard_normal((n, n))
    return MEiCP((A + A.T) / 2, (Bh + Bh.T) / 2 + 0.5 * np.eye(n), free=np.arange(n_free))


def quadratic(rng, n, n_free=0):
    """(λ²M + λC + K)v = w with M SPD, C symmetric positive semidefinite, K symmetric."""
    H = rng.standard_normal((n, n))
    K = rng.standard_normal((n, n))
    return QuadraticMEiCP(_spd(rng, n), H @ H.T / n, (K + K.T) / 2, free=np.arange(n_free))


def quadratic_negative_K(rng, n, n_free=0):
    """(λ²M + λC + K)v = w with M SPD, C symmetric, −K SPD: the peer's RANDQEICP structure, which
    has a symmetric 2n reduction (the predictor of the gap form)."""
    H = rng.standard_normal((n, n))
    return QuadraticMEiCP(_spd(rng, n), (H + H.T) / 2, -_spd(rng, n), free=np.arange(n_free))


FAMILIES = {
    "symmetric, F = ∅": (symmetric, 0),
    "symmetric, mixed F": (symmetric, 2),
    "nonsymmetric A, B SPD": (nonsymmetric, 1),
    "friction-like A, B": (friction_like, 1),
    "B indefinite": (indefinite, 1),
    "quadratic": (quadratic, 1),
    "quadratic, −K SPD": (quadratic_negative_K, 1),
}


def draw(family: str, count: int, seed: int = 0, n_range=(4, 10)):
    """``count`` instances of a family, reproducibly from ``seed``."""
    make, max_free = FAMILIES[family]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(n_range[0], n_range[1] + 1))
        n_free = int(rng.integers(0, max_free + 1)) if max_free else 0
        n_free = max(n_free, n - 10)        # |C| <= 10: enumeration stays cheap
        out.append(make(rng, n, n_free))
    return out

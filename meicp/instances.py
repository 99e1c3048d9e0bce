"""Seeded random problems shared by the tests and the benchmarks (not a benchmark themselves).

* :func:`random_symmetric`: symmetric A with a positive definite (or diagonal, or identity) B;
* the families of method "ipopt"'s study (``FAMILIES``, drawn by :func:`draw`): symmetric,
  nonsymmetric, friction-like, B indefinite, quadratic; meicp/bench/nlp_forms.py measures the
  NLP forms on them and tests/test_nlp.py checks them against enumeration;
* :func:`sliding_friction`: a scene's problem with Coulomb friction at its contact dofs.

Every generator takes its random numbers from the ``rng`` (or seed) it is given.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._errors import InputError
from ._problem import MEiCP, QuadraticMEiCP

__all__ = ["FAMILIES", "draw", "friction_like", "indefinite", "nonsymmetric", "quadratic",
           "quadratic_negative_K", "random_symmetric", "sliding_friction", "symmetric"]


def random_symmetric(n: int, rng: np.random.Generator, free_fraction: float = 0.0,
                     B_kind: str = "spd") -> MEiCP:
    """A random symmetric MEiCP: A = (R + Rᵀ)/2 with R standard normal, B positive definite.

    Parameters
    ----------
    n : int
        The size.
    rng : numpy.random.Generator
        The source of every random number.
    free_fraction : float, optional
        Each unknown is free (F) with this probability (default 0: the classical EiCP).
    B_kind : {"spd", "diag", "identity"}, optional
        B = SSᵀ/n + I with S standard normal ("spd", the default, and what any other value
        gives), a diagonal uniform in [0.5, 2] ("diag") or I ("identity").

    Returns
    -------
    MEiCP
        Dense.

    Examples
    --------
    >>> import numpy as np
    >>> from meicp.instances import random_symmetric
    >>> random_symmetric(5, np.random.default_rng(0), free_fraction=0.4)
    MEiCP(n=5, |F|=3, |C|=2, dense, symmetric=True, name='MEiCP(n=5, |F|=3)')
    """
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


def sliding_friction(scene: Any, mu: float) -> MEiCP:
    """A scene's problem with Coulomb friction μ at the points that slide on an obstacle.

    At every contact dof u_y whose partner u_x is free (the point slides along the obstacle)
    the free condition w_x = 0 becomes w_x = μ·w_y, that is, rows x of A and B minus μ times
    rows y. A and B become nonsymmetric (B with a positive definite symmetric part for small
    μ), the structure friction gives (a stand-in for the benchmarks; there is no friction
    scene).

    Parameters
    ----------
    scene : Scene
        The model (``meicp.scenes.build(...)``); its ``problem()`` in its own regime is used.
    mu : float
        The friction coefficient μ.

    Returns
    -------
    MEiCP
        Sparse when the scene's problem is; named after it, with the friction.

    Examples
    --------
    >>> from meicp import scenes
    >>> from meicp.instances import sliding_friction
    >>> sliding_friction(scenes.build("two-layer"), 0.3)
    MEiCP(n=120, |F|=110, |C|=10, sparse, symmetric=False, name='two-layer (elastic), friction 0.3')
    """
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


def symmetric(rng: np.random.Generator, n: int, n_free: int = 0) -> MEiCP:
    """A random MEiCP with A symmetric and B symmetric positive definite (spg's territory).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).

    Returns
    -------
    MEiCP
        Dense; A standard normal symmetrised, B = GGᵀ/n + I.
    """
    A = rng.standard_normal((n, n))
    return MEiCP((A + A.T) / 2, _spd(rng, n), free=np.arange(n_free))


def nonsymmetric(rng: np.random.Generator, n: int, n_free: int = 0, skew: float = 1.0) -> MEiCP:
    """A random MEiCP with A nonsymmetric, B symmetric positive definite.

    A = S + skew·W with S symmetric and W skew-symmetric, both from standard normals.

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).
    skew : float, optional
        The weight of the skew-symmetric part (default 1).

    Returns
    -------
    MEiCP
        Dense.
    """
    S, W = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    return MEiCP((S + S.T) / 2 + skew * (W - W.T) / 2, _spd(rng, n), free=np.arange(n_free))


def friction_like(rng: np.random.Generator, n: int, n_free: int = 0) -> MEiCP:
    """A random MEiCP with A and B both nonsymmetric, as sliding friction makes them.

    B = T·M and A = T·A₀ with T = I − 0.3·(a few unit couplings), the row combination sliding
    friction makes; B keeps a positive definite symmetric part.

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).

    Returns
    -------
    MEiCP
        Dense.
    """
    p = nonsymmetric(rng, n, n_free, skew=0.2)
    T = np.eye(n)
    rows = rng.choice(n, size=max(1, n // 3), replace=False)
    T[rows, (rows + 1) % n] -= 0.3
    return MEiCP(T @ p.A, T @ p.B, free=p.free)


def indefinite(rng: np.random.Generator, n: int, n_free: int = 0) -> MEiCP:
    """A random MEiCP with A symmetric and B symmetric indefinite (no Rayleigh quotient, no spg).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).

    Returns
    -------
    MEiCP
        Dense.
    """
    A = rng.standard_normal((n, n))
    Bh = rng.standard_normal((n, n))
    return MEiCP((A + A.T) / 2, (Bh + Bh.T) / 2 + 0.5 * np.eye(n), free=np.arange(n_free))


def quadratic(rng: np.random.Generator, n: int, n_free: int = 0) -> QuadraticMEiCP:
    """A random quadratic problem (λ²M + λC + K)v = w.

    M symmetric positive definite, C symmetric positive semidefinite, K symmetric.

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).

    Returns
    -------
    QuadraticMEiCP
        Dense.
    """
    H = rng.standard_normal((n, n))
    K = rng.standard_normal((n, n))
    return QuadraticMEiCP(_spd(rng, n), H @ H.T / n, (K + K.T) / 2, free=np.arange(n_free))


def quadratic_negative_K(rng: np.random.Generator, n: int, n_free: int = 0) -> QuadraticMEiCP:
    """A random quadratic problem (λ²M + λC + K)v = w with −K positive definite.

    M symmetric positive definite, C symmetric, −K symmetric positive definite: the peer's
    RANDQEICP structure, which has a symmetric 2n reduction (the predictor of the gap form).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of every random number.
    n : int
        The size.
    n_free : int, optional
        The first ``n_free`` unknowns are free (F), the others complementarity dofs (C).

    Returns
    -------
    QuadraticMEiCP
        Dense.
    """
    H = rng.standard_normal((n, n))
    return QuadraticMEiCP(_spd(rng, n), (H + H.T) / 2, -_spd(rng, n), free=np.arange(n_free))


#: the families of the NLP study: name → (generator, the largest number of free unknowns)
FAMILIES: dict[str, tuple[Callable[..., MEiCP | QuadraticMEiCP], int]] = {
    "symmetric, F = ∅": (symmetric, 0),
    "symmetric, mixed F": (symmetric, 2),
    "nonsymmetric A, B SPD": (nonsymmetric, 1),
    "friction-like A, B": (friction_like, 1),
    "B indefinite": (indefinite, 1),
    "quadratic": (quadratic, 1),
    "quadratic, −K SPD": (quadratic_negative_K, 1),
}


def draw(family: str, count: int, seed: int = 0,
         n_range: tuple[int, int] = (4, 10)) -> list[MEiCP | QuadraticMEiCP]:
    """Random instances of one family of the NLP study, reproducibly from ``seed``.

    Each instance's size n is drawn from ``n_range`` and its number of free unknowns from 0 to
    the family's largest, raised to n − 10 where needed so that |C| ≤ 10 (enumeration, the
    reference the tests check against, stays cheap).

    Parameters
    ----------
    family : str
        A key of ``FAMILIES``.
    count : int
        How many instances.
    seed : int, optional
        The seed of the one generator all instances are drawn from.
    n_range : tuple of int, optional
        The smallest and largest n, both included (default (4, 10)).

    Returns
    -------
    list of MEiCP or QuadraticMEiCP
        ``count`` instances (QuadraticMEiCP for the quadratic families).

    Raises
    ------
    InputError
        ``family`` is not a key of ``FAMILIES``.

    Examples
    --------
    >>> from meicp.instances import draw
    >>> [p.n for p in draw("symmetric, mixed F", 3, seed=1)]
    [7, 7, 8]
    """
    if family not in FAMILIES:
        raise InputError(f"unknown family {family!r}: choose one of "
                         f"{', '.join(repr(f) for f in FAMILIES)}.")
    make, max_free = FAMILIES[family]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(n_range[0], n_range[1] + 1))
        n_free = int(rng.integers(0, max_free + 1)) if max_free else 0
        n_free = max(n_free, n - 10)        # |C| <= 10: enumeration stays cheap
        out.append(make(rng, n, n_free))
    return out

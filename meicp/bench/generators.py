"""Seeded random problem generators shared by tests and benchmarks."""
from __future__ import annotations

import numpy as np

from ..problem import MEiCP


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

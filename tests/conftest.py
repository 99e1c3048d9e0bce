import numpy as np
import pytest


def random_symmetric(n, rng, free_fraction=0.0, B_kind="spd"):
    """A random symmetric MEiCP: A ~ N(0,1) symmetrised, B SPD (dense random or diagonal)."""
    import meicp
    R = rng.standard_normal((n, n))
    A = (R + R.T) / 2
    if B_kind == "diag":
        B = np.diag(rng.uniform(0.5, 2.0, n))
    elif B_kind == "identity":
        B = np.eye(n)
    else:
        S = rng.standard_normal((n, n))
        B = S @ S.T / n + np.eye(n)
    free = rng.random(n) < free_fraction
    return meicp.MEiCP(A, B, free)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)

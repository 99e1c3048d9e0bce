import numpy as np
import pytest

from meicp.bench.generators import random_symmetric  # noqa: F401  (shared with the benchmarks)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)

"""Complex matrices: a nonzero imaginary part is refused naming the matrix (a float cast would drop
it without a word); a zero imaginary part is accepted as the real matrix."""
import warnings

import numpy as np
import pytest
import scipy.sparse as sp

from meicp import InputError, MEiCP, QuadraticMEiCP

N = 5
RNG = np.random.default_rng(0)


def _symmetric():
    R = RNG.standard_normal((N, N))
    return (R + R.T) / 2


def _spd():
    R = RNG.standard_normal((N, N))
    return R @ R.T + N * np.eye(N)


DENSE = dict(A=_symmetric(), B=_spd())
QUADRATIC = dict(M=_spd(), C=_spd(), K=_symmetric())


def _with_imaginary(M, sparse, size=1e-9):
    Z = np.asarray(M, dtype=complex)
    Z[1, 2] += 1j * size
    return sp.coo_matrix(Z) if sparse else Z


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
@pytest.mark.parametrize("name", ["A", "B"])
def test_meicp_refuses_a_nonzero_imaginary_part(name, sparse):
    given = {k: (sp.csr_matrix(v) if sparse else v) for k, v in DENSE.items()}
    given[name] = _with_imaginary(DENSE[name], sparse)
    with pytest.raises(InputError,
                       match=rf"^{name} is complex with 1 entries of nonzero imaginary"):
        MEiCP(given["A"], given["B"])


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
@pytest.mark.parametrize("name", ["M", "C", "K"])
def test_quadratic_refuses_a_nonzero_imaginary_part(name, sparse):
    given = {k: (sp.csr_matrix(v) if sparse else v) for k, v in QUADRATIC.items()}
    given[name] = _with_imaginary(QUADRATIC[name], sparse)
    with pytest.raises(InputError, match=rf"^{name}\b.* is complex|^{name} is complex"):
        QuadraticMEiCP(given["M"], given["C"], given["K"])


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_zero_imaginary_part_is_the_real_matrix(sparse):
    wrap = sp.csr_matrix if sparse else np.asarray
    real = MEiCP(wrap(DENSE["A"]), wrap(DENSE["B"]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # no ComplexWarning: nothing is dropped
        cplx = MEiCP(wrap(DENSE["A"] + 0j), wrap(DENSE["B"].astype(complex)))
        quad = QuadraticMEiCP(*(wrap(QUADRATIC[k] + 0j) for k in "MCK"))
    for got, want in ((cplx.A, real.A), (cplx.B, real.B)):
        assert got.dtype == np.float64 and sp.issparse(got) == sparse
        diff = got - want
        assert abs(diff).max() == 0
    assert quad.K.dtype == np.float64

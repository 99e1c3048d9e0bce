"""Every registered method × every instance family, judged against exact enumeration.

A method joins this matrix by registering itself: nothing here names it. For each pair the
method either refuses the problem with a clear MEiCPError (naming methods that do accept it), or
every result it calls a success has residual <= tol and an eigenvalue in the exact spectrum; with
enough starts it finds the largest λ.
"""
import zlib

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import MEiCP, MEiCPError, peer, registry, scenes
from meicp.instances import random_symmetric

TOL = 1e-10
METHODS = [m for m in meicp.methods() if m != "eig"]  # eig needs C = ∅: its own family below


def random_nonsymmetric(n, rng, free_fraction):
    """A = S + N with a positive nonsymmetric part (friction-like); B SPD."""
    base = random_symmetric(n, rng, free_fraction)
    N = 0.3 * rng.standard_normal((n, n))
    return MEiCP(base.A + N - N.T * 0.5, base.B, base.free)


def family(name, count=6):
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # stable across runs
    if name == "symmetric-pure":
        return [random_symmetric(int(rng.integers(3, 8)), rng, 0.0) for _ in range(count)]
    if name == "symmetric-mixed":
        return [random_symmetric(int(rng.integers(3, 8)), rng, 0.4) for _ in range(count)]
    if name == "symmetric-diagonal-B":
        return [random_symmetric(int(rng.integers(3, 8)), rng, 0.3, "diag") for _ in range(count)]
    if name == "nonsymmetric":
        return [random_nonsymmetric(int(rng.integers(3, 7)), rng, 0.3) for _ in range(count)]
    if name == "scenes":
        return [scenes.build("seed-quad4").problem(), scenes.build("seed-16").problem(),
                scenes.build("lattice", nx=6, ny=3).problem(),
                scenes.build("seed-quad4", regime="visco-elastic").problem()]
    if name == "peer":
        return [peer.load("RANDEICP_-1_1_50").problem]
    raise KeyError(name)


FAMILIES = ["symmetric-pure", "symmetric-mixed", "symmetric-diagonal-B", "nonsymmetric", "scenes",
            "peer"]


def spectrum_of(p):
    """The exact spectrum where enumeration is cheap, else None."""
    return meicp.spectrum(p) if p.comp_idx.size <= 12 and p.n <= 200 else None


def accepts(method, p):
    try:
        registry.get(method).check(p)
        return True
    except MEiCPError:
        return False


@pytest.mark.parametrize("fam", FAMILIES)
@pytest.mark.parametrize("method", METHODS)
def test_method_on_family(method, fam):
    for p in family(fam):
        if not accepts(method, p):
            with pytest.raises(MEiCPError) as err:
                meicp.solve(p, method=method)
            msg = str(err.value)
            assert any(f"'{m}'" in msg for m in meicp.methods()), msg  # says what to use instead
            continue
        sol = meicp.solve(p, method=method, tol=TOL, seed=0)
        assert sol.method == method
        assert sol.success == (sol.residual <= TOL)
        assert meicp.residual(p, sol.lam, sol.x) == pytest.approx(sol.residual, rel=1e-6,
                                                                  abs=1e-300)
        spec = spectrum_of(p)
        if sol.success and spec is not None:
            assert any(abs(sol.lam - s.lam) <= 1e-7 * (1 + abs(s.lam)) for s in spec), (method, sol)


@pytest.mark.parametrize("method", METHODS)
def test_enough_starts_find_the_largest_lambda(method):
    m = registry.get(method)
    for p in family("symmetric-mixed", 8):
        if not accepts(method, p):
            continue
        top = spectrum_of(p)[-1].lam
        sol = meicp.solve(p, method=method, starts=20 if m.uses_start else 1, seed=1)
        assert sol.success and sol.lam == pytest.approx(top, rel=1e-8, abs=1e-8), (method, sol)


def test_eig_family_all_free():
    rng = np.random.default_rng(9)
    for _ in range(5):
        p = random_symmetric(int(rng.integers(2, 30)), rng, 1.0)
        sol = meicp.solve(p, method="eig")
        top = np.max(np.linalg.eigvals(np.linalg.solve(p.B, p.A)).real)
        assert sol.success and sol.lam == pytest.approx(top, rel=1e-10)
    sc = scenes.build("lattice", nx=10, ny=5).problem()
    q = MEiCP(sp.csr_matrix(sc.A), sc.B, free=np.arange(sc.n))
    assert meicp.solve(q).method == "eig"

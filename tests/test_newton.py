"""Method "newton" (meicp/_formulations/newton.py): the small-problem family's nonsymmetric
problems, exact enumeration on the same face, auto's choice, the fallback and bad input."""
import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import InputError, MEiCP, QuadraticMEiCP, registry
from meicp.bench.suites.small import family_problems
from meicp.instances import nonsymmetric, symmetric

TOL = 1e-10


@pytest.mark.parametrize("n", [20, 50])
def test_solves_the_nonsymmetric_family(n):
    """The first problems of the small suite's nonsymmetric family, by Newton itself (no
    fallback), each judged by the one residual and labelled local."""
    for p in family_problems("nonsymmetric", n, 3):
        sol = meicp.solve(p, tol=TOL)
        assert sol.method == "newton"
        assert sol.success and sol.residual <= TOL
        assert meicp.residual(p, sol.lam, sol.x) <= TOL
        assert "fallback" not in sol.extras, sol.message
        assert "a local solution (not proven the largest)" in sol.message
        assert not sol.certified


def _support(p, x):
    xc = np.abs(x[p.comp_idx])
    return frozenset(p.comp_idx[xc > 1e-8 * xc.max()].tolist())


def test_agrees_with_enumeration_on_its_face():
    """Whenever Newton returns a face that exact enumeration also solves, λ and x are
    enumeration's own on that face."""
    rng = np.random.default_rng(3)
    compared = 0
    for _ in range(8):
        p = nonsymmetric(rng, 8, 2)
        sol = meicp.solve(p, method="newton", tol=TOL)
        assert sol.success, sol.message
        same = [s for s in meicp.spectrum(p) if _support(p, s.x) == _support(p, sol.x)]
        if not same:
            continue
        ref = min(same, key=lambda s: abs(s.lam - sol.lam))
        assert sol.lam == pytest.approx(ref.lam, rel=1e-10, abs=1e-12)
        np.testing.assert_allclose(sol.x, ref.x, atol=1e-9)
        compared += 1
    assert compared >= 6


def test_auto_picks_it_for_dense_nonsymmetric_problems():
    rng = np.random.default_rng(0)
    p = nonsymmetric(rng, 30, 5)
    name, why = registry.choose(p)
    assert name == "newton" and "semismooth Newton" in why
    # symmetric with B SPD: spg; sparse storage: not newton; small |C|: enumerate
    assert registry.choose(symmetric(rng, 30, 0))[0] != "newton"
    assert registry.choose(MEiCP(sp.csr_array(p.A), sp.csr_array(p.B), p.free))[0] != "newton"
    assert registry.choose(nonsymmetric(rng, 5, 0))[0] == "enumerate"


def test_falls_back_when_newton_does_not_reach_tol():
    """One Newton step per start reaches no solution: the run falls back to the method auto
    ranks next (IPOPT) and says so; without the fallback it says no start reached tol."""
    pytest.importorskip("casadi")      # the fallback's back-end, an optional package
    p = family_problems("nonsymmetric", 20, 1)[0]
    sol = meicp.solve(p, method="newton", maxiter=1, polish=False)
    assert sol.extras["fallback"] == "ipopt"
    assert "newton reached no solution" in sol.message and "fell back to 'ipopt'" in sol.message
    assert sol.success == (sol.residual <= 1e-10)
    alone = meicp.solve(p, method="newton", maxiter=1, polish=False, fallback=False)
    assert not alone.success and alone.status == "stalled"
    assert "no start reached tol" in alone.message


def test_bad_input_is_refused_before_any_work():
    rng = np.random.default_rng(1)
    with pytest.raises(InputError, match="up to n = 800"):
        upper = sp.eye_array(900, format="csr") + sp.eye_array(900, k=1, format="csr")
        meicp.solve(MEiCP(upper, sp.eye_array(900, format="csr")), method="newton")
    with pytest.raises(InputError, match="fallback must be True or False"):
        meicp.solve(nonsymmetric(rng, 6, 0), method="newton", fallback="yes")
    with pytest.raises(InputError, match="no option"):
        meicp.solve(nonsymmetric(rng, 6, 0), method="newton", steps=3)
    assert not registry.get("newton").accepts(
        QuadraticMEiCP(np.eye(2), np.eye(2), -np.eye(2)))

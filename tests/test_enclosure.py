"""Rigorous eigenvalue enclosures (meicp._enclosure) and the exhaustive search they make a proof:
every eigenvalue of pencils with known (integer) spectra lies in its enclosure with the right
count per component; enumerate and largest certify nonsymmetric and quadratic problems; a
defective eigenvalue (a Jordan block) is found by solve, largest, enumerate and eig."""
import numpy as np
import pytest

import meicp
from meicp._enclosure import enclose
from meicp._formulations import enumerate as enumeration
from meicp.bench.certify import check


def integer_pencil(rng, n):
    """(A, B, eigenvalues): A = Q·P·T·P⁻¹ and B = Q with P, Q unimodular integer matrices and T
    block upper triangular with integer 1×1 blocks and 2×2 blocks [[a, −b], [b, a]]: every
    entry is an integer (exact in floating point), the spectrum of (A, B) is T's."""
    def unimodular():
        lower = np.tril(rng.integers(-2, 3, (n, n)), -1) + np.eye(n)
        upper = np.triu(rng.integers(-2, 3, (n, n)), 1) + np.eye(n)
        return lower @ upper
    T = np.zeros((n, n))
    values = []
    i = 0
    while i < n:
        if i < n - 1 and rng.random() < 0.3:
            a, b = rng.integers(-5, 6), rng.integers(1, 4)
            T[i:i + 2, i:i + 2] = [[a, -b], [b, a]]
            values += [a + 1j * b, a - 1j * b]
            i += 2
        else:
            values.append(rng.integers(-5, 6))
            T[i, i] = values[-1]
            i += 1
    T += np.triu(rng.integers(-2, 3, (n, n)), 2)
    P, Q = unimodular(), unimodular()
    Pinv = np.round(np.linalg.inv(P))
    assert np.array_equal(P @ Pinv, np.eye(n))
    return Q @ P @ T @ Pinv, Q.astype(float), np.array(values, dtype=complex)


def test_every_eigenvalue_lies_in_its_enclosure_with_the_right_count():
    rng = np.random.default_rng(5)
    enclosed = 0
    for _ in range(300):
        A, B, values = integer_pencil(rng, int(rng.integers(2, 8)))
        enc = enclose(A, B)
        if not enc.ok:
            continue
        enclosed += 1
        for c in np.unique(enc.component):
            members = np.flatnonzero(enc.component == c)
            inside = [any(abs(z - enc.values[k]) <= enc.radius[k] for k in members)
                      for z in values]
            assert sum(inside) == members.size
        for k in np.flatnonzero(enc.real):      # proven real: the true eigenvalue there is real
            assert values[np.argmin(abs(values - enc.values[k]))].imag == 0
    assert enclosed >= 290


JORDAN = np.array([[6.0, -1.0, -2.0], [5.0, 1.0, -3.0], [3.0, -1.0, 1.0]])   # (λ − 3)²(λ − 2)


def test_a_defective_eigenvalue_is_found_by_every_method():
    """λ = 3 with x = (1, 1, 1) solves MEiCP(A, I) exactly; LAPACK gives 3 ± 5e-8i, which a
    filter at 1e-9 dropped."""
    problem = meicp.MEiCP(JORDAN, np.eye(3))
    assert meicp.residual(problem, 3.0, np.ones(3)) <= 1e-16
    for sol in (meicp.solve(problem), meicp.largest(problem),
                meicp.solve(problem, method="enumerate")):
        assert sol.success and sol.lam == pytest.approx(3.0, abs=1e-12), sol.message
    assert 3.0 == pytest.approx(max(s.lam for s in meicp.spectrum(problem)), abs=1e-12)
    free = meicp.MEiCP(JORDAN, np.eye(3), free=np.ones(3, dtype=bool))
    sol = meicp.solve(free, method="eig")
    assert sol.success and sol.lam == pytest.approx(3.0, abs=1e-12)
    # the Jordan block's discs merge: its two eigenvalues are counted, not separated
    enc = enclose(JORDAN, np.eye(3))
    three = np.flatnonzero(abs(enc.values - 3) < 1e-6)
    assert three.size == 2 and enc.component[three[0]] == enc.component[three[1]]
    assert not enc.real[three].any()


def test_enumerate_answers_carry_a_proven_bound():
    rng = np.random.default_rng(2)
    for _ in range(10):
        n = 5
        S = rng.standard_normal((n, n))
        problem = meicp.MEiCP(rng.standard_normal((n, n)), S @ S.T / n + np.eye(n))
        sol = meicp.solve(problem, method="enumerate")
        exact = max(s.lam for s in meicp.spectrum(problem))
        bound = sol.extras["proven_bound"]
        assert sol.lam == pytest.approx(exact, rel=1e-12) and exact <= bound
        assert bound - sol.lam <= meicp.certify_gap(problem, sol.lam, 1e-10)
    _, U = enumeration.exhaustive(meicp.MEiCP(-np.eye(3), np.eye(3)))
    assert U == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("family", ["nonsymmetric", "nonsymmetric-free", "quadratic"])
def test_nonsymmetric_and_quadratic_problems_are_certified(family):
    from meicp.bench.certify import FAMILIES
    k = FAMILIES.index(family)
    rows = [check(seed) for seed in range(k, len(FAMILIES) * 20, len(FAMILIES))]
    assert not [r for r in rows if r["wrong_bound"] or r["wrong_certificate"]]
    assert np.mean([r["certified"] for r in rows]) >= 0.95, rows


@pytest.mark.parametrize("family", ["symmetric", "nonsymmetric"])
def test_an_enumerate_answer_of_solve_is_certified_with_its_own_proof(family):
    """solve() reports the bound the enumeration proved (every face enclosed), as largest()
    does: the same upper bound, certified, where it used to say upper_bound = inf."""
    rng = np.random.default_rng(4)
    make = meicp.instances.symmetric if family == "symmetric" else meicp.instances.nonsymmetric
    problem = make(rng, 6, 1)
    sol = meicp.solve(problem, method="enumerate")
    assert sol.success and sol.certified and np.isfinite(sol.upper_bound)
    assert sol.upper_bound == pytest.approx(meicp.largest(problem).upper_bound, rel=1e-12)
    assert sol.lam >= sol.upper_bound - meicp.certify_gap(problem, sol.lam, 1e-10)
    assert "certified: no solution above λ" in sol.message

"""The canonical problem, its validation, the one residual and Solution."""
import re

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import MEiCP, MEiCPError, residual
from meicp._problem import judge


def test_residual_matches_the_conventions_formula_by_hand():
    A = np.array([[2.0, 1.0], [1.0, 3.0]])
    B = np.eye(2)
    p = MEiCP(A, B, free=[1])
    lam, x = 1.5, np.array([3.0, 4.0])
    xh = x / 5.0
    w = lam * xh - A @ xh
    s = 4.0 + 1.5 * 1.0
    expected = max(abs(w[1]) / s, abs(min(xh[0], w[0] / s)))
    assert residual(p, lam, x) == pytest.approx(expected, rel=1e-15)


def _random_pairs(rng, count=30):
    """(problem, λ, x): exact solutions from enumeration and perturbed or random non-solutions,
    symmetric and nonsymmetric, with and without free dofs."""
    out = []
    for k in range(count):
        n = int(rng.integers(2, 6))
        A = rng.standard_normal((n, n))
        if k % 2 == 0:
            A = A + A.T
        B = np.diag(rng.uniform(0.5, 2.0, n)) if k % 3 else np.eye(n)
        free = np.flatnonzero(rng.random(n) < 0.3)
        p = MEiCP(A, B, free)
        sols = meicp.spectrum(p)
        if sols:
            s = sols[-1]
            out.append((p, s.lam, s.x))
            out.append((p, s.lam * (1 + 1e-3), s.x + 1e-3 * rng.standard_normal(n)))
        out.append((p, float(rng.standard_normal()), rng.standard_normal(n)))
    return out


@pytest.mark.parametrize("c", [10.0 ** k for k in range(-12, 13, 3)])
def test_residual_is_invariant_under_scaling_of_a_b_and_x(c):
    rng = np.random.default_rng(3)
    for p, lam, x in _random_pairs(rng):
        r = residual(p, lam, x)
        scaled = MEiCP(c * p.A, c * p.B, p.free)
        for alpha in (1e-9, 1.0, 1e9):
            assert residual(scaled, lam, alpha * x) == pytest.approx(r, rel=1e-9, abs=1e-15)


def test_the_quoted_non_solutions_are_rejected():
    # λ = −1, x = (1, −1) for 1e10·[[0, 1], [1, 0]], 1e10·I: the old form scored it 3.5e-11
    p = MEiCP(1e10 * np.array([[0.0, 1.0], [1.0, 0.0]]), 1e10 * np.eye(2))
    assert residual(p, -1.0, [1.0, -1.0]) >= 1 / np.sqrt(2) - 1e-15
    # B's diagonal spread over 1e6 and a solution with x_C = −6.6e-8 at a zero component
    rng = np.random.default_rng(7)
    R = rng.standard_normal((5, 5))
    q = MEiCP(R + R.T, np.diag(np.logspace(0, 6, 5)))
    best = meicp.spectrum(q)[-1]
    assert best.residual <= 1e-13
    zero = np.flatnonzero(best.x == 0.0)
    assert zero.size, "the largest solution of this instance has a zero component"
    x = best.x.copy()
    x[zero[0]] = -6.6e-8
    assert residual(q, best.lam, x) >= 6.6e-8 * 0.99


def test_a_negative_contact_component_is_never_scaled_away():
    rng = np.random.default_rng(11)
    for p, lam, x in _random_pairs(rng):
        xh = x / np.linalg.norm(x)
        worst = max(0.0, -float(xh[p.comp_idx].min(initial=0.0)))
        for c in (1e-12, 1.0, 1e12):
            assert residual(MEiCP(c * p.A, c * p.B, p.free), lam, x) >= worst * (1 - 1e-12)


def test_residual_and_methods_at_the_edge_of_the_float_range():
    # column sums of |A| overflow (1.7e308 + 0.85e308): the old residual was 0 for any pair
    c = 1.7e308
    p = MEiCP(c * np.array([[1.0, 0.5], [0.5, 1.0]]), c * np.eye(2))
    assert np.isfinite(p.scaled_norms).all()
    assert residual(p, 1.5, [1.0, 1.0]) <= 1e-15
    assert residual(p, 0.5, [1.0, 1.0]) > 0.1
    assert residual(p, 1.5, [1.0, -1.0]) > 0.1
    for method in ("spg", "enumerate", "ipopt", "clarabel"):
        sol = meicp.solve(p, method=method)
        assert sol.success and sol.lam == pytest.approx(1.5, rel=1e-12), method
    tiny = MEiCP(1e-300 * np.array([[1.0, 0.5], [0.5, 1.0]]), 1e-300 * np.eye(2))
    assert residual(tiny, 1.5, [1.0, 1.0]) <= 1e-15
    assert meicp.solve(tiny, method="spg").lam == pytest.approx(1.5, rel=1e-12)


def test_scales_too_far_apart_to_judge_are_refused():
    with pytest.raises(MEiCPError, match="differ in scale"):
        MEiCP(1e300 * np.eye(2), 1e-300 * np.eye(2))
    with pytest.raises(MEiCPError, match="both zero"):
        MEiCP(np.zeros((2, 2)), np.zeros((2, 2)))


def test_a_zero_a_has_the_solution_lambda_zero():
    p = MEiCP(np.zeros((3, 3)), np.eye(3))
    assert residual(p, 0.0, [1.0, 0.0, 0.0]) == 0.0
    assert residual(p, 0.0, [1.0, -1.0, 0.0]) > 0.5
    sol = meicp.solve(p, method="enumerate")
    assert sol.success and sol.lam == 0.0


def test_residual_is_zero_at_an_exact_eigenpair_and_scale_invariant():
    A = np.diag([1.0, 2.0, 3.0])
    p = MEiCP(A, np.eye(3))
    x = np.array([0.0, 0.0, 7.0])
    assert residual(p, 3.0, x) == 0.0
    assert residual(p, 3.0, 1e-20 * x) == 0.0
    assert residual(p, 2.0, x) > 0.1


def test_residual_of_zero_or_nonfinite_is_inf():
    p = MEiCP(np.eye(2), np.eye(2))
    assert residual(p, 1.0, np.zeros(2)) == np.inf
    assert residual(p, np.nan, np.ones(2)) == np.inf


def test_sign_condition_counts():
    # x_C negative where w_C is positive: min(x, w) < 0 must be reported
    p = MEiCP(np.diag([1.0, 2.0]), np.eye(2))
    x = np.array([1.0, -0.5])
    assert residual(p, 1.0, x) > 0.05


def test_free_as_mask_or_indices_agree():
    A, B = np.eye(4), np.eye(4)
    p1 = MEiCP(A, B, free=[0, 2])
    p2 = MEiCP(A, B, free=np.array([True, False, True, False]))
    assert np.array_equal(p1.free, p2.free)
    assert p1.comp_idx.tolist() == [1, 3]


@pytest.mark.parametrize("A, B, free, words", [
    (np.ones((2, 3)), np.ones((2, 3)), None, "square"),
    (np.eye(2), np.eye(3), None, "same shape"),
    (np.array([[np.nan, 0], [0, 1]]), np.eye(2), None, "NaN or Inf"),
    (np.eye(2), np.array([[np.inf, 0], [0, 1]]), None, "NaN or Inf"),
    (np.eye(2), np.eye(2), [5], "lie in [0, 1]"),
    (np.eye(2), np.eye(2), [-1], "lie in [0, 1]"),
    (np.eye(2), np.eye(2), np.array([True]), "length n"),
    (np.zeros((0, 0)), np.zeros((0, 0)), None, "empty"),
    (np.ones(3), np.ones(3), None, "2-D"),
    ("abc", np.eye(2), None, "real matrix"),
])
def test_bad_input_names_the_problem(A, B, free, words):
    with pytest.raises(MEiCPError, match=re.escape(words)):
        MEiCP(A, B, free)


def test_nan_in_sparse_input_is_caught():
    A = sp.csr_matrix(np.array([[1.0, np.nan], [np.nan, 1.0]]))
    with pytest.raises(MEiCPError, match="NaN"):
        MEiCP(A, sp.identity(2))


def test_symmetry_and_definiteness_flags():
    p = MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
    assert not p.is_symmetric
    with pytest.raises(MEiCPError, match="not symmetric"):
        p.require_symmetric_spd("spg")
    q = MEiCP(np.eye(2), np.diag([1.0, -1.0]))
    assert q.is_symmetric and not q.B_is_spd
    with pytest.raises(MEiCPError, match="positive definite"):
        q.require_symmetric_spd("spg")
    assert MEiCP(sp.identity(3), sp.diags_array([1.0, 2.0, 3.0])).B_is_spd


def test_judge_derives_success_from_the_residual_only():
    p = MEiCP(np.diag([1.0, 2.0]), np.eye(2))
    good = judge(p, 2.0, [0.0, 3.0], tol=1e-12, method="x")
    bad = judge(p, 1.9, [0.0, 3.0], tol=1e-12, method="x")
    assert good.success and good.residual <= 1e-12 and np.linalg.norm(good.x) == pytest.approx(1.0)
    assert not bad.success and bad.residual > 1e-12
    assert np.allclose(good.w, 2.0 * good.x - np.diag([1.0, 2.0]) @ good.x)


def test_quadratic_problem_is_judged_on_its_linearization():
    rng = np.random.default_rng(0)
    n = 3
    M, C = np.eye(n), np.diag(rng.uniform(0.5, 1.0, n))
    R = rng.standard_normal((n, n))
    K = -(R @ R.T + np.eye(n))
    q = meicp.QuadraticMEiCP(M, C, K)
    lin = q.linearized()
    assert lin.n == 2 * n and lin.free[n:].all() and not lin.free[:n].any()
    sol = meicp.solve(q, method="enumerate")
    v, lam = sol.x[:n], sol.lam
    assert sol.success and lam > 0
    # the quadratic equation itself holds, with 0 <= v ⟂ w >= 0
    w = (lam ** 2 * M + lam * C + K) @ v
    assert np.all(v >= -1e-12) and np.all(w >= -1e-10) and abs(v @ w) < 1e-10
    assert residual(q, lam, v) < 1e-12


def test_symmetric_reduction_of_a_quadratic_problem_has_its_growing_solutions():
    """QuadraticMEiCP.symmetric_reduction (ipopt's predictor, the peer's RANDQEICP form): with
    the second block free, every solution with λ > 0 gives v solving the quadratic problem."""
    from meicp.instances import quadratic_negative_K
    rng = np.random.default_rng(8)
    found = 0
    for _ in range(5):
        q = quadratic_negative_K(rng, 5, 1)
        G, D = q.symmetric_reduction()
        assert (abs(G - G.T)).max() == 0 and (abs(D - D.T)).max() == 0
        reduced = MEiCP(G, D, np.concatenate([q.free, np.ones(q.n, dtype=bool)]))
        for s in meicp.spectrum(reduced):
            if s.lam > 1e-8:
                assert residual(q, s.lam, s.x[:q.n]) < 1e-9
                found += 1
        G2, _ = q.symmetric_reduction(0.5)                   # shifted: G − μD on the first block
        assert np.allclose((G2 - G).toarray()[:q.n, :q.n], 0.5 * q.M)
    assert found >= 3


def test_a_diagonal_entry_at_most_zero_says_not_definite_without_factorising(monkeypatch):
    """eᵢᵀBeᵢ = B_ii ≤ 0 disproves definiteness exactly; a visco-elastic scene's 2n linearization
    has a zero block, on which the factorisation and ARPACK took 9 s to say the same."""
    from meicp import _linalg
    monkeypatch.setattr(_linalg, "factorize", lambda *a, **k: pytest.fail("it factorised"))
    n = 3 * _linalg.DENSE_MAX
    coupling = sp.diags_array([np.full(n - 1, 0.1), np.full(n - 1, 0.1)], offsets=[-1, 1])
    B = sp.csr_matrix(sp.identity(n) + coupling)
    B[n // 2, n // 2] = 0.0
    assert not _linalg.is_spd(B)
    assert not MEiCP(sp.identity(n), B).B_is_spd
    assert not _linalg.is_spd(np.diag([1.0, 0.0, 2.0]))       # dense: the same rule

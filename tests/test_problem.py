"""The canonical problem, its validation, the one residual and Solution."""
import re

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import MEiCP, MEiCPError, residual
from meicp.problem import judge


def test_residual_matches_design_formula_by_hand():
    A = np.array([[2.0, 1.0], [1.0, 3.0]])
    B = np.eye(2)
    p = MEiCP(A, B, free=[1])
    lam, x = 1.5, np.array([3.0, 4.0])
    xh = x / 5.0
    w = lam * xh - A @ xh
    expected = max(abs(w[1]), abs(min(xh[0], w[0]))) / (4.0 + 1.5 * 1.0)
    assert residual(p, lam, x) == pytest.approx(expected, rel=1e-15)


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

"""Copositivity on cone parts (meicp._copositive): it proves what the DNN relaxation alone cannot,
never proves a bound below the largest λ, finds the mirror symmetries it reuses, and the verdict
uses it under one clock."""
import time

import numpy as np
import pytest

import meicp
from meicp import _bounds as bounds
from meicp._copositive import _symmetries, multiplier, prove_copositive
from meicp._deadline import Deadline, promise

# Horn's matrix: copositive, not positive semidefinite plus nonnegative; H + εI stays outside
# that cone for small ε, and its smallest value on the simplex is ε·xᵀx at Horn's zeros
HORN = np.array([[1, -1, 1, 1, -1], [-1, 1, -1, 1, 1], [1, -1, 1, -1, 1], [1, 1, -1, 1, -1],
                 [-1, 1, 1, -1, 1]], dtype=float)


def horn_problem(eps: float) -> meicp.MEiCP:
    """MEiCP(−(H + εI), I): every λ = −xᵀ(H + εI)x/xᵀx on x >= 0, the largest exactly −ε."""
    return meicp.MEiCP(-(HORN + eps * np.eye(5)), np.eye(5))


@pytest.mark.parametrize("eps", [0.1, 0.01])
def test_horn_is_proven_copositive_only_by_cutting_the_cone(eps):
    problem = horn_problem(eps)
    exact = max(s.lam for s in meicp.spectrum(problem))
    assert exact == pytest.approx(-eps, rel=1e-9)
    P = bounds.pencil(problem)
    result = prove_copositive(P, 0.5 * exact)
    assert result.proven and result.parts > 1          # the relaxation alone is not tight
    # no certificate below the largest λ: there a point of the cone is found instead
    below = prove_copositive(P, exact - 0.05 * eps)
    assert not below.proven
    v = meicp.stability(problem, branch=False)
    assert v.stable and exact < v.upper_bound < 0 and v.by == "DNN on cone parts"


def test_mirror_symmetries_of_a_symmetric_matrix_are_found():
    rng = np.random.default_rng(0)
    m = 6
    flip = np.arange(m)[::-1]
    S = rng.standard_normal((m, m))
    S = S + S.T
    S = (S + S[np.ix_(flip, flip)]) / 2            # symmetric under the reversal
    found = _symmetries(S)
    assert any(np.array_equal(p, flip) for p in found)
    for p in found:
        assert np.array_equal(p[p], np.arange(m)) and np.allclose(S[np.ix_(p, p)], S)
    R = rng.standard_normal((m, m))
    assert _symmetries(R + R.T) == []               # a generic matrix has none


def test_certificate_rounding_bound_covers_the_exact_product():
    """G = N + W·Lᵀ + L·Wᵀ + L·D·Lᵀ formed in floating point: its deviation from the same
    expression in exact arithmetic (here, in higher precision through integers) lies within the
    bound multiplier() returns."""
    rng = np.random.default_rng(1)
    m, d = 7, 2
    N = np.abs(rng.standard_normal((m, m)))
    N = N + N.T
    W = np.abs(rng.standard_normal((m, d)))
    D = np.abs(rng.standard_normal((d, d)))
    D = D + D.T
    L = rng.standard_normal((m, d))
    G, error = multiplier(N, W, D, L)
    exact = np.array(N, dtype=np.longdouble)
    Wl, Ll, Dl = (np.array(X, dtype=np.longdouble) for X in (W, L, D))
    exact += Wl @ Ll.T + Ll @ Wl.T + Ll @ Dl @ Ll.T
    assert np.all(np.abs(np.array(G, dtype=np.longdouble) - exact) <= error)


def test_the_verdict_near_the_threshold_is_decided_within_its_limit():
    """layer-in-matrix at s = 0.045 (92 cone dofs): stable, proven in seconds (the DNN at λ/2 to
    1e-10 took 211 s); a state 0.02 % below its threshold needs cut cone parts and still fits."""
    scene = meicp.scenes.build("layer-in-matrix", shortening=0.045)
    t = time.perf_counter()
    v = scene.stability(time_limit=30)
    assert v.stable and v.upper_bound < 0 and v.lam < v.upper_bound
    assert time.perf_counter() - t < 30
    assert "copositive" in v.proof


def test_stability_keeps_its_time_limit_and_shares_a_deadline():
    """A state whose proof takes far longer than T (|C| = 92, 0.02 % below the threshold): the
    verdict ends within max(1.5·T, T + 1 s), also when the clock is a Deadline handed down."""
    problem = meicp.scenes.build("layer-in-matrix", shortening=0.04899).problem()
    for T in (1.0, 2.0):
        t = time.perf_counter()
        v = meicp.stability(problem, time_limit=T)
        assert time.perf_counter() - t <= promise(T), v
        assert v.verdict in ("stable", "undecided")
    clock = Deadline(2.0)
    v = meicp.stability(problem, time_limit=clock)
    assert time.perf_counter() - clock.start <= promise(2.0)
    sol = meicp.largest(problem, time_limit=Deadline(1.5))
    assert sol.time <= promise(1.5)

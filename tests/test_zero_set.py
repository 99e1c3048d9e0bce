"""Branching on the zero set (meicp._zero_set): where the DNN relaxation is not tight, the cone is
split on the solution's zero indices and every part proven; the answer agrees with enumerate."""
import time
from fractions import Fraction

import numpy as np

import meicp
from meicp import _bounds as bounds
from meicp import _zero_set as zero_set

HORN = np.array([[1, -1, 1, 1, -1], [-1, 1, -1, 1, 1], [1, -1, 1, -1, 1],
                 [1, 1, -1, 1, -1], [-1, 1, 1, -1, 1]], dtype=float)


def perturbed_horn(n: int, seed: int = 0, eps: float = 0.05) -> meicp.MEiCP:
    """2I − Horn on the first five unknowns, −I on the rest, plus eps·(a random symmetric
    matrix): Horn's matrix is copositive but not PSD + nonnegative, so the DNN relaxation stays
    0.16–0.20 above the largest λ (≈ 2), while that λ is a unique solution."""
    rng = np.random.default_rng(seed)
    R = rng.standard_normal((n, n))
    A = eps * (R + R.T) / 2
    A[:5, :5] += 2 * np.eye(5) - HORN
    A[5:, 5:] -= np.eye(n - 5)
    return meicp.MEiCP(A, np.eye(n))


def test_branching_certifies_where_the_dnn_is_not_tight_and_agrees_with_enumerate():
    p = perturbed_horn(8)
    ref = meicp.solve(p, method="enumerate")
    # branch=False: neither every face enclosed nor the branch and bound over faces, which
    # would prove it at this size; the zero-set branching is a DNN stage
    sol = meicp.largest(p, branch=False)
    notes = "; ".join(sol.extras["bounds"])
    assert "not tight" in notes and "zero-set branching" in notes
    assert sol.certified and abs(sol.lam - ref.lam) <= 1e-10 * abs(ref.lam)
    assert sol.upper_bound >= ref.lam
    assert sol.upper_bound - sol.lam <= meicp.certify_gap(p, sol.lam, 1e-10)


def test_branching_keeps_the_deadline_and_reports_a_bound():
    p = perturbed_horn(80)
    T = 2.0
    t = time.perf_counter()
    sol = meicp.largest(p, branch=False, time_limit=T)
    elapsed = time.perf_counter() - t
    assert elapsed <= max(1.5 * T, T + 1.0)
    assert sol.success and sol.upper_bound >= sol.lam
    assert any("zero-set branching" in b or "skipped" in b for b in sol.extras["bounds"])


def test_cut_holds_every_solution_with_the_index_positive_exactly():
    # a_j = −(U·B − A)_ij exactly off the diagonal, a_ii ≥ it (its rounding covered): then
    # aᵀy ≥ −(H·y)_i for every y ≥ 0, checked in exact rational arithmetic
    rng = np.random.default_rng(1)
    n = 7
    R = rng.standard_normal((n, n)) * 1e3
    p = meicp.MEiCP((R + R.T) / 2, np.diag(rng.uniform(0.5, 2.0, n)))
    P = bounds.pencil(p)
    A, B = np.asarray(P.A), np.asarray(P.B)
    keep = np.arange(n)
    for U in (0.1 + 2.0 ** -30, 1234.5678, -17.25):
        for i in range(n):
            a = zero_set.cut(A, B, U, i, keep)
            scale = Fraction(a[i]) / (Fraction(A[i, i]) - Fraction(U) * Fraction(B[i, i])) \
                if a[i] != 0 else None
            off = [j for j in range(n) if j != i]
            ratios = {Fraction(a[j]) / Fraction(A[i, j]) for j in off if A[i, j] != 0}
            assert len(ratios) == 1         # one power of two times −H's row off the diagonal
            s = ratios.pop()
            assert s > 0
            exact = Fraction(A[i, i]) - Fraction(U) * Fraction(B[i, i])
            assert Fraction(a[i]) >= s * exact
            assert scale is None or scale != 0
    # only indices whose row of B is diagonal can be branched on
    B2 = np.diag(rng.uniform(0.5, 2.0, n))
    B2[0, 1] = B2[1, 0] = 0.1
    q = meicp.MEiCP((R + R.T) / 2, B2)
    assert set(zero_set.branchable(bounds.pencil(q))) == set(range(2, n))


def test_a_face_bound_alone_never_stands_for_the_parts_not_yet_proven(monkeypatch):
    # the first face is not tight (a bound below the root's but above λ), the next one runs out
    # of time: the parts of the indices zeroed are not proven, so the bound stays the root's
    from meicp import _dnn as dnn
    from meicp._deadline import Deadline, OutOfTime
    p = perturbed_horn(8)
    sol = meicp.solve(p, method="enumerate")
    P = bounds.pencil(p)
    calls = []

    def fake(F, lam, x, **kw):
        calls.append(F.n)
        if len(calls) == 1:
            return lam + 0.01, {}
        raise OutOfTime("face DNN (a test)", 1.0, F.n, Deadline.of(1.0))
    monkeypatch.setattr(dnn, "dnn_bound", fake)
    U_root = sol.lam + 0.2
    U, info = zero_set.zero_set_bound(p, P, sol.lam, sol.x, 1e-9, U_root, None, Deadline.of(None))
    assert len(calls) == 2 and U == U_root and not info["complete"]


def test_only_an_exactly_symmetric_problem_is_branched():
    p = perturbed_horn(8)
    assert zero_set.applies(p)
    A = p.A.copy()
    A[0, 1] += 1e-15 * abs(A[0, 1])          # symmetric to 1e-12, not exactly: the cut uses A
    assert not zero_set.applies(meicp.MEiCP(A, p.B))
